// feature_constraint.h — feature-preserving sampling (Zhang et al. 2016, section 5 "Feature
// Preserving"): "during the optimization, the points whose restricted power cells are clipped
// with feature curves are projected back to the feature skeletons".
//
// The sampler (sampler.cpp) calls this after every move of the samples in Algorithm 1's rounds,
// after the randomness improvement and before the final weight solve, so the weights are solved
// for the constrained positions as usual and the capacities stay exact.
//  * A cell is crossed by a feature curve when some point of a feature edge is closer, in power
//    distance, to its site than to any other (the 3D power cell meets the edge; the edge lies on
//    S, so the restricted cell does). Each edge is walked exactly through the cells it crosses:
//    along a segment the power distances of two sites differ by a linear function, so the exit
//    from the current cell is the first root among the regular-triangulation neighbours.
//    Only a cell holding a chord of the curves of at least kFeatureChord local spacings is
//    projected: a neighbour whose cell the curve grazes (a gap between the samples on the curve,
//    or a random start) would otherwise join the curve too, and a sample on a curve stays on
//    it (its cell keeps crossing the curve), so every grazed cell would crowd it for good.
//  * Corners (feature_graph.h) are handled by pinning: each corner takes the nearest sample
//    not taken yet (corners in increasing vertex order), which then stays on its corner for the
//    whole run, so every curve end and junction carries a sample.
//  * Corners closer than the sampling resolves share one sample. The corners are grouped
//    greedily (most feature edges first, then increasing vertex index): each corner not yet in a
//    group opens one and takes every corner not yet grouped within kCornerMerge local spacings
//    of it; only the group's first corner (its centre) is pinned. A curve from one corner of a
//    group to another that is shorter than two such radii (a small chamfer or step) is not
//    constrained: no cell is flagged for it and no sample is projected onto it. Reason: two
//    pinned samples a fraction of a spacing apart, along an edge normal to a face of one of
//    them, meet the jump of the masses described below at a weight difference near 0, and no
//    step of the final solve gets past it (the pins cannot move); many such corners (a mesh
//    whose 60-degree edges zigzag) also ask for more samples than a scatter has (measurements:
//    bench/README.md, "Feature corners"). The corner clearance below is kept from both corners
//    ending a curve, whether they hold a sample or share one. More groups than samples is an
//    error.
//  * A curve between two junctions (three or more feature edges each) of different groups
//    whose centres are fewer than kShortCurve local spacings apart along it (the arc length
//    plus each end's distance from its group's centre) carries no sample of its own either: the
//    two pinned samples hold it with a gap inside the [0.6, 1.6] spacings aimed at along a
//    curve (the centres are at least a spacing apart). Reason: where many such curves meet
//    (the edges of holes or steps about a spacing and a half wide), their corners and the
//    samples between them ask for more samples than the area around them holds, so the
//    samples crowd onto the curves and the final solve stalls. A curve with a free end (a
//    crease fading out, or cut by an exclusion zone) is constrained as usual: left alone, a
//    sample beside it would crowd it.
//  * Corner clearance. At the end of the run (the sampler's settle and repair steps before and
//    after the final solve) a sample projected onto a curve is kept at least kCornerClearance
//    local spacings (arc length) from the corners that end its curve (at its middle when the
//    curve is shorter than two clearances); the rounds project without it (there it disturbed
//    the spacing all along the curves, bench/README.md). Reason: at a corner, a curve can leave
//    a face of the corner along (or near) the face's normal. A sample x_j on that curve at
//    distance h from the corner's sample x_c then has, on the whole face, the power distance of
//    x_c plus h^2 - (w_j - w_c): when w_j - w_c reaches h^2, x_j takes the corner's part of that
//    face at once, and no power weights give the masses in between (the masses jump and the
//    final Newton stalls there). A sample a clearance away puts that jump at h^2 >= 0.49
//    squared spacings rather than near 0; a run that still meets it (or the same jump between
//    a sample on a right-angled edge and one straight across from it) is repaired by the
//    sampler (repair_features). 0.7 is also above the smallest gap along a curve aimed at (0.6).
#pragma once

#include <cstdint>
#include <vector>

#include "diagram/restricted_power_diagram.h"
#include "geometry/feature_graph.h"
#include "geometry/feature_skeleton.h"

namespace capscatter {

// A crossed cell's sample goes onto the curve when the curves' chord through the cell is at least
// kFeatureChord local spacings, or when the sample lies within kFeatureReach local spacings of
// a curve (a sample that near would crowd it; also when its cell no longer meets the curve but
// the last constrain() put it on one).
constexpr double kFeatureChord = 0.5;
constexpr double kFeatureReach = 0.3;
// Along a curve, a stretch longer than kFeatureGapRun local spacings that only cells not going
// onto the curve cross gives its longest chord's cell to the curve as well (fill_curve_gaps).
constexpr double kFeatureGapRun = 1.4;
// Samples on a curve keep this many local spacings (arc length) from the corners ending it.
constexpr double kCornerClearance = 0.7;
// Corners within this many local spacings of a group's centre share its sample (see above). A
// spacing, more than the clearance: pinned samples cannot move away from a jump of the masses
// between them, so they keep the distance of ordinary neighbours.
constexpr double kCornerMerge = 1.0;
// A curve between two junctions of different groups whose centres' samples are fewer than
// kShortCurve local spacings apart along it carries no sample of its own (see above).
constexpr double kShortCurve = 1.6;

class FeatureConstraint {
 public:
  // graph: not empty; it and the projector's mesh outlive this.
  FeatureConstraint(const SurfaceProjector& projector, const FeatureGraph& graph);

