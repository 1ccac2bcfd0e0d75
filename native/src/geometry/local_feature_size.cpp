// local_feature_size.cpp — poles of a dense sampling (CGAL Delaunay_triangulation_3), nearest
// pole per vertex (CGAL kd-tree), clamp, Lipschitz envelope (Dijkstra), density.
#include "geometry/local_feature_size.h"

#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Orthogonal_k_neighbor_search.h>
#include <CGAL/Search_traits_3.h>
#include <CGAL/Triangulation_cell_base_with_info_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <sstream>
#include <string>
#include <utility>

#include "base/error.h"
#include "geometry/dense_surface_sampling.h"

namespace capscatter {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_3<size_t, K>;
using Cb = CGAL::Triangulation_cell_base_with_info_3<K::Point_3, K>;
using Delaunay = CGAL::Delaunay_triangulation_3<K, CGAL::Triangulation_data_structure_3<Vb, Cb>>;

K::Point_3 point(const Vec3& p) { return K::Point_3(p.x, p.y, p.z); }
Vec3 vec(const K::Point_3& p) { return Vec3(p.x(), p.y(), p.z()); }

// The poles of the samples: for each distinct sample, on each side of its tangent plane (the sign
// of (c - p) . n), the farthest Voronoi vertex c of its cell, i.e. the farthest circumcentre of
// its incident Delaunay cells. A side reached by an infinite cell has its pole at infinity (the
// cell is unbounded there) and contributes none; so does a sample without a normal, and so does
// a planar sampling (no cell is bounded: the medial axis is at infinity).
std::vector<Vec3> medial_poles(const std::vector<SurfaceSample>& samples) {
  std::vector<std::pair<K::Point_3, size_t>> input(samples.size());
  for (size_t i = 0; i < samples.size(); ++i) input[i] = {point(samples[i].position), i};
  Delaunay dt(input.begin(), input.end());  // duplicates keep the first sample's info
  if (dt.dimension() < 3) return {};         // a flat surface: no bounded Voronoi cell, no pole
  for (auto c = dt.finite_cells_begin(); c != dt.finite_cells_end(); ++c)
    c->info() = CGAL::circumcenter(c->vertex(0)->point(), c->vertex(1)->point(), c->vertex(2)->point(),
                                   c->vertex(3)->point());

  std::vector<Vec3> poles;
  std::vector<Delaunay::Cell_handle> cells;
  for (auto v = dt.finite_vertices_begin(); v != dt.finite_vertices_end(); ++v) {
    const SurfaceSample& s = samples[v->info()];
    if (norm2(s.normal) == 0) continue;
    cells.clear();
    dt.incident_cells(v, std::back_inserter(cells));
    bool open[2] = {false, false};
    double far[2] = {-1, -1};
    Vec3 pole[2];
    for (const Delaunay::Cell_handle& c : cells) {
      if (dt.is_infinite(c)) {
        // Unbounded towards the outside of the hull facet opposite the infinite vertex.
        const int inf = c->index(dt.infinite_vertex());
        const Vec3 a = vec(c->vertex((inf + 1) & 3)->point()), b = vec(c->vertex((inf + 2) & 3)->point()),
                   d = vec(c->vertex((inf + 3) & 3)->point());
        const Delaunay::Cell_handle inside = c->neighbor(inf);
        const Vec3 q = vec(inside->vertex(inside->index(c))->point());
        Vec3 outward = cross(b - a, d - a);
        if (dot(outward, q - a) > 0) outward = -1.0 * outward;
        open[dot(outward, s.normal) >= 0 ? 0 : 1] = true;
        continue;
      }
      const Vec3 cc = vec(c->info());
      if (!(std::isfinite(cc.x) && std::isfinite(cc.y) && std::isfinite(cc.z))) continue;
      const Vec3 d = cc - s.position;
      const int k = dot(d, s.normal) >= 0 ? 0 : 1;
      if (norm2(d) > far[k]) far[k] = norm2(d), pole[k] = cc;
    }
    for (int k = 0; k < 2; ++k)
      if (!open[k] && far[k] >= 0) poles.push_back(pole[k]);
  }
  return poles;
}

// Distance from each query point to the nearest of `targets` (+inf when there is none); the
// kd-tree search is exact (no approximation factor).
std::vector<double> nearest_distances(const std::vector<Vec3>& targets, const std::vector<Vec3>& queries) {
  using Traits = CGAL::Search_traits_3<K>;
  using Search = CGAL::Orthogonal_k_neighbor_search<Traits>;
  std::vector<double> out(queries.size(), std::numeric_limits<double>::infinity());
  if (targets.empty()) return out;
  std::vector<K::Point_3> points;
  points.reserve(targets.size());
  for (const Vec3& t : targets) points.push_back(point(t));
  Search::Tree tree(points.begin(), points.end());
  for (size_t i = 0; i < queries.size(); ++i) {
    Search search(tree, point(queries[i]), 1);
    out[i] = std::sqrt(search.begin()->second);
  }
  return out;
}

// The dense sampling for the poles: the spacing of the mesh's own vertices (its median edge
// length), so that long edges and large triangles are sampled like the rest. Finer would
// resolve the facets themselves: a convex edge between two flat triangles is a sharp feature,
// the medial axis of the polyhedron reaches it, and a smooth surface tessellated coarsely would
// get a tiny lfs along every edge. Never finer than kLfsFloorFraction * diagonal, and coarser
// when that would give more than kLfsMaxSamples points.
std::vector<SurfaceSample> pole_sampling(const SurfaceMesh& mesh) {
  std::vector<double> lengths;
  lengths.reserve(3 * mesh.faces.size());
  for (const auto& t : mesh.faces)
    for (int k = 0; k < 3; ++k) lengths.push_back(norm(mesh.vertices[t[(k + 1) % 3]] - mesh.vertices[t[k]]));
  std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
  double spacing = std::max(lengths[lengths.size() / 2], kLfsFloorFraction * mesh.bbox_diagonal());
  for (;;) {
    std::vector<SurfaceSample> samples = dense_surface_samples(mesh, spacing);
    if (samples.size() <= kLfsMaxSamples) return samples;
    spacing *= 1.05 * std::sqrt(static_cast<double>(samples.size()) / kLfsMaxSamples);
  }
}

}  // namespace

