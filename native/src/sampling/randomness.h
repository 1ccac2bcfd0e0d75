// randomness.h — portable seeded random numbers and the randomness improvement (paper 4.4).
//
// Rng: std::mt19937_64 (its output sequence is fixed by the standard) with our own
// bits -> double conversions, so a seed gives the same samples with every standard library
// (std::*_distribution is implementation-defined).
//
// Randomness improvement: relaxation (Lloyd / capacity-constrained Lloyd) crystallizes the
// samples into hexagonal patches (paper 4.4, Fig. 9). We detect regular samples (valence 6 in
// the restricted regular triangulation with every neighbour of valence 6, as in de Goes et al.
// 2012), then move them and their one-ring by a Gaussian offset in the tangent plane of their
// triangle and put them back on the surface, so they stay on the mesh. A move is rejected when it
// would bring the sample closer than `min_separation` to any other sample, which keeps the
// minimum-distance (delta_min) property that blue noise needs.
#pragma once

#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include "base/vec3.h"
#include "diagram/restricted_power_diagram.h"
#include "geometry/surface_mesh.h"
#include "geometry/surface_projection.h"

namespace capscatter {

class Rng {
 public:
  explicit Rng(uint64_t seed) : engine_(seed) {}
  uint64_t bits() { return engine_(); }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return (double)(engine_() >> 11) * (1.0 / 9007199254740992.0); }
  // Uniform in (0, 1] (safe for log).
  double uniform_open0() { return ((double)(engine_() >> 11) + 1.0) * (1.0 / 9007199254740992.0); }
  // Standard normal by Box-Muller (two uniforms per draw; no cached second value, for clarity).
  double normal();

 private:
  std::mt19937_64 engine_;
};

// Derive an independent stream seed from (seed, stream) (splitmix64 finalizer).
uint64_t derive_seed(uint64_t seed, uint64_t stream);

// Samples to perturb: regular ones (valence 6, all RRT neighbours valence 6) and their one-ring.
// Returns a 0/1 flag per site; `regular_count` receives the number of regular centres.
std::vector<uint8_t> detect_regular_regions(const RpdResult& rpd, int32_t* regular_count);

// Samples visited between two calls of the optional `step_done` of the moves below (which may
// throw, a cancel): the passes over 100K samples take seconds.
constexpr int32_t kRandomnessReportSamples = 4096;

struct PerturbStats {
  int32_t flagged = 0;   // samples selected for a move
  int32_t moved = 0;     // moves accepted
};

// Gaussian tangent offsets of standard deviation sigma[i] for the flagged samples (in index
// order, deterministic), re-projected onto the surface; a move that brings sample i closer than
// min_separation[i] to another sample is retried (up to 4 draws) and otherwise dropped.
// Updates points in place; step_done (optional) every kRandomnessReportSamples flagged samples.
PerturbStats perturb_samples(const SurfaceProjector& projector, const std::vector<uint8_t>& flags,
                             const std::vector<double>& sigma,
                             const std::vector<double>& min_separation, Rng& rng,
                             std::vector<SurfacePoint>& points, const std::function<void()>& step_done = {});

// Separation (our addition to paper 4.4): a sample closer than min_separation[i] to another one
// (a relaxation that stopped early, or two sides of a part thinner than the spacing) gets a
// repulsion push away from its close neighbours (half and a quarter of it) and 4 Gaussian
// tangent offsets of standard deviation sigma[i], and takes the candidate farthest from every
// other sample if that is farther than where it is. Each of up to `passes` passes visits
// the samples still too close, in order of increasing nearest-neighbour distance (ties by
// index); no pair distance ever decreases below the old minimum, so delta_min can only grow.
// Updates points in place; `flagged` counts visits, `moved` accepted moves. step_done (optional)
// after the search of each pass and every kRandomnessReportSamples visits.
PerturbStats separate_close_samples(const SurfaceProjector& projector, const std::vector<double>& sigma,
                                    const std::vector<double>& min_separation, int passes, Rng& rng,
                                    std::vector<SurfacePoint>& points, const std::function<void()>& step_done = {});

// Local spacing [n] of each sample: that of a hexagonal packing of cells of area t_i / rho(x_i)
// (targets [n], absolute masses; rho the mesh's density at the sample, its mean when uniform or
// when the point has no face, as a window's held sites).
std::vector<double> local_spacings(const SurfaceMesh& mesh, const std::vector<double>& targets,
                                   const std::vector<SurfacePoint>& points);

struct RandomnessStats {
  int32_t perturbed = 0;  // perturbation moves accepted
  int32_t separated = 0;  // separation moves accepted
};

// The randomness improvement (paper 4.4) with the separation, at the scales the sampler uses:
// the flagged samples perturbed (Gaussian sigma 0.3 local spacings, kept 0.7 apart), then the
// samples closer than 0.75 local spacings separated; `spacing` [n] from local_spacings. The two
// passes draw from streams derived from `seed`. Samples with held[i] set (held may be null)
// never move. step_done (optional) within the passes and between them.
RandomnessStats improve_randomness(const SurfaceProjector& projector, std::vector<uint8_t> flags,
                                   const std::vector<double>& spacing, uint64_t seed,
                                   std::vector<SurfacePoint>& points, const std::function<void()>& step_done,
                                   const std::vector<uint8_t>* held = nullptr);

}  // namespace capscatter
