// dense_surface_sampling.h — a dense, deterministic point sampling of the surface with normals.
//
// The local feature size is estimated from the Voronoi diagram of points on the surface
// (local_feature_size.h); its poles approximate the medial axis only where the sampling is
// dense compared with the feature size. Mesh vertices alone are not (a CAD model has long flat
// triangles), so points are added along long edges and inside large triangles.
#pragma once

#include <vector>

#include "geometry/surface_mesh.h"

namespace capscatter {

struct SurfaceSample {
  Vec3 position;
  Vec3 normal;  // unit, or (0, 0, 0) where the surface has no defined normal
};

// Inputs:  mesh; spacing > 0, the gap wanted between neighbouring samples where the mesh's
//          own vertices are farther apart.
// Outputs: every vertex used by a triangle (with its vertex normal), then for every edge longer
//          than 2 spacing the points splitting it into ceil(length / spacing) equal parts
//          (normal: the normalized blend of its end vertices' normals), then for every triangle
//          whose height over its longest edge exceeds 2 spacing the interior nodes of a grid
//          with ceil(longest / spacing) steps along each edge (normal: the face normal). Only
//          clearly long edges and large triangles are filled: a point on a chord of a curved
//          surface lies off it, and points on the facets of a coarse tessellation would resolve
//          its edges as sharp features. Points on a shared edge are generated once, from its
//          lower vertex index, so both triangles see the same points. The order is a function
//          of the mesh alone.
std::vector<SurfaceSample> dense_surface_samples(const SurfaceMesh& mesh, double spacing);

}  // namespace capscatter