void lipschitz_envelope(const SurfaceMesh& mesh, std::vector<double>& f) {
  const size_t nv = mesh.vertices.size();
  std::vector<std::vector<int32_t>> adjacent(nv);
  for (const auto& t : mesh.faces)
    for (int k = 0; k < 3; ++k) {
      adjacent[t[k]].push_back(t[(k + 1) % 3]);
      adjacent[t[(k + 1) % 3]].push_back(t[k]);
    }
  // Dijkstra from every vertex at once: a vertex is final when popped with its current value;
  // ties pop in vertex order, so the sequence (and the result) depends on the mesh alone.
  using Entry = std::pair<double, int32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
  for (size_t v = 0; v < nv; ++v) queue.push({f[v], static_cast<int32_t>(v)});
  while (!queue.empty()) {
    const auto [value, u] = queue.top();
    queue.pop();
    if (value > f[u]) continue;
    for (int32_t w : adjacent[u]) {
      const double through = value + norm(mesh.vertices[w] - mesh.vertices[u]);
      if (through < f[w]) {
        f[w] = through;
        queue.push({through, w});
      }
    }
  }
}

std::vector<double> local_feature_size(const SurfaceMesh& mesh) {
  const double diagonal = mesh.bbox_diagonal();
  const std::vector<Vec3> poles = medial_poles(pole_sampling(mesh));
  std::vector<double> lfs = nearest_distances(poles, mesh.vertices);
  for (double& l : lfs) l = std::min(std::max(l, kLfsFloorFraction * diagonal), diagonal);
  lipschitz_envelope(mesh, lfs);
  return lfs;
}

void check_lfs_strength(double strength) {
  if (strength >= 0 && strength <= kLfsMaxStrength) return;
  std::ostringstream message;
  message << "lfs strength must be in [0, " << kLfsMaxStrength << "] (got " << strength << ")";
  fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, message.str());
}

std::vector<double> lfs_density(const SurfaceMesh& mesh, const std::vector<double>& lfs, double strength) {
  check_lfs_strength(strength);
  double smallest = std::numeric_limits<double>::infinity();
  for (const auto& t : mesh.faces)
    for (int32_t v : t) smallest = std::min(smallest, lfs[v]);
  std::vector<double> rho(lfs.size());
  for (size_t v = 0; v < lfs.size(); ++v) rho[v] = std::pow(smallest / lfs[v], 2 * strength);
  return rho;
}

}  // namespace capscatter
