// density_masks.cpp — slope, altitude and proximity masks per triangle corner.
#include "geometry/density_masks.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "base/error.h"

namespace capscatter {

namespace {
constexpr double kPi = 3.14159265358979323846;

void check_range(const char* what, double v, double lo, double hi) {
  if (!(v >= lo && v <= hi))
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, std::string("mask ") + what + " must be in [" +
                                                std::to_string(lo) + ", " + std::to_string(hi) +
                                                "], got " + std::to_string(v));
}

double slope_degrees(const SurfaceMesh& mesh, int32_t f) {
  const Vec3& n = mesh.face_normal[f];
  if (norm2(n) == 0) return 0;  // a degenerate triangle carries no area
  return std::acos(std::clamp(n.z / norm(n), -1.0, 1.0)) * (180.0 / kPi);
}
}  // namespace

void check_mask(const DensityMask& m) {
  switch (m.kind) {
    case kMaskSlope:
      check_range("slope min", m.lo, 0, 180);
      check_range("slope max", m.hi, 0, 180);
      check_range("slope falloff", m.falloff, 0, 180);
      break;
    case kMaskAltitude:
      check_range("altitude min", m.lo, -1e12, 1e12);
      check_range("altitude max", m.hi, -1e12, 1e12);
      check_range("altitude falloff", m.falloff, 0, 1e12);
      check_range("altitude z offset", m.z_offset, -1e12, 1e12);
      break;
    case kMaskAvoid:
    case kMaskAttract:
      check_range("proximity distance", m.lo, 0, 1e12);
      check_range("proximity falloff", m.falloff, 0, 1e12);
      return;
    default:
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
           "mask kind must be 0 (slope), 1 (altitude), 2 (avoid) or 3 (attract), got " +
               std::to_string(m.kind));
  }
  if (!(m.lo <= m.hi))
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "mask min (" + std::to_string(m.lo) +
                                                ") is above its max (" + std::to_string(m.hi) + ")");
}

double band_mask(double x, double lo, double hi, double falloff) {
  const double outside = std::max(lo - x, 0.0) + std::max(x - hi, 0.0);
  if (falloff > 0) return std::clamp(1.0 - outside / falloff, 0.0, 1.0);
  return outside <= 0 ? 1.0 : 0.0;
}

std::vector<std::array<double, 3>> mask_corner_values(const SurfaceMesh& mesh,
                                                      const DensityMask& mask,
                                                      const DistanceField* zone, int threads) {
  check_mask(mask);
  const size_t nt = mesh.faces.size();
  std::vector<std::array<double, 3>> out(nt);
  if (mask.kind == kMaskSlope) {
    for (size_t f = 0; f < nt; ++f) {
      const double s = band_mask(slope_degrees(mesh, int32_t(f)), mask.lo, mask.hi, mask.falloff);
      out[f] = {s, s, s};
    }
    return out;
  }
  std::vector<double> at_vertex(mesh.vertices.size());
  if (mask.kind == kMaskAltitude) {
    for (size_t v = 0; v < at_vertex.size(); ++v)
      at_vertex[v] = band_mask(mesh.vertices[v].z + mask.z_offset, mask.lo, mask.hi, mask.falloff);
  } else {
    if (!zone) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "a proximity mask needs a zone");
    const std::vector<double> d = zone->distances(mesh.vertices, threads);
    for (size_t v = 0; v < d.size(); ++v) {
      // AVOID: 0 within lo, 1 from lo + falloff on (a step at lo when falloff is 0).
      const double away = mask.falloff > 0 ? std::clamp((d[v] - mask.lo) / mask.falloff, 0.0, 1.0)
                                           : (d[v] >= mask.lo ? 1.0 : 0.0);
      at_vertex[v] = mask.kind == kMaskAvoid ? away : 1.0 - away;
    }
  }
  for (size_t f = 0; f < nt; ++f)
    for (int k = 0; k < 3; ++k) out[f][k] = at_vertex[mesh.faces[f][k]];
  return out;
}

}  // namespace capscatter
