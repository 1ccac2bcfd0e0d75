// weight_solver.h — optimal power weights for fixed sites (paper 4.2; Kitagawa-Merigot-Thibert).
//
// For fixed sites X, F(W) = E(X, W) - sum_i w_i (m_i - t_i) is concave in W with gradient
// dF/dw_i = t_i - m_i and Hessian -L, L the weighted graph Laplacian of the couplings c_ij of
// Appendix B (Theorem 6). Its maximizer makes every restricted cell mass equal its target.
// Damped Newton: solve L dw = t - m, then halve the step until (KMT 2019, Algorithm 1)
//   min_i m_i(w + a dw) >= 0.5 min(min_i t_i, min_i m_i(w))   and   |t - m(w + a dw)| <= (1 - a/2)|t - m(w)|,
// which keeps every cell non-empty and converges globally (quadratically near the solution).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "base/vec3.h"
#include "diagram/restricted_power_diagram.h"
#include "geometry/surface_mesh.h"

namespace capscatter {

class SmoothedAggregation;  // solver/smoothed_aggregation.h

// Called before every RPD evaluation; it may throw Error(CANCELLED).
using Checkpoint = std::function<void()>;

struct WeightSolverOptions {
  double tolerance = 1e-4;     // stop when max_i |m_i - t_i| / t_i <= tolerance
  int max_iterations = 100;    // Newton iterations (each one RPD evaluation + line search)
  int threads = 0;
  PowerTriangulationCache* triangulation_cache = nullptr;  // see RpdOptions
  RpdClipCache* clip_cache = nullptr;                      // see RpdOptions
  bool want_moment_derivative = false;  // the returned evaluation carries coupling moments
  std::function<void()> step_done;      // see RpdOptions; also called inside and after each linear solve
  // Optional [n]: 1 = a held site (a tile's halo): its weight is kept and its mass is free
  // (it has no target). The free sites' masses are then solved with the held weights as
  // boundary values: the coupling block of the free sites is the Laplacian with the couplings
  // to held sites on its diagonal (nonsingular on every part of the coupling graph that
  // touches a held site), so a free set whose targets do not add up to the mass it can own
  // takes the difference from (or gives it to) the held cells. Errors, the smallest-cell test
  // and the merge steps look at free sites only.
  const std::vector<uint8_t>* held = nullptr;
  // > 0: give up (not converged, at the last accepted state) when the line search finds no step
  // of at least this fraction of the full one, a stall the caller has a remedy for (0: halve
  // on, and go on to max_iterations).
  double min_step = 0;
  // Optional [n]: 1 = a site on an edge or corner of S (a feature curve). A Newton step whose
  // trial empties the cell of such a site i at the value w_j - w_i = |x_j - x_i|^2 of a
  // neighbour j (a jump of the masses, weight_solver.cpp) keeps that difference from then on
  // while the direction would raise it.
  const std::vector<uint8_t>* kink_sites = nullptr;
};

struct WeightSolverStats {
  int iterations = 0;          // accepted Newton steps
  int evaluations = 0;         // RPD evaluations (including rejected line-search trials)
  int component_merges = 0;    // disconnected coupling components joined (see .cpp)
  double max_rel_error = 0;    // at return
  double solve_seconds = 0;    // time in the sparse linear solves
  double rpd_seconds = 0;      // time in RPD evaluations
  bool converged = false;
};

// Relative capacity errors of an RPD: max_i and RMS of |m_i - t_i| / t_i.
// `held` (optional [n], WeightSolverOptions::held): sites left out (their targets are not read).
void capacity_errors(const RpdResult& rpd, const std::vector<double>& targets, double* max_rel,
                     double* rms_rel, const std::vector<uint8_t>* held = nullptr);

// The coupling Laplacian L of an evaluated RPD (minus the Hessian of F, Appendix B) with its
// connected components, assembled once for several solves (a combined round solves it twice).
class CouplingLaplacian {
 public:
  // held (optional [n], WeightSolverOptions::held): rows and columns of held sites are a
  // multiple of the identity; a free site's couplings to held sites stay on its diagonal. A
  // component of free sites coupled to a held site is "grounded": its block is nonsingular and
  // project() keeps its mean. Held sites are (grounded) components of their own.
  // step_done (optional): called between the steps of the multigrid's setup and inside every
  // solve() between blocks of CG iterations (solver/conjugate_gradient.h); it may throw (a
  // cancel).
  // preconditioner (optional): the multigrid of an earlier Laplacian of the same sites and
  // held set (multigrid()), used instead of building one; a preconditioner only has to be
  // close to L, so the Newton steps of one solve share the first step's (its setup costs more
  // than its cycles).
  explicit CouplingLaplacian(const RpdResult& rpd, const std::vector<uint8_t>* held = nullptr,
                             std::function<void()> step_done = {},
                             std::shared_ptr<const SmoothedAggregation> preconditioner = {});
  bool grounded(int32_t component) const;
  ~CouplingLaplacian();
  CouplingLaplacian(const CouplingLaplacian&) = delete;
  CouplingLaplacian& operator=(const CouplingLaplacian&) = delete;
  // The connected component [n] of each site in the coupling graph (edges c_ij > 0), numbered
  // by their smallest site, and the number of components.
  const std::vector<int32_t>& components() const;
  int32_t component_count() const;
  // rhs [n] minus its mean over each component that is not grounded: its part in the range of L.
  std::vector<double> project(const std::vector<double>& rhs) const;
  // The multigrid preconditioner of the solves (null below its size threshold).
  std::shared_ptr<const SmoothedAggregation> multigrid() const;
  // x [n] with L x = rhs [n] (rhs projected per coupling component first), by preconditioned CG
  // (a multigrid cycle, solver/smoothed_aggregation.h, on large systems; Jacobi on small ones)
  // to relative residual `tolerance` or `max_iterations` (-1: enough for any tolerance).
  void solve(const std::vector<double>& rhs, std::vector<double>& x, double tolerance,
             int max_iterations = -1) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One undamped Newton direction dw [n] at the evaluated state `rpd` (L dw = t - m), with
// `laplacian` the L of `rpd`; CG as in CouplingLaplacian::solve. Used by the sampler's combined
// rounds, where the step is applied together with a Lloyd move and checked by the next
// evaluation instead of a line search. `held` (optional [n], WeightSolverOptions::held; the
// laplacian must have been built with it): held sites get dw = 0 and only free masses count.
void newton_direction(const RpdResult& rpd, const std::vector<double>& targets,
                      const CouplingLaplacian& laplacian, double tolerance, int max_iterations,
                      std::vector<double>& dw, const std::vector<uint8_t>* held = nullptr);

// A pair of sites (i, j) whose weight difference w_j - w_i a Newton direction keeps.
using SitePair = std::array<int32_t, 2>;

// The Newton direction dw [n] at the evaluated state `rpd` with dw_i = dw_j for every pair of
// `glued`: L dw = gradient [n] (t - m, 0 at held sites) solved on that subspace, each connected
// set of glued sites one unknown (their rows and columns of L added), CG as in
// CouplingLaplacian::solve. No pair may hold a held site (`held` as in newton_direction).
std::vector<double> glued_direction(const RpdResult& rpd, const std::vector<double>& gradient,
                                    const std::vector<uint8_t>* held, const std::vector<SitePair>& glued,
                                    double tolerance, int max_iterations,
                                    const std::function<void()>& step_done = {});

// Solve for the weights (in/out) of the sites; on entry `rpd` may hold the evaluation at
// (sites, weights) (rpd.n == sites.size()), otherwise it is computed. On return `rpd` is the
// evaluation at the returned weights (so callers get masses, moments and adjacency for free).
// Every cell must be non-empty at the start (else stats.converged is false and weights are
// unchanged; the caller resets them or moves the sites). Never returns a state with an empty cell.
WeightSolverStats solve_weights(const SurfaceMesh& mesh, const std::vector<Vec3>& sites,
                                const std::vector<double>& targets, const WeightSolverOptions& options,
                                const Checkpoint& checkpoint, std::vector<double>& weights,
                                RpdResult& rpd);

}  // namespace capscatter
