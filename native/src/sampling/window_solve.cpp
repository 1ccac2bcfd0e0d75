// window_solve.cpp — free samples of a window solved with held neighbours (window_solve.h).
//
// Implementation notes
//  * Rounds. Each Lloyd round solves the free weights loosely (kRoundTolerance, as the paper's
//    schedule; a solve that stops short goes on to the move unless a free cell is empty) and
//    moves the free samples to their cells' barycenters, projected onto the window surface; the
//    held samples never move. The final solve reaches kFinalToleranceFactor of the
//    tolerance, so that an independent evaluation of the same diagram (rounding about 1e-12)
//    still meets it.
//  * Randomness (optional). After the rounds the free samples get the sampler's randomness
//    improvement (randomness.h; regular regions seen by the last round's diagram), so samples
//    relaxed across a seam end up like those the sampler left inside the tiles.
//  * A free cell empty at the start (free weights far from the held ones' gauge, e.g. a tile
//    solved on its own, or held samples of larger capacities and so larger weights) is
//    recovered once by giving every free sample the largest held weight W: a free site x_i then
//    has power -W at itself, and every other site j power |x_i - x_j|^2 - w_j > -W there (w_j <=
//    W, x_j != x_i), so each free site on the surface owns a neighbourhood of itself. A mean
//    held weight does not: a held site of larger weight nearby can still hide a free one.
#include "sampling/window_solve.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "base/error.h"
#include "base/json.h"
#include "diagram/power_triangulation.h"
#include "sampling/randomness.h"
#include "solver/position_relaxation.h"
#include "solver/weight_solver.h"

namespace capscatter {

namespace {

constexpr double kRoundTolerance = 5e-2;
constexpr double kFinalToleranceFactor = 0.9;
constexpr double kLocalProjectionReach = 0.1;  // x spacing (surface_projection.h)

void check_window_input(const SurfaceMesh& mesh, const std::vector<Vec3>& sites, const std::vector<double>& weights,
                        const std::vector<double>& targets, const std::vector<uint8_t>& held) {
  const size_t n = sites.size();
  if (weights.size() != n || targets.size() != n || held.size() != n)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "window arrays differ in size");
  check_sites(mesh, sites.data(), weights.data(), (int64_t)n, "window site");
  int64_t free_count = 0;
  for (size_t i = 0; i < n; ++i) {
    if (held[i]) continue;
    ++free_count;
    if (!(std::isfinite(targets[i]) && targets[i] > 0))
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "window target " + std::to_string(i) + " is not a positive number");
  }
  if (free_count == 0) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "window has no free sample");
}

bool has_empty_free_cell(const RpdResult& rpd, const std::vector<uint8_t>& held) {
  if (rpd.n != (int32_t)held.size()) return false;
  for (int32_t i = 0; i < rpd.n; ++i)
    if (!held[i] && !(rpd.mass[i] > 0)) return true;
  return false;
}

// Free weights := the largest held weight (0 without held samples).
void reset_free_weights(const std::vector<uint8_t>& held, std::vector<double>& w) {
  double top = -std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < w.size(); ++i)
    if (held[i]) top = std::max(top, w[i]);
  if (!std::isfinite(top)) top = 0.0;
  for (size_t i = 0; i < w.size(); ++i)
    if (!held[i]) w[i] = top;
}

}  // namespace

WindowResult solve_window(const SurfaceMesh& mesh, const std::vector<Vec3>& sites,
                          const std::vector<double>& weights, const std::vector<double>& targets,
                          const std::vector<uint8_t>& held, const WindowOptions& options) {
  check_window_input(mesh, sites, weights, targets, held);
  const int32_t n = (int32_t)sites.size();
  const double spacing = std::sqrt(2.0 * mesh.total_area / (std::sqrt(3.0) * n));
  SurfaceProjector projector(mesh, kLocalProjectionReach * spacing);
  std::vector<SurfacePoint> points(n);
  std::vector<uint8_t> free_mask(n);
  for (int32_t i = 0; i < n; ++i) {
    free_mask[i] = !held[i];
    if (held[i]) points[i].position = sites[i];
    else points[i] = projector.project(sites[i]);
  }
  WindowResult out;
  out.weights = weights;
  const int expected = 4 * (options.lloyd_rounds + 1) + 4;
  auto report = [&] {
    if (options.progress && options.progress("window", std::min(0.99, (double)out.evaluations / expected)))
      fail(CAPSCATTER_ERROR_CANCELLED, "cancelled by the progress callback");
  };
  PowerTriangulationCache cache;
  WeightSolverOptions wo;
  wo.threads = options.threads;
  wo.max_iterations = options.max_newton_iterations;
  wo.triangulation_cache = &cache;
  wo.held = &held;
  wo.step_done = report;
  const Checkpoint checkpoint = [&] { ++out.evaluations; report(); };
  RpdResult rpd;
  // A round's loose solve may stop short (as the sampler's rounds do: two samples nearly on top
  // of each other where tiles met, which the Lloyd move then parts); its diagram must have no
  // empty free cell. The final solve must converge.
  auto solve = [&](double tolerance, bool final) {
    wo.tolerance = tolerance;
    WeightSolverStats st = solve_weights(mesh, positions_of(points), targets, wo, checkpoint, out.weights, rpd);
    if (!st.converged && st.iterations == 0 && has_empty_free_cell(rpd, held)) {
      reset_free_weights(held, out.weights);
      rpd = RpdResult();
      st = solve_weights(mesh, positions_of(points), targets, wo, checkpoint, out.weights, rpd);
    }
    if (!st.converged && (final || has_empty_free_cell(rpd, held)))
      fail(CAPSCATTER_ERROR_NOT_CONVERGED, "window weight solve stopped at max relative capacity error " +
                                               json_number(st.max_rel_error) + " (tolerance " + json_number(tolerance) + ")");
  };
  std::vector<uint8_t> regular;  // the free samples in regular regions of the last round's diagram
  for (int r = 0; r < options.lloyd_rounds; ++r) {
    solve(std::max(options.tolerance, kRoundTolerance), false);
    if (options.randomness && r + 1 == options.lloyd_rounds) regular = detect_regular_regions(rpd, nullptr);
    lloyd_step(projector, rpd, options.threads, points, &free_mask);
    rpd = RpdResult();  // sites moved
    report();
  }
  if (!regular.empty())
    improve_randomness(projector, regular, local_spacings(mesh, targets, points), options.seed, points, report, &held);
  solve(kFinalToleranceFactor * options.tolerance, true);
  out.positions = positions_of(points);
  out.masses.assign(rpd.mass.begin(), rpd.mass.end());
  capacity_errors(rpd, targets, &out.max_rel_error, nullptr, &held);
  return out;
}

}  // namespace capscatter
