// surface_mesh.cpp — validation and derived quantities of the input surface.
#include "geometry/surface_mesh.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "base/error.h"

namespace capscatter {

double SurfaceMesh::bbox_diagonal() const { return norm(bbox_max - bbox_min); }

double density_at(const SurfaceMesh& mesh, int32_t f, double u, double v) {
  const auto& t = mesh.faces[f];
  return (1 - u - v) * mesh.density[t[0]] + u * mesh.density[t[1]] + v * mesh.density[t[2]];
}

namespace {

// 21-bit-per-axis Morton code of a point in the unit cube: a cheap space-filling order that makes
// consecutive triangles (and so the power-nearest site walks of the RPD) spatially coherent.
uint64_t spread_bits(uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

}  // namespace

uint64_t morton_code(const Vec3& p, const Vec3& lo, double inv_extent) {
  auto q = [&](double c, double l) {
    double s = (c - l) * inv_extent;
    s = std::min(std::max(s, 0.0), 1.0);
    return static_cast<uint64_t>(s * 2097151.0);
  };
  return spread_bits(q(p.x, lo.x)) | spread_bits(q(p.y, lo.y)) << 1 | spread_bits(q(p.z, lo.z)) << 2;
}

SurfaceMesh make_surface_mesh(const double* vertices, int32_t nv, const int32_t* triangles,
                              int32_t nt, const double* density) {
  if (nv <= 0 || !vertices) fail(CAPSCATTER_ERROR_INVALID_MESH, "mesh has no vertices");
  if (nt <= 0 || !triangles) fail(CAPSCATTER_ERROR_INVALID_MESH, "mesh has no triangles");
  SurfaceMesh m;
  m.vertices.resize(nv);
  for (int32_t i = 0; i < nv; ++i) {
    for (int k = 0; k < 3; ++k) {
      const double c = vertices[3 * i + k];
      if (!std::isfinite(c))
        fail(CAPSCATTER_ERROR_INVALID_MESH,
             "vertex " + std::to_string(i) + " has a non-finite coordinate (NaN or inf)");
      m.vertices[i][k] = c;
    }
  }
  m.faces.resize(nt);
  for (int32_t f = 0; f < nt; ++f) {
    for (int k = 0; k < 3; ++k) {
      const int32_t v = triangles[3 * f + k];
      if (v < 0 || v >= nv)
        fail(CAPSCATTER_ERROR_INVALID_MESH, "triangle " + std::to_string(f) + " uses vertex " +
                                                std::to_string(v) + ", out of range [0, " +
                                                std::to_string(nv) + ")");
      m.faces[f][k] = v;
    }
  }
  m.uniform_density = density == nullptr;
  m.density.assign(nv, 1.0);
  if (density) {
    for (int32_t i = 0; i < nv; ++i) {
      const double r = density[i];
      if (!std::isfinite(r))
        fail(CAPSCATTER_ERROR_INVALID_MESH,
             "density of vertex " + std::to_string(i) + " is not finite (NaN or inf)");
      if (r < 0)
        fail(CAPSCATTER_ERROR_INVALID_MESH,
             "density of vertex " + std::to_string(i) + " is negative (" + std::to_string(r) + ")");
      m.density[i] = r;
    }
  }

  m.bbox_min = m.bbox_max = m.vertices[m.faces[0][0]];
  m.face_area.resize(nt);
  m.face_mass.resize(nt);
  m.face_normal.resize(nt);
  m.vertex_normal.assign(nv, Vec3());
  for (int32_t f = 0; f < nt; ++f) {
    const auto& t = m.faces[f];
    const Vec3 &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
    for (int k = 0; k < 3; ++k) {
      const Vec3& p = m.vertices[t[k]];
      for (int d = 0; d < 3; ++d) {
        m.bbox_min[d] = std::min(m.bbox_min[d], p[d]);
        m.bbox_max[d] = std::max(m.bbox_max[d], p[d]);
      }
    }
    const Vec3 n2 = cross(b - a, c - a);  // twice the area, times the unit normal
    const double len = norm(n2);
    m.face_area[f] = 0.5 * len;
    m.face_normal[f] = len > 0 ? (1.0 / len) * n2 : Vec3();
    m.face_mass[f] =
        m.face_area[f] * (m.density[t[0]] + m.density[t[1]] + m.density[t[2]]) / 3.0;
    for (int k = 0; k < 3; ++k) m.vertex_normal[t[k]] += n2;  // area weighted
    m.total_area += m.face_area[f];
    m.total_mass += m.face_mass[f];
  }
  for (auto& n : m.vertex_normal) {
    const double len = norm(n);
    n = len > 0 ? (1.0 / len) * n : Vec3();
  }
  if (!(m.total_area > 0))
    fail(CAPSCATTER_ERROR_INVALID_MESH, "mesh has zero total area (all triangles degenerate)");
  if (!(m.total_mass > 0))
    fail(CAPSCATTER_ERROR_ZERO_MASS, "density is zero everywhere on the mesh (zero total mass)");

  // Non-degenerate faces along a Morton curve of their centroids; zero-area faces carry no mass,
  // no boundary and no Hessian term, so the RPD skips them.
  const Vec3 lo = m.bbox_min;
  const double extent = std::max({m.bbox_max.x - lo.x, m.bbox_max.y - lo.y, m.bbox_max.z - lo.z});
  const double inv_extent = extent > 0 ? 1.0 / extent : 0.0;
  std::vector<std::pair<uint64_t, int32_t>> keyed;
  keyed.reserve(nt);
  for (int32_t f = 0; f < nt; ++f) {
    if (!(m.face_area[f] > 0)) continue;
    const auto& t = m.faces[f];
    const Vec3 c = (1.0 / 3.0) * (m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]);
    keyed.emplace_back(morton_code(c, lo, inv_extent), f);
  }
  std::sort(keyed.begin(), keyed.end());
  m.spatial_order.reserve(keyed.size());
  for (const auto& kf : keyed) m.spatial_order.push_back(kf.second);
  return m;
}

}  // namespace capscatter
