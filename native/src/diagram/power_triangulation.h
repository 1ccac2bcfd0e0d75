// power_triangulation.h — neighbours of weighted sites in the 3D regular triangulation.
//
// The power cell of site i is the intersection of the half-spaces {pow_i <= pow_j} over its
// neighbours j in the regular triangulation (the dual of the power diagram), so these
// neighbour lists are all the RPD needs from CGAL. Sites whose 3D power cell is empty are
// "hidden" (not vertices of the triangulation) and get no neighbours.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <utility>
#include <vector>

#include "base/buffer.h"
#include "base/vec3.h"

namespace capscatter {

struct CandidateState;

struct PowerTriangulation {
  int32_t n = 0;
  Buffer<uint8_t> hidden;        // [n]
  Buffer<int32_t> adj_offset;    // [n+1] CSR rows
  Buffer<int32_t> adj_index;     // neighbours, sorted increasingly within a row
  Buffer<int32_t> morton_order;  // sites in Morton order (point location start hints)
  Buffer<uint64_t> morton_key;   // Morton key of each entry of morton_order
  Vec3 key_lo;                   // Morton frame: lower corner
  double key_inv_extent = 0;     // Morton frame: 1 / extent
};

// Sets pt's Morton frame and order of the sites (n >= 1) in their own bounding box [lo, hi];
// returns the (key, site) pairs sorted.
Buffer<std::pair<uint64_t, int32_t>> set_morton_order(const std::vector<Vec3>& sites, PowerTriangulation& pt,
                                                      Vec3& lo, Vec3& hi);

// Keeps the last triangulation built through it, so that a later call with the SAME sites and
// new weights (every Newton step of the weight solver) can skip CGAL altogether when the old
// triangulation is still the regular one, and one where only a few sites moved or changed
// weight (a local edit) moves just those in it (see power_triangulation.cpp). Not thread-safe:
// one cache per sequence of evaluations. Memory: one triangulation (about 1 KB per site).
class PowerTriangulationCache {
 public:
  PowerTriangulationCache();
  ~PowerTriangulationCache();
  PowerTriangulationCache(const PowerTriangulationCache&) = delete;
  PowerTriangulationCache& operator=(const PowerTriangulationCache&) = delete;

  int64_t builds = 0;  // triangulations built by CGAL...
  int64_t parallel_builds = 0;  // ...of which by its parallel insertion
  int64_t reuses = 0;  // calls answered by a certified old triangulation...
  int64_t repairs = 0; // ...of which repaired by flips first
  int64_t moves = 0;   // calls answered by the old triangulation with a few sites moved in it

  struct State;
  std::unique_ptr<State> state;
  // The candidate rows' shared part (candidate_neighbours.h), when they answered.
  std::unique_ptr<CandidateState> candidates;
};

// The regular triangulation of sites [n] with weights [n] (power distance |p-x|^2 - w); the
// result lives in `cache` until its next call. Deterministic: a pure function of the input,
// whatever `threads` and whether the cache's old triangulation answered.
// `between_batches` (optional) is called on the calling thread between two fixed batches of
// sites inserted into CGAL's triangulation (at most a few thousand sites apart) and after the
// last one, and between the steps of a repair by flips, so that a long build or repair still
// reports progress. It may throw (a cancel): the cache then keeps nothing it would reuse, and
// its next call builds a triangulation from scratch.
const PowerTriangulation& build_power_triangulation(const std::vector<Vec3>& sites,
                                                    const std::vector<double>& weights, int threads,
                                                    PowerTriangulationCache& cache,
                                                    const std::function<void()>& between_batches = {});

}  // namespace capscatter
