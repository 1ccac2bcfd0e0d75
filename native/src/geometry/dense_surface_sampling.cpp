// dense_surface_sampling.cpp — mesh vertices plus points on long edges and in large triangles.
#include "geometry/dense_surface_sampling.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

namespace capscatter {

namespace {

Vec3 unit_or_zero(const Vec3& v) {
  const double l = norm(v);
  return l > 0 ? (1.0 / l) * v : Vec3();
}

// Undirected edges of the triangles as (lower, higher) vertex index, sorted, without repeats.
std::vector<std::pair<int32_t, int32_t>> unique_edges(const SurfaceMesh& mesh) {
  std::vector<std::pair<int32_t, int32_t>> edges;
  edges.reserve(3 * mesh.faces.size());
  for (const auto& t : mesh.faces)
    for (int k = 0; k < 3; ++k) {
      const int32_t a = t[k], b = t[(k + 1) % 3];
      if (a != b) edges.push_back(std::minmax(a, b));
    }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  return edges;
}

}  // namespace

std::vector<SurfaceSample> dense_surface_samples(const SurfaceMesh& mesh, double spacing) {
  std::vector<SurfaceSample> out;
  std::vector<char> used(mesh.vertices.size(), 0);
  for (const auto& t : mesh.faces)
    for (int32_t v : t) used[v] = 1;
  for (size_t v = 0; v < used.size(); ++v)
    if (used[v]) out.push_back({mesh.vertices[v], mesh.vertex_normal[v]});

  for (const auto& [a, b] : unique_edges(mesh)) {
    const Vec3 &pa = mesh.vertices[a], &pb = mesh.vertices[b];
    const double length = norm(pb - pa);
    if (!(length > 2 * spacing)) continue;
    const int k = static_cast<int>(std::ceil(length / spacing));
    for (int i = 1; i < k; ++i) {
      const double t = static_cast<double>(i) / k;
      out.push_back({pa + t * (pb - pa),
                     unit_or_zero((1 - t) * mesh.vertex_normal[a] + t * mesh.vertex_normal[b])});
    }
  }

  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& t = mesh.faces[f];
    const std::array<Vec3, 3> p = {mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]};
    const double longest = std::max({norm(p[1] - p[0]), norm(p[2] - p[1]), norm(p[0] - p[2])});
    if (!(longest > 0) || !(2 * mesh.face_area[f] / longest > 2 * spacing)) continue;
    const int k = static_cast<int>(std::ceil(longest / spacing));
    for (int i = 1; i < k; ++i)
      for (int j = 1; i + j < k; ++j)
        out.push_back({p[0] + (static_cast<double>(i) / k) * (p[1] - p[0]) +
                           (static_cast<double>(j) / k) * (p[2] - p[0]),
                       mesh.face_normal[f]});
  }
  return out;
}

}  // namespace capscatter
