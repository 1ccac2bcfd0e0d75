// randomness.cpp — see randomness.h.
#include "sampling/randomness.h"

#include "base/trace.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace capscatter {

namespace {
constexpr double kNoiseSigma = 0.3;         // perturbation: Gaussian sigma / local spacing
constexpr double kNoiseSeparation = 0.7;    // perturbation: min distance / local spacing
constexpr double kSeparationTarget = 0.75;  // separation: wanted nearest distance / local spacing
constexpr int kSeparationPasses = 6;
}  // namespace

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
// Hash grid of the sample positions, for the separation tests of proposed moves: cells of
// side `cell` hashed into 2^k chains (head per bucket, next per sample), so a query is 27
// bucket walks with no allocation, and a move is an unlink and a link.
struct PointGrid {
  PointGrid(double cell_size, const std::vector<SurfacePoint>& pts) : cell(cell_size), points(pts) {
    const size_t n = pts.size();
    size_t size = 16;
    while (size < 2 * n) size *= 2;
    mask = size - 1;
    head.assign(size, -1);
    next.assign(n, -1);
    for (size_t i = 0; i < n; ++i) link(static_cast<int32_t>(i));
  }
  // Clamped to +-2^52 (a 1-Lipschitz map, so samples closer than a cell stay in neighbouring
  // cells): the cast and the +-1 neighbour offsets stay defined whatever cell / x is.
  int64_t coord(double x) const {
    const double c = std::floor(x / cell), limit = 4503599627370496.0;
    return static_cast<int64_t>(c > limit ? limit : (c > -limit ? c : -limit));
  }
  size_t bucket(int64_t a, int64_t b, int64_t c) const {
    uint64_t h = static_cast<uint64_t>(a) * 0x9E3779B97F4A7C15ull;
    h ^= static_cast<uint64_t>(b) * 0xC2B2AE3D27D4EB4Full + (h >> 29);
    h ^= static_cast<uint64_t>(c) * 0x165667B19E3779F9ull + (h >> 31);
    return static_cast<size_t>(h ^ (h >> 32)) & mask;
  }
  size_t bucket_of(const Vec3& p) const { return bucket(coord(p.x), coord(p.y), coord(p.z)); }
  // Sample i, at its current points[i], into / out of the grid.
  void link(int32_t i) {
    const size_t b = bucket_of(points[i].position);
    next[i] = head[b];
    head[b] = i;
  }
  void unlink(int32_t i) {
    int32_t* at = &head[bucket_of(points[i].position)];
    while (*at != i) at = &next[*at];
    *at = next[i];
  }
  // Squared distance from p to the nearest sample other than `self`, capped at r^2 (r <= cell:
  // the 27 cells around p hold every sample within r; a bucket may also hold other cells'
  // samples, which only cost a distance test).
  double nearest2_within(const Vec3& p, double r, int32_t self) const {
    double best2 = r * r;
    const int64_t cx = coord(p.x), cy = coord(p.y), cz = coord(p.z);
    for (int64_t a = cx - 1; a <= cx + 1; ++a)
      for (int64_t b = cy - 1; b <= cy + 1; ++b)
        for (int64_t c = cz - 1; c <= cz + 1; ++c)
          for (int32_t j = head[bucket(a, b, c)]; j >= 0; j = next[j])
            if (j != self) best2 = std::min(best2, norm2(points[j].position - p));
    return best2;
  }
  // Calls f(j, squared distance) once for every sample j != self closer than r (r <= cell) to
  // p: a sample is taken from its own cell only (two of the 27 cells may share a bucket).
  template <class F>
  void for_each_within(const Vec3& p, double r, int32_t self, F&& f) const {
    const int64_t cx = coord(p.x), cy = coord(p.y), cz = coord(p.z);
    for (int64_t a = cx - 1; a <= cx + 1; ++a)
      for (int64_t b = cy - 1; b <= cy + 1; ++b)
        for (int64_t c = cz - 1; c <= cz + 1; ++c)
          for (int32_t j = head[bucket(a, b, c)]; j >= 0; j = next[j]) {
            if (j == self) continue;
            const Vec3& q = points[j].position;
            if (coord(q.x) != a || coord(q.y) != b || coord(q.z) != c) continue;
            const double d2 = norm2(q - p);
            if (d2 < r * r) f(j, d2);
          }
  }
  // True if some sample other than `self` lies strictly closer than r (r <= cell) to p.
  bool any_within(const Vec3& p, double r, int32_t self) const { return nearest2_within(p, r, self) < r * r; }

  double cell;
  const std::vector<SurfacePoint>& points;
  size_t mask = 0;
  std::vector<int32_t> head, next;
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
                             std::vector<SurfacePoint>& points, const std::function<void()>& step_done) {
  PerturbStats stats;
  const int32_t n = (int32_t)points.size();
  double cell = 0;
  for (int32_t i = 0; i < n; ++i) if (flags[i]) cell = std::max(cell, min_separation[i]);
  PointGrid grid(std::max(cell, 1e-300), points);
  const SurfaceMesh& mesh = projector.mesh();
  for (int32_t i = 0; i < n; ++i) {
    if (!flags[i]) continue;
    if (++stats.flagged % kRandomnessReportSamples == 0 && step_done) step_done();
    // Tangent frame of the containing triangle: the offset lies in its plane, so the
    // re-projection onto S moves the sample only by the curvature correction.
    Vec3 t1, t2;
    tangent_frame(mesh, points[i], t1, t2);
    for (int attempt = 0; attempt < 4; ++attempt) {
      const double a = rng.normal() * sigma[i], b = rng.normal() * sigma[i];
      const SurfacePoint cand = projector.project_near(points[i].position + a * t1 + b * t2, points[i]);
      if (grid.any_within(cand.position, min_separation[i], i)) continue;
      grid.unlink(i);
      points[i] = cand;
      grid.link(i);
      ++stats.moved;
      break;
    }
  }
  return stats;
}

