// power_triangulation.cpp — CGAL Regular_triangulation_3 behind a plain-array interface.
//
// Implementation notes
//  - Kernel: Exact_predicates_inexact_constructions (exact orientation / power tests, so the
//    combinatorics are robust; we never use constructed points).
//  - Determinism: CGAL's range insertion spatially sorts with a random shuffle (BRIO), so we sort
//    the sites ourselves (Morton order, ties by index) and insert one by one with the previous
//    vertex's cell as hint. The regular triangulation is unique in general position; with
//    degeneracies (e.g. co-spherical lattices) the fixed order still gives the same result.
//  - Adjacency comes from the finite edges (any dimension >= 1) rather than from per-vertex
//    circulators, which mark cells as visited and so are neither const nor thread-safe.
#include "power_triangulation.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Regular_triangulation_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <algorithm>
#include <limits>

#include "surface_mesh.h"

namespace capscatter {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
struct SiteId {
  int32_t id = -1;
};
using Vb0 = CGAL::Regular_triangulation_vertex_base_3<K>;
using Vb = CGAL::Triangulation_vertex_base_with_info_3<SiteId, K, Vb0>;
using Cb = CGAL::Regular_triangulation_cell_base_3<K>;
using Tds = CGAL::Triangulation_data_structure_3<Vb, Cb>;
using Rt = CGAL::Regular_triangulation_3<K, Tds>;
using WPoint = K::Weighted_point_3;

}  // namespace

PowerTriangulation build_power_triangulation(const std::vector<Vec3>& sites,
                                             const std::vector<double>& weights) {
  const int32_t n = static_cast<int32_t>(sites.size());
  PowerTriangulation pt;
  pt.n = n;
  pt.hidden.assign(n, 1);
  pt.adj_offset.assign(n + 1, 0);
  if (n == 0) return pt;

  // Morton order of the sites in their own bounding cube.
  Vec3 lo = sites[0], hi = sites[0];
  for (const Vec3& s : sites)
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::min(lo[d], s[d]);
      hi[d] = std::max(hi[d], s[d]);
    }
  const double extent = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
  pt.key_lo = lo;
  pt.key_inv_extent = extent > 0 ? 1.0 / extent : 0.0;
  std::vector<std::pair<uint64_t, int32_t>> keyed(n);
  for (int32_t i = 0; i < n; ++i) keyed[i] = {morton_code(sites[i], lo, pt.key_inv_extent), i};
  std::sort(keyed.begin(), keyed.end());
  pt.insertion_order.resize(n);
  pt.insertion_key.resize(n);
  for (int32_t k = 0; k < n; ++k) {
    pt.insertion_key[k] = keyed[k].first;
    pt.insertion_order[k] = keyed[k].second;
  }

  Rt rt;
  Rt::Cell_handle hint;
  for (int32_t k = 0; k < n; ++k) {
    const int32_t i = keyed[k].second;
    const double w = weights.empty() ? 0.0 : weights[i];
    const WPoint wp(K::Point_3(sites[i].x, sites[i].y, sites[i].z), w);
    Rt::Vertex_handle v = hint == Rt::Cell_handle() ? rt.insert(wp) : rt.insert(wp, hint);
    if (v != Rt::Vertex_handle()) {
      if (v->info().id < 0) v->info().id = i;  // an existing vertex keeps its id (duplicate)
      hint = v->cell();
    }
  }

  std::vector<int32_t> alive;
  for (auto v = rt.finite_vertices_begin(); v != rt.finite_vertices_end(); ++v) {
    pt.hidden[v->info().id] = 0;
    alive.push_back(v->info().id);
  }
  std::sort(alive.begin(), alive.end());

  std::vector<std::pair<int32_t, int32_t>> edges;
  if (rt.dimension() >= 2) {
    edges.reserve(static_cast<size_t>(rt.number_of_finite_edges()) * 2);
    for (auto e = rt.finite_edges_begin(); e != rt.finite_edges_end(); ++e) {
      const int32_t a = e->first->vertex(e->second)->info().id;
      const int32_t b = e->first->vertex(e->third)->info().id;
      edges.emplace_back(a, b);
      edges.emplace_back(b, a);
    }
  } else {
    // Dimension 0 or 1 (one site, or all sites collinear): every pair is a candidate neighbour;
    // the clipping discards the redundant half-spaces.
    for (int32_t a : alive)
      for (int32_t b : alive)
        if (a != b) edges.emplace_back(a, b);
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  for (const auto& e : edges) ++pt.adj_offset[e.first + 1];
  for (int32_t i = 0; i < n; ++i) pt.adj_offset[i + 1] += pt.adj_offset[i];
  pt.adj_index.resize(edges.size());
  for (size_t k = 0; k < edges.size(); ++k) pt.adj_index[k] = edges[k].second;  // already sorted
  return pt;
}

}  // namespace capscatter
