// window_solve.h — one window of a tiled scatter: free samples solved among held neighbours.
//
// A tiled scatter (the bpy-free runner in addon/capscatter_tiles/) reaches the global capacity-
// constrained diagram of all samples by solving windows in turn (overlapping Schwarz sweeps,
// in the spirit of Jacobsen et al. 2013, MPI-SCVT, and of Bonafini and Schmitzer 2020 for
// optimal transport): the window's surface is the part of S around its free samples, and the
// samples of the neighbouring tiles within a halo keep their positions and weights (held sites,
// WeightSolverOptions::held). The window solve maximises the global concave dual F(W) over the
// free weights with the others fixed, so as long as every free cell lies inside the window's
// surface with all its neighbours present (the halo's job), the free cells' masses are those of
// the global diagram and a sweep is a block coordinate ascent on the global problem.
#pragma once

#include <cstdint>
#include <vector>

#include "base/vec3.h"
#include "geometry/surface_mesh.h"
#include "geometry/surface_projection.h"
#include "sampling/sampler.h"

namespace capscatter {

struct WindowOptions {
  int threads = 0;
  double tolerance = 1e-4;   // max |m_i - t_i| / t_i over the free samples at return
  int lloyd_rounds = 0;      // Lloyd moves of the free samples (each after a loose weight solve)
  int max_newton_iterations = 100;
  bool randomness = false;   // after the Lloyd rounds, the randomness improvement (randomness.h)
  uint64_t seed = 0;         // of its random numbers
  ProgressFn progress;       // may cancel (Error(CANCELLED))
};

struct WindowResult {
  std::vector<Vec3> positions;  // [n] free samples on the window surface, held ones unchanged
  std::vector<double> weights;  // [n] held ones unchanged
  std::vector<double> masses;   // [n] cell masses on the window surface (free ones: global)
  double max_rel_error = 0;     // over the free samples
  int evaluations = 0;          // RPD evaluations
};

// Solve the free samples (held[i] == 0) of sites [n] (weights [n], targets [n], read for free
// samples only) on the window surface `mesh`. Free samples are first put on the surface
// (closest point). Throws Error: INVALID_ARGUMENT (sizes, no free sample), NOT_CONVERGED (the
// tolerance not reached, or a free cell empty where the solve must start), CANCELLED.
WindowResult solve_window(const SurfaceMesh& mesh, const std::vector<Vec3>& sites,
                          const std::vector<double>& weights, const std::vector<double>& targets,
                          const std::vector<uint8_t>& held, const WindowOptions& options);

}  // namespace capscatter
