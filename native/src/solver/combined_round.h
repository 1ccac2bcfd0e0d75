// combined_round.h — one round of Algorithm 1 (weights, then positions) at ONE RPD evaluation.
//
// The paper's round solves the weights for the current sites (Newton from W = 0), then moves
// every site to the barycenter of its capacity-constrained cell. Here a round costs one
// evaluation at (X, W), which gives:
//   1. the Newton direction dw, limited by a trust region (no bisector moves by more than
//      trust/2 site distances);
//   2. the barycenters the cells will have after dw, to first order (predict_cells), to which
//      the sites move (Lloyd, projected onto S);
//   3. the weight change that keeps the diagram in place while the sites move
//      (diagram_keeping_weights), added to W together with dw.
// Without 2 and 3, weights carried over between rounds act as an integrator and the rounds
// oscillate: the smooth weight field that drove sites from crowded to empty regions stays after
// they have moved and drives them again (bench/README.md has the measurements). The next
// evaluation checks the new state.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "diagram/restricted_power_diagram.h"
#include "geometry/surface_projection.h"
#include "solver/position_relaxation.h"
#include "solver/weight_solver.h"

namespace capscatter {

// Newton direction dw (L dw = t - m, weight_solver.h; `laplacian` is the L of `rpd`) at the
// evaluated state, scaled by alpha <= 1 so that |alpha (dw_i - dw_j)| <= trust |x_i - x_j|^2 on
// every restricted edge.
// `held` (optional [n], as in newton_direction): their dw is 0.
std::vector<double> trusted_newton_direction(const RpdResult& rpd, const CouplingLaplacian& laplacian,
                                             const std::vector<double>& targets,
                                             const std::vector<SurfacePoint>& points, double trust,
                                             const std::vector<uint8_t>* held = nullptr);

// mass [n], moment [n]: the cells of `rpd` after the weight step dw, to first order (needs
// rpd.coupling_moment). A cell predicted to lose more than half of its mass keeps its values.
void predict_cells(const RpdResult& rpd, const std::vector<double>& dw, int threads, Buffer<double>& mass,
                   Buffer<Vec3>& moment);

// Weight change [n] that keeps the power diagram of `rpd` in place, in the least-squares sense
// over its restricted faces, while the sites move from `before` [n] to `after` [n] (needs
// rpd.coupling_moment). Squared length units, like the weights. `held` (optional [n], the
// laplacian built with it): sites that do not move and keep their weights (change 0).
std::vector<double> diagram_keeping_weights(const RpdResult& rpd, const CouplingLaplacian& laplacian,
                                            const std::vector<Vec3>& before,
                                            const std::vector<SurfacePoint>& after,
                                            const std::vector<uint8_t>* held = nullptr);

// Optional: moves the sites after the Lloyd step onto where they are allowed (e.g. onto feature
// curves, sampling/feature_constraint.h), before the diagram-keeping change is computed.
using PositionConstraint = std::function<void(std::vector<SurfacePoint>& points)>;

// One combined round at the evaluated state `rpd` (with coupling moments): moves the sites
// (those flagged in `mask`, if given) to their predicted barycenters, then through `constrain`
// (if given), and adds the trusted Newton step and the diagram-keeping change to `weights`.
// With `hold_unmasked` (and a mask) the sites outside the mask also keep their weights, to the
// bit: the masked ones are solved among them as among held sites (WeightSolverOptions::held),
// so the diagram changes only around the masked sites.
// step_done (optional) is called between its steps and inside the two linear solves
// (CouplingLaplacian); it may throw.
// preconditioner (optional, in/out): the multigrid of an earlier round's Laplacian on the same
// samples, used for this round's solves (CouplingLaplacian), and on return this round's.
// Returns the Lloyd move statistics (of the unconstrained step).
LloydStepStats combined_round(const SurfaceProjector& projector, const RpdResult& rpd,
                              const std::vector<double>& targets, double trust, int threads,
                              const std::vector<uint8_t>* mask, bool hold_unmasked,
                              std::vector<SurfacePoint>& points, std::vector<double>& weights,
                              const PositionConstraint& constrain = {},
                              const std::function<void()>& step_done = {},
                              std::shared_ptr<const SmoothedAggregation>* preconditioner = nullptr);

}  // namespace capscatter
