// combined_round.cpp — see combined_round.h.
//
// Implementation notes
//  * First-order cells. Raising w_i against w_j moves their bisector towards x_j: cell i gains
//    a strip of width (dw_i - dw_j) / (2 |d|) along the shared boundary, so
//    dm_i = sum_j c_ij (dw_i - dw_j) and dM_i = sum_j g_ij (dw_i - dw_j), with c_ij the
//    Hessian coupling and g_ij the same boundary integral weighted by the position
//    (restricted_power_diagram.h). The predicted barycenter is M'_i / m'_i.
//  * Keeping the diagram. Site i moving from x_i to x_i' changes its power at p by
//    |p - x_i'|^2 - |p - x_i|^2 - dw_i. The bisector of (i, j) stays at p if both change alike
//    there, i.e. dw_i - dw_j = a_ij - a_ji with a_ij = |x_i' - p|^2 - |x_i - p|^2. Taking p as
//    the density-weighted centroid of the shared boundary (g_ij / c_ij) and weighting each face
//    by c_ij (how much mass it moves per unit weight), the least-squares dw solves the same
//    Laplacian as Newton: L dw = r, r_i = sum_j c_ij (a_ij - a_ji). For a pure translation
//    d of every site, this is dw_i = 2 d.x_i + const: the weight field that moves the cells by
//    -d relative to their sites, i.e. keeps them where they were.
#include "solver/combined_round.h"

#include <algorithm>
#include <cmath>

#include "base/error.h"
#include "base/parallel.h"
#include "solver/weight_solver.h"

namespace capscatter {

namespace {
// The two linear solves of a round (Newton direction, diagram-keeping weights) are steps of a
// heuristic that the next evaluation checks, so they stop at 1% relative residual or 150 CG
// iterations. The cap is for the Jacobi-preconditioned solves of small systems (the multigrid
// reaches 1% in a few iterations), whose smooth modes would otherwise take most of a round
// without saving evaluations (bench/README.md).
constexpr double kRoundSolveTolerance = 1e-2;
constexpr int kRoundSolveIterations = 150;
}  // namespace

// Newton direction at the evaluated state, scaled so that no power bisector moves by more than
// trust / 2 site distances: |alpha (dw_i - dw_j)| <= trust |x_i - x_j|^2 on every RRT edge (a
// bisector moves by (dw_i - dw_j) / (2 |x_i - x_j|)).
std::vector<double> trusted_newton_direction(const RpdResult& rpd, const CouplingLaplacian& laplacian,
                                             const std::vector<double>& targets,
                                             const std::vector<SurfacePoint>& points, double trust,
                                             const std::vector<uint8_t>* held) {
  std::vector<double> dw;
  newton_direction(rpd, targets, laplacian, kRoundSolveTolerance, kRoundSolveIterations, dw, held);
  double alpha = 1;
  for (int32_t i = 0; i < rpd.n; ++i)
    for (int32_t s = rpd.adj_offset[i]; s < rpd.adj_offset[i + 1]; ++s) {
      const int32_t j = rpd.adj_index[s];
      if (j <= i || !(rpd.boundary_length[s] > 0)) continue;
      const double dd = std::abs(dw[i] - dw[j]);
      const double lim = trust * norm2(points[i].position - points[j].position);
      if (dd * alpha > lim) alpha = lim / dd;
    }
  for (double& d : dw) d *= alpha;
  return dw;
}

// Masses and moments of the cells after the weight step dw, to first order in dw (RPD couplings
// c_ij and their moments g_ij): dm_i = sum_j c_ij (dw_i - dw_j), dM_i = sum_j g_ij (dw_i - dw_j).
// A cell predicted to lose more than half of its mass keeps its current values: the first-order
// model is not to be trusted that far.
void predict_cells(const RpdResult& rpd, const std::vector<double>& dw, int threads, Buffer<double>& mass,
                   Buffer<Vec3>& moment) {
  const int32_t n = rpd.n;
  mass.resize(n);
  moment.resize(n);
  parallel_chunks(n, 4096, threads, [&](int64_t, int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i) {
      double dm = 0;
      Vec3 dM;
      for (int32_t s = rpd.adj_offset[i]; s < rpd.adj_offset[i + 1]; ++s) {
        const double step = dw[i] - dw[rpd.adj_index[s]];
        dm += rpd.coupling[s] * step;
        dM += step * rpd.coupling_moment[s];
      }
      const bool trusted = rpd.mass[i] + dm > 0.5 * rpd.mass[i];
      mass[i] = trusted ? rpd.mass[i] + dm : rpd.mass[i];
      moment[i] = trusted ? rpd.moment[i] + dM : rpd.moment[i];
    }
  });
}

