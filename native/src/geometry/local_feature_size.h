// local_feature_size.h — per-vertex local feature size of the surface, and the adaptive density
// built from it (the density of the paper's "adaptive" experiments, rho = 1 / lfs^2).
//
// lfs(p) is the distance from p to the medial axis of the surface (Amenta & Bern, "Surface
// reconstruction by Voronoi filtering", 1999). The medial axis is approximated by the poles of
// the Voronoi diagram of a dense surface sampling (Amenta, Bern & Kamvysselis, "A new
// Voronoi-based surface reconstruction algorithm", 1998): the Voronoi cell of a sample is long
// and thin along the surface normal, and its farthest vertex on each side of the surface lies
// near the medial axis. A sharp edge or a noisy patch puts poles arbitrarily close to the
// surface, so the estimate is clamped and then made 1-Lipschitz along the mesh edges: one small
// feature lowers lfs only in a neighbourhood of its own size, and the density's integral around
// it grows like log(1 / size) instead of exploding.
#pragma once

#include <vector>

#include "geometry/surface_mesh.h"

namespace capscatter {

// Lower clamp of lfs, as a fraction of the bounding-box diagonal; the upper clamp is the
// diagonal itself. So rho's range is at most (1 / kLfsFloorFraction)^(2 strength).
constexpr double kLfsFloorFraction = 0.005;
// Most points of the dense sampling the poles are computed from (its spacing, the median edge
// length but at least kLfsFloorFraction * diagonal, grows when the surface would need more).
constexpr size_t kLfsMaxSamples = 200000;
// Domain of the strength exponent s of lfs_density: [0, kLfsMaxStrength].
constexpr double kLfsMaxStrength = 2.0;

// Inputs:  mesh (validated).
// Outputs: lfs [nv]: for each vertex, the distance to the nearest pole of the dense sampling,
//          clamped to [kLfsFloorFraction, 1] * bbox diagonal, then lowered to the largest
//          function below it that is 1-Lipschitz along the mesh edges (lfs(v) <= lfs(u) + |uv|
//          for every edge uv). A vertex used by no triangle gets the upper clamp.
// Deterministic: sequential, a function of the mesh alone.
std::vector<double> local_feature_size(const SurfaceMesh& mesh);

// Inputs:  mesh; f [nv] values >= 0.
// Outputs: f lowered in place to min over vertices u of (f(u) + graph distance from u to v
//          along the mesh edges): the largest 1-Lipschitz function (in edge lengths) below f.
void lipschitz_envelope(const SurfaceMesh& mesh, std::vector<double>& f);

// Throws INVALID_ARGUMENT unless strength is in [0, kLfsMaxStrength] (NaN is not).
void check_lfs_strength(double strength);

// Inputs:  mesh; lfs [nv] > 0 (from local_feature_size); strength s in [0, kLfsMaxStrength].
// Outputs: rho [nv] = (lfs_min / lfs(v))^(2 s), lfs_min the smallest lfs of a vertex used by a
//          triangle; so max rho = 1, s = 0 is uniform and s = 1 is the paper's 1 / lfs^2.
std::vector<double> lfs_density(const SurfaceMesh& mesh, const std::vector<double>& lfs,
                                double strength);

}  // namespace capscatter
