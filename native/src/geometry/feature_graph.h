// feature_graph.h — the feature curves of a mesh as a graph of mesh edges (its "skeleton").
//
// Feature-preserving sampling (Zhang et al. 2016, section 5 "Feature Preserving") takes the sharp
// feature curves as input. Here a curve is a chain of mesh edges; the curves of a mesh together
// form the feature graph: its edges (vertex pairs), the massive triangle each edge is sampled
// on, and its corners, the vertices where samples are pinned (sampling/feature_constraint.h).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "geometry/surface_mesh.h"

namespace capscatter {

using MeshEdge = std::array<int32_t, 2>;

// A vertex of the feature graph is a corner when it ends a curve (1 feature edge), joins three
// or more (>= 3), or when its two curve edges turn by more than this angle (degrees): a sharp
// turn of one curve, e.g. the corner of a square boundary.
constexpr double kCornerTurnDegrees = 60;

struct FeatureGraph {
  std::vector<MeshEdge> edges;     // [m] (a, b) with a < b, sorted, unique
  std::vector<int32_t> edge_face;  // [m] the smallest-index massive triangle holding the edge
  std::vector<int32_t> corners;    // vertex indices, increasing
  std::vector<int32_t> corner_face;  // [corners] the smallest-index massive triangle at the corner
  bool empty() const { return edges.empty(); }
};

// The curves of a feature graph: the chains of its edges from corner to corner (every other
// vertex has exactly two feature edges, so a chain that leaves a corner ends at one), and the
// closed loops that hold no corner. Arc lengths are sums of edge lengths from the curve's start.
struct FeatureCurves {
  std::vector<int32_t> edge_curve;               // [graph edges] the curve of each edge
  std::vector<std::array<double, 2>> edge_arc;   // [graph edges] arc length at its vertices e[0], e[1]
  std::vector<std::vector<int32_t>> edges;       // [curves] its edges in order from its start
  std::vector<std::vector<double>> edge_start;   // [curves] arc length where each of them begins
  std::vector<double> length;                    // [curves]
  std::vector<uint8_t> between_corners;          // [curves] 1: from corner to corner; 0: a loop
};

// The curves of `graph` (a graph of `mesh`): chains from the corners in increasing order, each
// corner's edges in graph order, then the loops from their smallest edge.
FeatureCurves feature_curves(const SurfaceMesh& mesh, const FeatureGraph& graph);

// The edges of `mesh` whose two triangles' normals differ by more than `angle_degrees`
// (in [0, 180]; the orientation of each triangle is taken into account, so a fold of an
// inconsistently oriented pair is measured as a fold), with an angle also every non-manifold
// edge (3+ triangles), and, when `boundary`, the edges of exactly one triangle. Degenerate triangles count for
// nothing. angle_degrees < 0: no edge by angle (then only the boundary, if asked for).
// Output: (a, b) with a < b, sorted, unique. Throws INVALID_ARGUMENT for angle_degrees > 180 or NaN.
std::vector<MeshEdge> detect_feature_edges(const SurfaceMesh& mesh, double angle_degrees, bool boundary);

// The feature graph of the given edges (vertex index pairs, any order, duplicates allowed).
// Throws INVALID_ARGUMENT naming the first offender: an index out of range, a pair (a, a), a
// pair that is no edge of a triangle of the mesh. An edge none of whose triangles carries mass
// (zero density or zero area) is left out: no sample can lie there.
FeatureGraph make_feature_graph(const SurfaceMesh& mesh, const std::vector<MeshEdge>& edges);

}  // namespace capscatter