  // Groups the corners and pins each group's centre to a sample of `points`, moved there (see
  // above); spacing [n]: the local spacing of each sample (a corner's is its nearest sample's).
  // Once per run. Throws INVALID_ARGUMENT when there are more groups than samples.
  void pin_corners(std::vector<SurfacePoint>& points, const std::vector<double>& spacing);

  // Flags [n]: 1 for the sites whose cells the feature edges cross as kFeatureChord,
  // kFeatureReach and kFeatureGapRun say (spacing[i]: the local spacing of sample i), for the
  // diagram `rpd` of `points` with `weights` (empty: 0). Needs rpd's regular-triangulation
  // adjacency.
  std::vector<uint8_t> crossed_cells(const RpdResult& rpd, const std::vector<SurfacePoint>& points,
                                     const std::vector<double>& weights, const std::vector<double>& spacing) const;

  // The flagged samples onto their closest skeleton point, moved along its curve to arc length
  // clearance[i] from the corners ending it if nearer (0: not moved), the pinned ones onto
  // their corners; remembers which samples are on the curves now (on_curve).
  void constrain(const std::vector<uint8_t>& flags, const std::vector<double>& clearance,
                 std::vector<SurfacePoint>& points);

  // After constrain(): the samples it put on each curve (not the corners' samples), in their
  // order along it, spread over the curve so that each gap is in proportion to the mean local
  // spacing (spacing[i]) of the two samples it joins (a corner's end counting its neighbour's;
  // the gaps at the corners no shorter than clearance[i], which constrain() keeps; a loop's
  // samples keep their mean arc length). Reason: the
  // Lloyd step leaves each sample near the middle of its cell's chord of the curve, and the
  // chords of the cells along a curve differ with the weights of the cells around them (a
  // cell that just joined the curve holds a short one), so its gaps vary beyond [0.6, 1.6]
  // spacings where the count on the curve gives a mean gap well inside.
  void even_out(const std::vector<double>& spacing, const std::vector<double>& clearance,
                std::vector<SurfacePoint>& points) const;

  // Whether sample i was put on a curve or corner by the last constrain().
  bool on_curve(int32_t i) const { return (size_t)i < on_curve_.size() && on_curve_[i]; }

  // The corners holding a sample (the groups' centres) and all corners of the graph.
  int32_t corner_count() const { return (int32_t)pinned_.size(); }
  int32_t graph_corner_count() const { return (int32_t)graph_.corners.size(); }

 private:
  // p moved along its curve to at least `clearance` (arc length) from the corners ending the
  // curve, or to the curve's middle when it is shorter than 2 clearances; loops are left alone.
  FeatureSkeleton::EdgePoint clear_of_corners(FeatureSkeleton::EdgePoint p, double clearance) const;
  // Whether point p of the skeleton lies on a curve left unconstrained (inside a corner group, or
  // a short curve between two junctions).
  bool covered(FeatureSkeleton::EdgePoint p) const { return covered_[curves_.edge_curve[p.edge]] != 0; }
  // The groups (see above): fills pinned_corner_ and covered_.
  void group_corners(const std::vector<double>& corner_spacing);
  // The point at arc length `arc` of curve c, and the arc length of a point on its curve.
  FeatureSkeleton::EdgePoint at_arc(int32_t c, double arc) const;
  double arc_of(FeatureSkeleton::EdgePoint p) const;

  // pieces: the cells along one curve in order with their lengths on it. While a stretch of
  // cells that do not hold the curve (held[i] = 0: neither flagged nor pinned) is longer than
  // kFeatureGapRun times the largest local spacing among them, the cell with the longest chord in
  // it is flagged (and holds the curve from then on). Reason: two cells sharing a stretch of a
  // curve, each with less than kFeatureChord of it, leave a gap of twice a spacing between the
  // samples on the curve.
  void fill_curve_gaps(const std::vector<std::pair<int32_t, double>>& pieces, const std::vector<double>& spacing,
                       std::vector<uint8_t>& held, std::vector<uint8_t>& flags) const;

  const SurfaceMesh& mesh_;
  const FeatureGraph& graph_;
  FeatureSkeleton skeleton_;
  FeatureCurves curves_;
  std::vector<int32_t> pinned_corner_;  // [groups] the centre of each group (an index into graph_.corners)
  std::vector<int32_t> pinned_;  // [groups] the sample on each centre
  std::vector<uint8_t> covered_;  // [curves] 1: not constrained (see covered)
  std::vector<uint8_t> on_curve_;  // [n] see on_curve
  std::vector<FeatureSkeleton::EdgePoint> placed_;  // [n] where constrain() put a flagged sample (edge -1: not)
};

}  // namespace capscatter
