// position_relaxation.cpp — Lloyd step with projection onto the surface (paper 4.3).
//
// Only the Lloyd variant is implemented: in the interleaved loop every position update is
// followed by a weight solve, so the quasi-Newton memory of an L-BFGS would be invalidated every
// round (the energy landscape changes with W); Lloyd needs no line search and hence no extra RPD
// evaluation, which is what the time budget is spent on.
#include "solver/position_relaxation.h"

#include <algorithm>
#include <cmath>

#include "base/parallel.h"

namespace capscatter {

LloydStepStats lloyd_step(const SurfaceProjector& projector, const RpdResult& rpd, int threads,
                          std::vector<SurfacePoint>& points, const std::vector<uint8_t>* mask) {
  return lloyd_step(projector, rpd.mass, rpd.moment, threads, points, mask);
}

LloydStepStats lloyd_step(const SurfaceProjector& projector, const Buffer<double>& mass,
                          const Buffer<Vec3>& moment, int threads, std::vector<SurfacePoint>& points,
                          const std::vector<uint8_t>* mask) {
  const int64_t n = (int64_t)points.size();
  const int64_t chunk = 1024;
  const int64_t chunks = chunk_count(n, chunk);
  std::vector<double> grad2(chunks, 0.0), move2(chunks, 0.0), movemax(chunks, 0.0);
  parallel_chunks(n, chunk, threads, [&](int64_t c, int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i) {
      if (!(mass[i] > 0)) continue;
      const Vec3 bary = (1.0 / mass[i]) * moment[i];
      const Vec3 g = (2.0 * mass[i]) * (points[i].position - bary);
      grad2[c] += norm2(g);
      if (mask && !(*mask)[i]) continue;
      const SurfacePoint q = projector.project_near(bary, points[i]);
      const double d2 = norm2(q.position - points[i].position);
      move2[c] += d2;
      movemax[c] = std::max(movemax[c], d2);
      points[i] = q;
    }
  });
  LloydStepStats s;
  double g2 = 0, m2 = 0, mm = 0;
  for (int64_t c = 0; c < chunks; ++c) { g2 += grad2[c]; m2 += move2[c]; mm = std::max(mm, movemax[c]); }
  s.gradient_norm = std::sqrt(g2);
  s.rms_move = n ? std::sqrt(m2 / n) : 0;
  s.max_move = std::sqrt(mm);
  return s;
}

}  // namespace capscatter
