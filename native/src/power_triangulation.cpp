// power_triangulation.cpp — CGAL Regular_triangulation_3 behind a plain-array interface.
//
// Implementation notes
//  - Kernel: Exact_predicates_inexact_constructions (exact orientation / power tests, so the
//    combinatorics are robust; we never use constructed points).
//  - Determinism: CGAL's range insertion spatially sorts after a shuffle by a default-seeded
//    boost::rand48, so the insertion order is a pure function of the input. The regular
//    triangulation is unique in general position; with degeneracies (e.g. co-spherical lattices)
//    the fixed order still gives the same result every run.
//  - Adjacency in dimension 3 comes from finite_adjacent_vertices per vertex (a walk over the
//    incident cells, deduplicated by CGAL's per-vertex flags, so not thread-safe: it runs on
//    one thread). Measured several times cheaper than CGAL's edge iterator (which circulates
//    around every edge to pick a canonical cell) and than bucketing the 6 edges of every cell
//    (32 MB of scattered writes at 100K sites). In dimensions 1 and 2 (collinear or coplanar
//    sites) the edge iterator is used.
#include "power_triangulation.h"

#include <tbb/scalable_allocator.h>
#define CGAL_ALLOCATOR(T) tbb::scalable_allocator<T>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Regular_triangulation_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <algorithm>
#include <limits>

#include "surface_mesh.h"
#include "trace.h"

namespace capscatter {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
struct SiteId {
  int32_t id = -1;
};
using Vb0 = CGAL::Regular_triangulation_vertex_base_3<K>;
using Vb = CGAL::Triangulation_vertex_base_with_info_3<SiteId, K, Vb0>;
// Hidden points are not needed afterwards: discarding them saves a list per cell.
using Cb = CGAL::Regular_triangulation_cell_base_3<K, CGAL::Triangulation_cell_base_3<K>,
                                                   CGAL::Discard_hidden_points>;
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
  Buffer<std::pair<uint64_t, int32_t>> keyed(n);
  for (int32_t i = 0; i < n; ++i) keyed[i] = {morton_code(sites[i], lo, pt.key_inv_extent), i};
  std::sort(keyed.begin(), keyed.end());
  pt.morton_order.resize(n);
  pt.morton_key.resize(n);
  for (int32_t k = 0; k < n; ++k) {
    pt.morton_key[k] = keyed[k].first;
    pt.morton_order[k] = keyed[k].second;
  }

  Buffer<std::pair<WPoint, SiteId>> input(n);
  for (int32_t i = 0; i < n; ++i) {
    const double w = weights.empty() ? 0.0 : weights[i];
    input[i] = {WPoint(K::Point_3(sites[i].x, sites[i].y, sites[i].z), w), SiteId{i}};
  }
  TraceTimer timer;
  Rt rt(input.begin(), input.end());
  timer.lap("rpd: CGAL insertion");

  Buffer<int32_t> alive;
  for (auto v = rt.finite_vertices_begin(); v != rt.finite_vertices_end(); ++v) {
    pt.hidden[v->info().id] = 0;
    alive.push_back(v->info().id);
  }
  std::sort(alive.begin(), alive.end());

  if (rt.dimension() == 3) {
    // Per vertex, in CGAL's (spatially coherent) vertex order: CGAL deduplicates the adjacent
    // vertices with per-vertex flags, so each row costs one walk over its incident cells.
    Buffer<int32_t> flat;
    flat.reserve(static_cast<size_t>(n) * 16);
    Buffer<std::pair<int32_t, int32_t>> row_of;  // (site id, start in flat)
    row_of.reserve(alive.size());
    std::vector<Rt::Vertex_handle> around;
    for (auto v = rt.finite_vertices_begin(); v != rt.finite_vertices_end(); ++v) {
      around.clear();
      rt.finite_adjacent_vertices(v, std::back_inserter(around));
      const int32_t id = v->info().id;
      row_of.emplace_back(id, static_cast<int32_t>(flat.size()));
      pt.adj_offset[id + 1] = static_cast<int32_t>(around.size());
      for (const auto& u : around) flat.push_back(u->info().id);
    }
    timer.lap("rpd: adjacent vertices");
    for (int32_t i = 0; i < n; ++i) pt.adj_offset[i + 1] += pt.adj_offset[i];
    pt.adj_index.resize(flat.size());
    for (const auto& r : row_of) {
      const int32_t len = pt.adj_offset[r.first + 1] - pt.adj_offset[r.first];
      auto dst = pt.adj_index.begin() + pt.adj_offset[r.first];
      std::copy(flat.begin() + r.second, flat.begin() + r.second + len, dst);
      std::sort(dst, dst + len);
    }
    return pt;
  }

  Buffer<std::pair<int32_t, int32_t>> edges;
  if (rt.dimension() >= 1) {  // 1 or 2: all sites collinear or coplanar
    edges.reserve(static_cast<size_t>(rt.number_of_finite_edges()) * 2);
    for (auto e = rt.finite_edges_begin(); e != rt.finite_edges_end(); ++e) {
      const int32_t a = e->first->vertex(e->second)->info().id;
      const int32_t b = e->first->vertex(e->third)->info().id;
      edges.emplace_back(a, b);
      edges.emplace_back(b, a);
    }
  }  // dimension 0: a single distinct site, no neighbours
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  for (const auto& e : edges) ++pt.adj_offset[e.first + 1];
  for (int32_t i = 0; i < n; ++i) pt.adj_offset[i + 1] += pt.adj_offset[i];
  pt.adj_index.resize(edges.size());
  for (size_t k = 0; k < edges.size(); ++k) pt.adj_index[k] = edges[k].second;  // already sorted
  return pt;
}

}  // namespace capscatter
