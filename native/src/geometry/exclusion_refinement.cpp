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
bool needs_split(const DerivedMesh& m, const std::vector<double>& d,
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

using Face = std::array<int32_t, 3>;
using CornerUV = std::array<std::array<double, 2>, 3>;

std::array<double, 2> mid_uv(const std::array<double, 2>& a, const std::array<double, 2>& b) {
  return {0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])};
}

// Split face f (corner barycentrics uv in its parent) by the midpoints of its marked edges
// (mid[k]: midpoint of edge (f[k], f[k+1]) or -1); children keep the winding.
void split_face(const std::vector<Vec3>& x, const Face& f, const CornerUV& uv,
                const std::array<int32_t, 3>& mid, std::vector<Face>& faces,
                std::vector<CornerUV>& uvs) {
  auto emit = [&](int32_t a, int32_t b, int32_t c, const std::array<double, 2>& ua,
                  const std::array<double, 2>& ub, const std::array<double, 2>& uc) {
    faces.push_back({a, b, c});
    uvs.push_back({ua, ub, uc});
  };
  const int marked = (mid[0] >= 0) + (mid[1] >= 0) + (mid[2] >= 0);
  std::array<std::array<double, 2>, 3> muv;
  for (int k = 0; k < 3; ++k) muv[k] = mid_uv(uv[k], uv[(k + 1) % 3]);
  if (marked == 0) {
    emit(f[0], f[1], f[2], uv[0], uv[1], uv[2]);
  } else if (marked == 3) {
    emit(f[0], mid[0], mid[2], uv[0], muv[0], muv[2]);
    emit(mid[0], f[1], mid[1], muv[0], uv[1], muv[1]);
    emit(mid[2], mid[1], f[2], muv[2], muv[1], uv[2]);
    emit(mid[0], mid[1], mid[2], muv[0], muv[1], muv[2]);
  } else if (marked == 1) {
    const int k = mid[0] >= 0 ? 0 : mid[1] >= 0 ? 1 : 2;  // the split edge, as (a, b)
    const int kb = (k + 1) % 3, kc = (k + 2) % 3;
    emit(f[k], mid[k], f[kc], uv[k], muv[k], uv[kc]);
    emit(mid[k], f[kb], f[kc], muv[k], uv[kb], uv[kc]);
  } else {
    const int j = mid[0] < 0 ? 0 : mid[1] < 0 ? 1 : 2;  // the unsplit edge, as (c, a)
    const int s = (j + 1) % 3, sb = (s + 1) % 3, sc = (s + 2) % 3;
    const int32_t a = f[s], b = f[sb], c = f[sc];
    const int32_t m1 = mid[s], m2 = mid[sb];  // on (a, b) and (b, c)
    emit(m1, b, m2, muv[s], uv[sb], muv[sb]);
    if (norm2(x[m2] - x[a]) <= norm2(x[c] - x[m1])) {  // the shorter diagonal of a m1 m2 c
      emit(a, m1, m2, uv[s], muv[s], muv[sb]);
      emit(a, m2, c, uv[s], muv[sb], uv[sc]);
    } else {
      emit(a, m1, c, uv[s], muv[s], uv[sc]);
      emit(m1, m2, c, muv[s], muv[sb], uv[sc]);
    }
  }
}

// One pass: mark every edge of the faces that need a split, then split all faces on their
// marked edges. Returns false when no face needed one.
bool refine_once(DerivedMesh& m, std::vector<double>& d, const DistanceField& zone, double r,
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
  std::vector<Face> faces;
  std::vector<CornerUV> uvs;
  std::vector<int32_t> parent;
  faces.reserve(m.faces.size() + 3 * midpoint.size());
  for (size_t i = 0; i < m.faces.size(); ++i) {
    const Face& f = m.faces[i];
    std::array<int32_t, 3> mid;
    for (int k = 0; k < 3; ++k) {
      const auto it = midpoint.find(edge_key(f[k], f[(k + 1) % 3]));
      mid[k] = it == midpoint.end() ? -1 : it->second;
    }
    split_face(m.vertices, f, m.parent_uv[i], mid, faces, uvs);
    parent.resize(faces.size(), m.parent[i]);
  }
  if (int64_t(faces.size()) > max_faces) too_fine(tolerance, max_faces);
  m.faces.swap(faces);
  m.parent_uv.swap(uvs);
  m.parent.swap(parent);
  const std::vector<Vec3> added(m.vertices.begin() + nv0, m.vertices.end());
  const std::vector<double> dist = zone.distances(added, threads);
  d.insert(d.end(), dist.begin(), dist.end());
  return true;
}

}  // namespace

DerivedMesh exclude_zone(const SurfaceMesh& mesh, const DistanceField& zone, double distance,
                         double tolerance, int threads, int64_t max_faces) {
  if (!(distance >= 0) || !std::isfinite(distance))
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
         "exclusion distance must be a finite number >= 0, got " + std::to_string(distance));
  if (!(tolerance > 0) || !std::isfinite(tolerance))
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
         "exclusion tolerance must be a finite number > 0, got " + std::to_string(tolerance));
  DerivedMesh m;
  m.vertices = mesh.vertices;
  m.faces = mesh.faces;
  m.density = mesh.density;
  m.parent.resize(mesh.faces.size());
  for (size_t f = 0; f < mesh.faces.size(); ++f) m.parent[f] = int32_t(f);
  m.parent_uv.assign(mesh.faces.size(), {{{0, 0}, {1, 0}, {0, 1}}});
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
