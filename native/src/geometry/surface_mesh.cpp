// surface_mesh.cpp — validation and derived quantities of the input surface.
#include "geometry/surface_mesh.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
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

std::string number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", x);
  return buf;
}

// The library computes areas, masses, moments and energies from the coordinates: up to their
// fourth power (areas come from |cross|, a square root of a sum of fourth powers), and the
// solvers square the masses. The mesh's size and mass must keep all of these normal doubles,
// with room for the sample count and the tolerance. The messages name the quantity that would
// leave the range and what to scale.
void check_mesh_scale(const SurfaceMesh& m) {
  double reach = 0;  // largest coordinate magnitude of a vertex used by a triangle
  for (int d = 0; d < 3; ++d) reach = std::max({reach, std::fabs(m.bbox_min[d]), std::fabs(m.bbox_max[d])});
  if (reach > kMaxCoordinate)
    fail(CAPSCATTER_ERROR_INVALID_MESH,
         "mesh coordinates reach " + number(reach) + ", beyond " + number(kMaxCoordinate) +
             " (areas and energies take their 4th power and would overflow): scale the mesh down");
  const double diagonal = m.bbox_diagonal();
  if (!(m.total_area > 0) && !(diagonal > 0 && diagonal < kMinDiagonal))
    fail(CAPSCATTER_ERROR_INVALID_MESH, "mesh has zero total area (all triangles degenerate)");
  if (!(diagonal >= kMinDiagonal))
    fail(CAPSCATTER_ERROR_INVALID_MESH,
         "mesh is too small: bounding-box diagonal " + number(diagonal) + " is below " +
             number(kMinDiagonal) + " (its areas take the 4th power of the size and would underflow): "
             "scale the mesh up");
  // Without a density the mass is the area: then it is the mesh that needs scaling.
  const std::string what = m.uniform_density ? "total area " : "total mass (density integrated over the area) ";
  const std::string fix = m.uniform_density ? "the mesh" : "the density (only its ratios matter to the sampler)";
  if (!(m.total_mass <= kMaxMass))
    fail(CAPSCATTER_ERROR_INVALID_MESH, what + number(m.total_mass) + " is beyond " + number(kMaxMass) +
                                            " (sums of squared masses would overflow): scale down " + fix);
  if (!(m.total_mass > 0))
    fail(CAPSCATTER_ERROR_ZERO_MASS, "density is zero everywhere on the mesh (zero total mass)");
  if (!(m.total_mass >= kMinMass))
    fail(CAPSCATTER_ERROR_INVALID_MESH, what + number(m.total_mass) + " is below " + number(kMinMass) +
                                            " (cell masses and their tolerance would underflow): scale up " + fix);
}

}  // namespace

void check_sites(const SurfaceMesh& mesh, const Vec3* sites, const double* weights, int64_t n,
                 const char* what) {
  const Vec3 center = 0.5 * (mesh.bbox_min + mesh.bbox_max);
  const double diagonal = mesh.bbox_diagonal();
  const double reach = kSiteReach * diagonal, max_weight = reach * reach;
  for (int64_t i = 0; i < n; ++i) {
    const Vec3& x = sites[i];
    const std::string name = std::string(what) + " " + std::to_string(i);
    if (!(std::isfinite(x.x) && std::isfinite(x.y) && std::isfinite(x.z)))
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, name + " has a non-finite coordinate (NaN or inf)");
    const Vec3 d = x - center;
    const double far = std::max({std::fabs(d.x), std::fabs(d.y), std::fabs(d.z)});
    if (!(far <= reach))
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
           name + " lies " + number(far) + " from the mesh's center, more than " + number(kSiteReach) +
               " times its size (bounding-box diagonal " + number(diagonal) + ")");
    if (!weights) continue;
    const double w = weights[i];
    if (!std::isfinite(w))
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "weight of " + name + " is not finite (NaN or inf)");
    if (!(std::fabs(w) <= max_weight))
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
           "weight of " + name + " is " + number(w) + ", beyond +-" + number(max_weight) + " (" +
               number(kSiteReach) + " times the mesh's size, squared): its power distances would "
               "lose every digit");
  }
}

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
  check_mesh_scale(m);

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
