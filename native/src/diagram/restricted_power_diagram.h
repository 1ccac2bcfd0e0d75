// restricted_power_diagram.h — exact restricted power diagram (RPD) of weighted sites on a mesh.
//
// For sites x_i with weights w_i, the power cell of i is {p : |p-x_i|^2 - w_i <= |p-x_j|^2 - w_j
// for all j}; its restriction to the surface S is computed by clipping every triangle of S by the
// bisector half-spaces of the cell (Sutherland-Hodgman on convex polygons), with the neighbours j
// taken from the 3D regular triangulation (CGAL). No sampling anywhere: masses, moments, boundary
// integrals and energies are closed-form integrals of the piecewise-linear density over the
// clipped polygons. See restricted_power_diagram.cpp for the implementation notes.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "base/buffer.h"
#include "base/vec3.h"
#include "geometry/surface_mesh.h"

namespace capscatter {

class PowerTriangulationCache;

// Keeps the last evaluation made through it -- its sites, weights, triangulation rows and the
// records of every chunk of triangles with the sites each chunk's clipping visited -- so that a
// later evaluation on the same mesh re-clips only the chunks that visited a site whose cell can
// differ (it moved or changed weight, or a neighbour that moved, changed weight, joined or left
// its row lies close enough to cut its pieces); the other chunks' records are kept. The result
// is that of an evaluation from scratch, bit for bit (restricted_power_diagram.cpp says why).
// The mesh must be the same object, unchanged, in every evaluation through one cache. Not
// thread-safe: one cache per sequence of evaluations. Memory: the records of a whole pass (about
// 100 bytes per triangle and site pair).
class RpdClipCache {
 public:
  RpdClipCache();
  ~RpdClipCache();
  RpdClipCache(const RpdClipCache&) = delete;
  RpdClipCache& operator=(const RpdClipCache&) = delete;

  int64_t chunks_clipped = 0;  // chunks of triangles clipped by evaluations through it...
  int64_t chunks_kept = 0;     // ...and chunks whose previous records were kept

  struct State;
  std::unique_ptr<State> state;
};

struct RpdOptions {
  int threads = 0;           // 0 = all cores; results do not depend on it
  // Optional: keeps the regular triangulation between evaluations, so that evaluations with the
  // same sites and new weights (Newton steps) reuse it when it is still regular
  // (power_triangulation.h). Never changes a result.
  PowerTriangulationCache* triangulation_cache = nullptr;
  // Optional: re-clips only what can have changed since the last evaluation through it
  // (RpdClipCache). Never changes a result.
  RpdClipCache* clip_cache = nullptr;
  // Where the cells' neighbours come from: the 3D regular triangulation (power_triangulation.h),
  // or candidate rows from a kd-tree, each cell then certified by its reach
  // (candidate_neighbours.h), with the triangulation as the fallback when a cell cannot be
  // certified or two sites coincide. The cells are the same either way, up to rounding; which
  // source answered is a function of the input, never of the thread count. Evaluations through
  // a clip_cache use the triangulation (its local updates move sites in it). The environment
  // variable CAPSCATTER_NEIGHBOURS=triangulation|candidates overrides this field in every
  // evaluation of the process (side-by-side benchmarks of whole runs).
  enum class Neighbours { kTriangulation, kCandidates };
  Neighbours neighbours = Neighbours::kTriangulation;
  bool want_hessian = true;  // fill RpdResult::coupling
  bool want_moment_derivative = false;  // fill RpdResult::coupling_moment (needs want_hessian)
  bool want_energy = false;  // fill RpdResult::energy
  // Optional: fill RpdResult::box_reach for this box [x0, x1, y0, y1] of the xy plane (infinite
  // bounds allowed). Not with a clip_cache (INVALID_ARGUMENT).
  const std::array<double, 4>* reach_box = nullptr;
  // Optional: called on the calling thread after each step of the evaluation (the regular
  // triangulation, the clipping) and within the two long ones, between fixed batches of sites
  // inserted into the triangulation and of triangles clipped, so that one long evaluation still
  // reports progress. It may throw (a cancel); `out` is then unspecified.
  std::function<void()> step_done;
};

struct RpdResult {
  int32_t n = 0;
  Buffer<double> mass;       // [n] integral of density over cell i restricted to S
  Buffer<Vec3> moment;       // [n] integral of density * p over the cell
  Buffer<double> energy;     // [n] integral of density * |p - x_i|^2 (if want_energy)
  Buffer<uint8_t> hidden;    // [n] 1 if site i has an empty 3D power cell (not in the RT)
  Buffer<double> reach;      // [n] largest |p - x_i| over the restricted cell (0 when empty)
  Buffer<double> box_reach;  // [n] the same over the part of the cell over options.reach_box
                             // (0 when the cell has no area there; empty without a box)

  // Neighbours of each site in the 3D regular triangulation, CSR, sorted by neighbour index.
  // Every pair of cells sharing a boundary on S appears here (both directions); most slots of a
  // site off the surface have zero boundary.
  Buffer<int32_t> adj_offset;       // [n+1]
  Buffer<int32_t> adj_index;        // [adj_offset[n]]
  Buffer<double> coupling;          // per slot: Hessian coupling c_ij (Appendix B, Thm 6)
  Buffer<Vec3> coupling_moment;     // per slot: g_ij, the same integral weighted by p (if asked):
                                    // d moment_i / d w_j = -g_ij, d moment_i / d w_i = sum_j g_ij
  Buffer<double> boundary_length;   // per slot: length of the shared boundary on S
  Buffer<int32_t> valence;          // [n] slots with boundary_length > 0 (RRT valence)

  // Clipping passes with candidate rows (RpdOptions::neighbours); 0 when the triangulation
  // answered.
  int32_t candidate_passes = 0;
  // Chunks of triangles clipped over those passes (a pass after the first re-clips only the
  // chunks around the cells it grew); -1 when every pass clipped every chunk (a reach box).
  int64_t candidate_chunks_clipped = 0;

  // The smallest cell mass (0: some cell is empty); n >= 1.
  double smallest_mass() const { return *std::min_element(mass.begin(), mass.end()); }

  // Weighted barycenter b_i = moment_i / mass_i (the site itself when the cell is empty).
  Vec3 centroid(int32_t i, const Vec3& site) const {
    return mass[i] > 0 ? (1.0 / mass[i]) * moment[i] : site;
  }
};

// Evaluate the RPD of sites [n] with weights [n] (same size, or empty for all zero) on mesh.
// c_ij is symmetric up to rounding (each side integrates its own copy of the shared boundary);
// the value stored in both slots is the one computed from the side with the smaller index, so
// coupling is exactly symmetric.
void evaluate_rpd(const SurfaceMesh& mesh, const std::vector<Vec3>& sites,
                  const std::vector<double>& weights, const RpdOptions& options, RpdResult& out);

}  // namespace capscatter