// Weight change that keeps the power diagram in place while the sites move from `before` to
// `after`: on every restricted face (i, j), with p_ij its density-weighted centroid
// (g_ij / c_ij), the power difference of i and j at p_ij is kept, i.e.
//   dw_i - dw_j = a_ij - a_ji,   a_ij = |x_i' - p_ij|^2 - |x_i - p_ij|^2,
// in the least-squares sense with weights c_ij: L dw = r, r_i = sum_j c_ij (a_ij - a_ji).
std::vector<double> diagram_keeping_weights(const RpdResult& rpd, const CouplingLaplacian& laplacian,
                                            const std::vector<Vec3>& before,
                                            const std::vector<SurfacePoint>& after,
                                            const std::vector<uint8_t>* held) {
  const int32_t n = rpd.n;
  std::vector<double> rhs(n, 0.0), dw;
  for (int32_t i = 0; i < n; ++i)
    for (int32_t s = rpd.adj_offset[i]; s < rpd.adj_offset[i + 1] && !(held && (*held)[i]); ++s) {
      const double c = rpd.coupling[s];
      if (!(c > 0)) continue;
      const int32_t j = rpd.adj_index[s];
      const Vec3 p = (1.0 / c) * rpd.coupling_moment[s];
      const double ai = norm2(after[i].position - p) - norm2(before[i] - p);
      const double aj = norm2(after[j].position - p) - norm2(before[j] - p);
      rhs[i] += c * (ai - aj);
    }
  laplacian.solve(rhs, dw, kRoundSolveTolerance, kRoundSolveIterations);
  if (held)
    for (int32_t i = 0; i < n; ++i)
      if ((*held)[i]) dw[i] = 0;
  return dw;
}

// One combined round at the evaluated state `rpd` (which must carry coupling moments): moves the
// (masked) sites to the barycenters their cells will have after the trusted Newton step, and
// adds that step and the diagram-keeping change to the weights.
LloydStepStats combined_round(const SurfaceProjector& projector, const RpdResult& rpd,
                              const std::vector<double>& targets, double trust, int threads,
                              const std::vector<uint8_t>* mask, bool hold_unmasked,
                              std::vector<SurfacePoint>& points, std::vector<double>& weights,
                              const PositionConstraint& constrain, const std::function<void()>& step_done,
                              std::shared_ptr<const SmoothedAggregation>* preconditioner) {
  if (rpd.coupling_moment.size() != rpd.adj_index.size())
    fail(CAPSCATTER_ERROR_INTERNAL, "combined round on an evaluation without coupling moments");
  std::vector<uint8_t> held_flags;
  if (mask && hold_unmasked) {
    held_flags.resize(rpd.n);
    for (int32_t i = 0; i < rpd.n; ++i) held_flags[i] = !(*mask)[i];
  }
  const std::vector<uint8_t>* held = held_flags.empty() ? nullptr : &held_flags;
  // One assembly for the round's two solves.
  const CouplingLaplacian laplacian(rpd, held, step_done, preconditioner ? *preconditioner : nullptr);
  if (preconditioner) *preconditioner = laplacian.multigrid();
  if (step_done) step_done();
  const std::vector<double> dw = trusted_newton_direction(rpd, laplacian, targets, points, trust, held);
  if (step_done) step_done();
  Buffer<double> mass;
  Buffer<Vec3> moment;
  predict_cells(rpd, dw, threads, mass, moment);
  const std::vector<Vec3> before = positions_of(points);
  const LloydStepStats move = lloyd_step(projector, mass, moment, threads, points, mask);
  if (constrain) constrain(points);
  if (step_done) step_done();
  const std::vector<double> keep = diagram_keeping_weights(rpd, laplacian, before, points, held);
  for (size_t i = 0; i < weights.size(); ++i)
    if (!(held && (*held)[i])) weights[i] += dw[i] + keep[i];
  return move;
}

}  // namespace capscatter
