// exclusion_refinement.cpp — midpoint subdivision near the zone, then the zeroed band.
#include "geometry/exclusion_refinement.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_map>

#include "base/error.h"

namespace capscatter {

namespace {

double longest_edge(const std::vector<Vec3>& x, const std::array<int32_t, 3>& f) {
  return std::sqrt(std::max({norm2(x[f[1]] - x[f[0]]), norm2(x[f[2]] - x[f[1]]),
                             norm2(x[f[0]] - x[f[2]])}));
}

// Does f still meet the band with an edge longer than the tolerance?
bool needs_split(const RefinedMesh& m, const std::vector<double>& d,
                 const std::array<int32_t, 3>& f, double r, double tolerance) {
  const double len = longest_edge(m.vertices, f);
  if (!(len > tolerance)) return false;
  const double dmin = std::min({d[f[0]], d[f[1]], d[f[2]]});
  const double dmax = std::max({d[f[0]], d[f[1]], d[f[2]]});
  const bool massive = m.density[f[0]] > 0 || m.density[f[1]] > 0 || m.density[f[2]] > 0;
  return massive && dmin < r + len && dmax >= r;
}

[[noreturn]] void too_fine(double tolerance, int64_t max_faces) {
  fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
       "exclusion: refining the band to the tolerance " + std::to_string(tolerance) +
           " needs more than " + std::to_string(max_faces) + " triangles; raise the tolerance");
}

uint64_t edge_key(int32_t a, int32_t b) {
  if (a > b) std::swap(a, b);
  return (uint64_t(uint32_t(a)) << 32) | uint32_t(b);
}

// Split f by the midpoints of its marked edges (mid[k]: midpoint of edge (f[k], f[k+1]) or -1).
void split_face(const std::vector<Vec3>& x, const std::array<int32_t, 3>& f,
                const std::array<int32_t, 3>& mid, std::vector<std::array<int32_t, 3>>& out) {
  const int marked = (mid[0] >= 0) + (mid[1] >= 0) + (mid[2] >= 0);
  if (marked == 0) {
    out.push_back(f);
  } else if (marked == 3) {
    out.push_back({f[0], mid[0], mid[2]});
    out.push_back({mid[0], f[1], mid[1]});
    out.push_back({mid[2], mid[1], f[2]});
    out.push_back({mid[0], mid[1], mid[2]});
  } else if (marked == 1) {
    const int k = mid[0] >= 0 ? 0 : mid[1] >= 0 ? 1 : 2;  // the split edge, as (a, b)
    const int32_t a = f[k], b = f[(k + 1) % 3], c = f[(k + 2) % 3], m = mid[k];
    out.push_back({a, m, c});
    out.push_back({m, b, c});
  } else {
    const int j = mid[0] < 0 ? 0 : mid[1] < 0 ? 1 : 2;  // the unsplit edge, as (c, a)
    const int s = (j + 1) % 3;
    const int32_t a = f[s], b = f[(s + 1) % 3], c = f[(s + 2) % 3];
    const int32_t m1 = mid[s], m2 = mid[(s + 1) % 3];  // on (a, b) and (b, c)
    out.push_back({m1, b, m2});
    if (norm2(x[m2] - x[a]) <= norm2(x[c] - x[m1])) {  // the shorter diagonal of a m1 m2 c
      out.push_back({a, m1, m2});
      out.push_back({a, m2, c});
    } else {
      out.push_back({a, m1, c});
      out.push_back({m1, m2, c});
    }
  }
}

// One pass: mark every edge of the faces that need a split, then split all faces on their
// marked edges. Returns false when no face needed one.
bool refine_once(RefinedMesh& m, std::vector<double>& d, const DistanceField& zone, double r,
                 double tolerance, int threads, int64_t max_faces) {
  std::unordered_map<uint64_t, int32_t> midpoint;
  const size_t nv0 = m.vertices.size();
  for (const auto& f : m.faces) {
    if (!needs_split(m, d, f, r, tolerance)) continue;
    for (int k = 0; k < 3; ++k) {
      const int32_t a = f[k], b = f[(k + 1) % 3];
      auto [it, added] = midpoint.emplace(edge_key(a, b), int32_t(m.vertices.size()));
      if (!added) continue;
      if (m.vertices.size() >= size_t(INT32_MAX))
        fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "exclusion: too many vertices; raise the tolerance");
      m.vertices.push_back(0.5 * (m.vertices[a] + m.vertices[b]));
      m.density.push_back(0.5 * (m.density[a] + m.density[b]));
    }
  }
  if (midpoint.empty()) return false;
  // Each midpoint adds at least one triangle: a refinement too fine fails before it splits.
  if (int64_t(m.faces.size()) + int64_t(midpoint.size()) > max_faces) too_fine(tolerance, max_faces);
  std::vector<std::array<int32_t, 3>> faces;
  faces.reserve(m.faces.size() + 3 * midpoint.size());
  for (const auto& f : m.faces) {
    std::array<int32_t, 3> mid;
    for (int k = 0; k < 3; ++k) {
      const auto it = midpoint.find(edge_key(f[k], f[(k + 1) % 3]));
      mid[k] = it == midpoint.end() ? -1 : it->second;
    }
    split_face(m.vertices, f, mid, faces);
  }
  if (int64_t(faces.size()) > max_faces) too_fine(tolerance, max_faces);
  m.faces.swap(faces);
  const std::vector<Vec3> added(m.vertices.begin() + nv0, m.vertices.end());
  const std::vector<double> dist = zone.distances(added, threads);
  d.insert(d.end(), dist.begin(), dist.end());
  return true;
}

}  // namespace

RefinedMesh exclude_zone(const SurfaceMesh& mesh, const DistanceField& zone, double distance,
                         double tolerance, int threads, int64_t max_faces) {
  if (!(distance >= 0) || !std::isfinite(distance))
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
         "exclusion distance must be a finite number >= 0, got " + std::to_string(distance));
  if (!(tolerance > 0) || !std::isfinite(tolerance))
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
         "exclusion tolerance must be a finite number > 0, got " + std::to_string(tolerance));
  RefinedMesh m{mesh.vertices, mesh.faces, mesh.density};
  std::vector<double> d = zone.distances(m.vertices, threads);
  while (refine_once(m, d, zone, distance, tolerance, threads, max_faces)) {
  }
  std::vector<double> reach(m.vertices.size(), 0.0);  // L(v): the longest edge at v
  for (const auto& f : m.faces)
    for (int k = 0; k < 3; ++k) {
      const int32_t a = f[k], b = f[(k + 1) % 3];
      const double len = std::sqrt(norm2(m.vertices[b] - m.vertices[a]));
      reach[a] = std::max(reach[a], len);
      reach[b] = std::max(reach[b], len);
    }
  for (size_t v = 0; v < m.vertices.size(); ++v)
    if (d[v] < distance + reach[v]) m.density[v] = 0.0;
  return m;
}

}  // namespace capscatter
