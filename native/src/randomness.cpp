// randomness.cpp — see randomness.h.
#include "randomness.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace capscatter {

double Rng::normal() {
  const double u1 = uniform_open0();
  const double u2 = uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

uint64_t derive_seed(uint64_t seed, uint64_t stream) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

std::vector<uint8_t> detect_regular_regions(const RpdResult& rpd, int32_t* regular_count) {
  const int32_t n = rpd.n;
  std::vector<uint8_t> flag(n, 0);
  int32_t regular = 0;
  for (int32_t i = 0; i < n; ++i) {
    if (rpd.valence[i] != 6) continue;
    bool all6 = true;
    for (int32_t s = rpd.adj_offset[i]; s < rpd.adj_offset[i + 1] && all6; ++s)
      if (rpd.boundary_length[s] > 0 && rpd.valence[rpd.adj_index[s]] != 6) all6 = false;
    if (!all6) continue;
    ++regular;
    flag[i] = 1;
    for (int32_t s = rpd.adj_offset[i]; s < rpd.adj_offset[i + 1]; ++s)
      if (rpd.boundary_length[s] > 0) flag[rpd.adj_index[s]] = 1;
  }
  if (regular_count) *regular_count = regular;
  return flag;
}

namespace {
// Uniform hash grid of the sample positions, for the separation test of a proposed move.
struct PointGrid {
  double cell;
  std::unordered_map<uint64_t, std::vector<int32_t>> buckets;
  static int64_t coord(double x, double cell) { return (int64_t)std::floor(x / cell); }
  static uint64_t key(int64_t a, int64_t b, int64_t c) {
    return ((uint64_t)(a & 0x1FFFFF) << 42) | ((uint64_t)(b & 0x1FFFFF) << 21) | (uint64_t)(c & 0x1FFFFF);
  }
  uint64_t key_of(const Vec3& p) const {
    return key(coord(p.x, cell), coord(p.y, cell), coord(p.z, cell));
  }
  void insert(int32_t i, const Vec3& p) { buckets[key_of(p)].push_back(i); }
  void erase(int32_t i, const Vec3& p) {
    auto& b = buckets[key_of(p)];
    b.erase(std::find(b.begin(), b.end(), i));
  }
  // Squared distance from p to the nearest sample other than `self`, capped at r^2 (r <= cell:
  // the 27 cells around p hold every sample within r).
  double nearest2_within(const Vec3& p, double r, int32_t self, const std::vector<SurfacePoint>& pts) const {
    double best2 = r * r;
    const int64_t cx = coord(p.x, cell), cy = coord(p.y, cell), cz = coord(p.z, cell);
    for (int64_t a = cx - 1; a <= cx + 1; ++a)
      for (int64_t b = cy - 1; b <= cy + 1; ++b)
        for (int64_t c = cz - 1; c <= cz + 1; ++c) {
          auto it = buckets.find(key(a, b, c));
          if (it == buckets.end()) continue;
          for (int32_t j : it->second)
            if (j != self) best2 = std::min(best2, norm2(pts[j].position - p));
        }
    return best2;
  }
  // True if some sample other than `self` lies strictly closer than r (r <= cell) to p.
  bool any_within(const Vec3& p, double r, int32_t self, const std::vector<SurfacePoint>& pts) const {
    return nearest2_within(p, r, self, pts) < r * r;
  }
};

// Unit tangent frame (t1, t2) of the triangle holding p.
void tangent_frame(const SurfaceMesh& mesh, const SurfacePoint& p, Vec3& t1, Vec3& t2) {
  const Vec3 nrm = mesh.face_normal[p.face];
  const auto& f = mesh.faces[p.face];
  t1 = mesh.vertices[f[1]] - mesh.vertices[f[0]];
  t1 = (1.0 / norm(t1)) * t1;
  t2 = cross(nrm, t1);
}
}  // namespace

PerturbStats perturb_samples(const SurfaceProjector& projector, const std::vector<uint8_t>& flags,
                             const std::vector<double>& sigma,
                             const std::vector<double>& min_separation, Rng& rng,
                             std::vector<SurfacePoint>& points) {
  PerturbStats stats;
  const int32_t n = (int32_t)points.size();
  double cell = 0;
  for (int32_t i = 0; i < n; ++i) if (flags[i]) cell = std::max(cell, min_separation[i]);
  PointGrid grid{std::max(cell, 1e-300), {}};
  for (int32_t i = 0; i < n; ++i) grid.insert(i, points[i].position);
  const SurfaceMesh& mesh = projector.mesh();
  for (int32_t i = 0; i < n; ++i) {
    if (!flags[i]) continue;
    ++stats.flagged;
    // Tangent frame of the containing triangle: the offset lies in its plane, so the
    // re-projection onto S moves the sample only by the curvature correction.
    Vec3 t1, t2;
    tangent_frame(mesh, points[i], t1, t2);
    for (int attempt = 0; attempt < 4; ++attempt) {
      const double a = rng.normal() * sigma[i], b = rng.normal() * sigma[i];
      const SurfacePoint cand = projector.project(points[i].position + a * t1 + b * t2, points[i]);
      if (grid.any_within(cand.position, min_separation[i], i, points)) continue;
      grid.erase(i, points[i].position);
      points[i] = cand;
      grid.insert(i, cand.position);
      ++stats.moved;
      break;
    }
  }
  return stats;
}

PerturbStats separate_close_samples(const SurfaceProjector& projector, const std::vector<double>& sigma,
                                    const std::vector<double>& min_separation, Rng& rng,
                                    std::vector<SurfacePoint>& points) {
  constexpr int kAttempts = 8;
  PerturbStats stats;
  const int32_t n = (int32_t)points.size();
  double cell = 0;
  for (int32_t i = 0; i < n; ++i) cell = std::max(cell, min_separation[i]);
  PointGrid grid{std::max(cell, 1e-300), {}};
  for (int32_t i = 0; i < n; ++i) grid.insert(i, points[i].position);
  std::vector<std::pair<double, int32_t>> close;
  for (int32_t i = 0; i < n; ++i) {
    const double r = min_separation[i], d2 = grid.nearest2_within(points[i].position, r, i, points);
    if (d2 < r * r) close.emplace_back(std::sqrt(d2) / r, i);
  }
  std::sort(close.begin(), close.end());
  const SurfaceMesh& mesh = projector.mesh();
  for (const auto& c : close) {
    const int32_t i = c.second;
    ++stats.flagged;
    // Its nearest distance now (an earlier move may have changed it).
    const double r = min_separation[i];
    double best = grid.nearest2_within(points[i].position, r, i, points);  // squared
    if (!(best < r * r)) continue;
    Vec3 t1, t2;
    tangent_frame(mesh, points[i], t1, t2);
    SurfacePoint chosen;
    bool found = false;
    for (int attempt = 0; attempt < kAttempts; ++attempt) {
      const double a = rng.normal() * sigma[i], b = rng.normal() * sigma[i];
      const SurfacePoint cand = projector.project(points[i].position + a * t1 + b * t2, points[i]);
      const double d = grid.nearest2_within(cand.position, r, i, points);
      if (d > best) {
        best = d;
        chosen = cand;
        found = true;
      }
    }
    if (!found) continue;
    grid.erase(i, points[i].position);
    points[i] = chosen;
    grid.insert(i, chosen.position);
    ++stats.moved;
  }
  return stats;
}

}  // namespace capscatter
