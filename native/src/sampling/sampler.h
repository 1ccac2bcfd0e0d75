// sampler.h — capacity-constrained blue-noise sampling on a surface (the paper's Algorithm 1).
//
// Pipeline: density-proportional random initialization per capacity group (paper 4.1) + a few
// Lloyd steps, then rounds of Algorithm 1 (weights, then positions; one RPD evaluation each,
// solver/combined_round.h) until the positions settle (paper 4.2-4.3, lines 5-10), the
// randomness improvement (paper 4.4), and a final Newton on the weights to the requested
// tolerance. A warm start (positions/weights/groups of a previous run) skips the random
// initialization and relaxes only the samples whose cells were affected by the change.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "base/vec3.h"
#include "geometry/feature_graph.h"
#include "geometry/surface_mesh.h"
#include "geometry/surface_projection.h"

namespace capscatter {

// Progress report; return true to cancel the run (it then throws Error(CANCELLED)).
using ProgressFn = std::function<bool(const char* phase, double fraction)>;

struct SamplerOptions {
  int threads = 0;
  uint64_t seed = 0;
  double tolerance = 1e-4;       // max relative capacity error of the result
  // Interleaved (weights, positions) rounds; -1 = automatic: 12 with the randomness
  // improvement, 60 without (sampler.cpp says why).
  int max_rounds = -1;
  int max_newton_iterations = 100;
  int lloyd_init_steps = 3;
  bool randomness = true;
  bool warm_start_weights = true;  // keep the weights between rounds (the paper resets them)
  ProgressFn progress;
};

struct SamplerInput {
  std::vector<int32_t> group_counts;    // [K] >= 1 each
  std::vector<double> group_capacity;   // [K] > 0 (empty: all 1)
  // Warm start (all empty for a cold start).
  std::vector<Vec3> init_positions;     // [n]
  std::vector<double> init_weights;     // [n] or empty
  std::vector<int32_t> init_groups;     // [n] or empty (in order of group_counts)
  // Optional: the triangle and barycentric (u, v) of each initial position (a previous result).
  // A sample whose (face, u, v) reproduces its position (within 1e-9 of the bounding-box
  // diagonal) is placed there without a closest-point search; any other one is projected.
  std::vector<int32_t> init_faces;      // [n] or empty
  std::vector<double> init_uv;          // [2n] or empty
  // Feature curves (mesh edges as vertex pairs, feature_graph.h; empty: none): samples whose
  // cells they cross are kept on them, and every corner holds a sample
  // (sampling/feature_constraint.h).
  std::vector<MeshEdge> feature_edges;
};

struct SamplerResult {
  std::vector<SurfacePoint> points;  // [n] on the surface
  std::vector<double> weights;       // [n] power weights
  std::vector<double> targets;       // [n] target capacities t_i
  std::vector<double> masses;        // [n] achieved cell masses
  std::vector<int32_t> groups;       // [n]
  // Run statistics, one JSON object: n, groups, warm_start, rounds, newton_iterations,
  // rpd_evaluations (of which init_evaluations, final_solve_evaluations),
  // triangulations_built/reused/repaired (power_triangulation.h), component_merges,
  // round_resets (combined rounds that emptied a cell), time_seconds {init, weights
  // (weights_rpd, weights_linear_solve), positions, randomness, total},
  // max/rms_rel_capacity_error, empty_cells, hidden_sites, valence_histogram[16] (15 = ">= 15"),
  // valence6_share_before_randomness, valence6_share, regular_samples, perturbed_samples,
    // separated_moves (separation moves, sampler.cpp), warm_relaxed_samples, and with feature
  // curves feature_samples (samples on them, corners included) and feature_corners (the corners
  // holding a sample), and for a warm start triangulations_moved (answered by moving a few sites, power_triangulation.h),
  // chunks_clipped and chunks_kept (chunks of triangles re-clipped and kept over all its
  // evaluations, RpdClipCache).
  std::string stats_json;
};

// Largest number of samples accepted for a mesh (see the .cpp for the rule).
int64_t max_samples_for(const SurfaceMesh& mesh);

// Run the sampler. Throws Error: INVALID_ARGUMENT (bad counts/capacities/warm start),
// CANCELLED, NOT_CONVERGED (tolerance not reached within the iteration limits).
SamplerResult run_sampler(const SurfaceMesh& mesh, const SamplerInput& input,
                          const SamplerOptions& options);

}  // namespace capscatter
