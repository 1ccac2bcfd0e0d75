// position_relaxation.h — vertex optimization for fixed weights (paper 4.3).
//
// For fixed W, F(X, W) is the energy of a "centroidal power diagram" with gradient
// dF/dx_i = 2 m_i (x_i - b_i), b_i the density-weighted barycenter of the restricted cell.
// One Lloyd step moves every site to b_i (the minimizer of its own cell term) and projects it
// back onto S, since b_i lies off a curved surface. Empty cells (rejected by the weight solver,
// but possible with a caller's weights) keep their site.
#pragma once

#include <vector>

#include "diagram/restricted_power_diagram.h"
#include "geometry/surface_projection.h"

namespace capscatter {

struct LloydStepStats {
  double gradient_norm = 0;  // sqrt(sum_i |2 m_i (x_i - b_i)|^2) before the step (paper's delta'_x)
  double rms_move = 0;       // RMS displacement of the sites (after projection)
  double max_move = 0;
};

// points (in/out): current sites on S; rpd: their evaluation. `mask` (optional, size n) limits
// the step to the flagged sites.
LloydStepStats lloyd_step(const SurfaceProjector& projector, const RpdResult& rpd, int threads,
                          std::vector<SurfacePoint>& points, const std::vector<uint8_t>* mask = nullptr);

// The same step towards the barycenters of cells given by their masses [n] and moments [n]
// (e.g. cells predicted after a weight change, combined_round.h).
LloydStepStats lloyd_step(const SurfaceProjector& projector, const Buffer<double>& mass,
                          const Buffer<Vec3>& moment, int threads, std::vector<SurfacePoint>& points,
                          const std::vector<uint8_t>* mask = nullptr);

}  // namespace capscatter