PerturbStats separate_close_samples(const SurfaceProjector& projector, const std::vector<double>& sigma,
                                    const std::vector<double>& min_separation, int passes, Rng& rng,
                                    std::vector<SurfacePoint>& points, const std::function<void()>& step_done) {
  constexpr int kAttempts = 4;
  PerturbStats stats;
  const int32_t n = (int32_t)points.size();
  double cell = 0;
  for (int32_t i = 0; i < n; ++i) cell = std::max(cell, min_separation[i]);
  PointGrid grid(std::max(cell, 1e-300), points);
  const SurfaceMesh& mesh = projector.mesh();
  std::vector<std::pair<double, int32_t>> close;
  for (int pass = 0; pass < passes; ++pass) {
    close.clear();
    for (int32_t i = 0; i < n; ++i) {
      const double r = min_separation[i], d2 = grid.nearest2_within(points[i].position, r, i);
      if (d2 < r * r) close.emplace_back(std::sqrt(d2) / r, i);
    }
    if (step_done) step_done();
    if (close.empty()) break;
    std::sort(close.begin(), close.end());
    if (trace_enabled())
      std::fprintf(stderr, "[capscatter] separation pass %d: %zu samples too close (worst %.3f of the target)\n",
                   pass, close.size(), close[0].first);
    for (const auto& c : close) {
      const int32_t i = c.second;
      if (++stats.flagged % kRandomnessReportSamples == 0 && step_done) step_done();
      // Its nearest distance now (an earlier move may have changed it).
      const double r = min_separation[i];
      double best = grid.nearest2_within(points[i].position, r, i);  // squared
      if (!(best < r * r)) continue;
      Vec3 t1, t2;
      tangent_frame(mesh, points[i], t1, t2);
      SurfacePoint chosen;
      bool found = false;
      auto consider = [&](const Vec3& q) {
        const SurfacePoint cand = projector.project_near(q, points[i]);
        const double d = grid.nearest2_within(cand.position, r, i);
        if (d > best) {
          best = d;
          chosen = cand;
          found = true;
        }
      };
      // Repulsion: away from every sample closer than r, each by its overlap, in the tangent
      // plane; half and a quarter of that push (the full one overshoots into the next sample).
      const Vec3& xi = points[i].position;
      Vec3 push;
      grid.for_each_within(xi, r, i, [&](int32_t j, double d2) {
        const double d = std::sqrt(d2);
        if (d > 0) push += ((r - d) / d) * (xi - points[j].position);
      });
      const Vec3& nrm = mesh.face_normal[points[i].face];
      push = push - dot(push, nrm) * nrm;
      consider(xi + 0.5 * push);
      consider(xi + 0.25 * push);
      // Then Gaussian tries (a sample boxed in by its neighbours can only escape sideways).
      for (int attempt = 0; attempt < kAttempts; ++attempt) {
        const double a = rng.normal() * sigma[i], b = rng.normal() * sigma[i];
        consider(xi + a * t1 + b * t2);
      }
      if (!found) continue;
      grid.unlink(i);
      points[i] = chosen;
      grid.link(i);
      ++stats.moved;
    }
  }
  return stats;
}

std::vector<double> local_spacings(const SurfaceMesh& mesh, const std::vector<double>& targets,
                                   const std::vector<SurfacePoint>& points) {
  std::vector<double> out(targets.size());
  for (size_t i = 0; i < targets.size(); ++i) {
    double area = targets[i] * mesh.total_area / mesh.total_mass;
    if (!mesh.uniform_density && points[i].face >= 0) {
      const double rho = density_at(mesh, points[i].face, points[i].u, points[i].v);
      if (rho > 0) area = targets[i] / rho;
    }
    out[i] = std::sqrt(2.0 * area / std::sqrt(3.0));
  }
  return out;
}

RandomnessStats improve_randomness(const SurfaceProjector& projector, std::vector<uint8_t> flags,
                                   const std::vector<double>& spacing, uint64_t seed,
                                   std::vector<SurfacePoint>& points, const std::function<void()>& step_done,
                                   const std::vector<uint8_t>* held) {
  const size_t n = points.size();
  std::vector<double> sigma(n), sep(n), target(n);
  for (size_t i = 0; i < n; ++i) {
    sigma[i] = kNoiseSigma * spacing[i];
    sep[i] = kNoiseSeparation * spacing[i];
    target[i] = kSeparationTarget * spacing[i];
    if (held && (*held)[i]) {  // never flagged, never too close (so never visited)
      flags[i] = 0;
      target[i] = 0;
    }
  }
  RandomnessStats st;
  Rng rng(derive_seed(seed, 0xa11ce5ull));
  st.perturbed = perturb_samples(projector, flags, sigma, sep, rng, points, step_done).moved;
  if (step_done) step_done();
  Rng separation_rng(derive_seed(seed, 0x5e9a7a7eull));
  st.separated = separate_close_samples(projector, sigma, target, kSeparationPasses, separation_rng, points, step_done).moved;
  return st;
}

}  // namespace capscatter
