// exclusion_refinement.h — zero density within a distance of a zone, exactly.
//
// The density is per vertex and linear over each triangle, so a zone boundary crossing a
// triangle cannot be represented as such. Instead the density is set to zero at every vertex v
// with d(v) < r + L(v), where d is the distance to the zone (DistanceField), r the exclusion
// distance and L(v) the longest edge at v. Because d is 1-Lipschitz and every point p of a
// triangle lies within L(v) of each of its vertices v, a triangle that keeps any density has
// d(p) >= d(v) - |p - v| >= r at all of its points: no mass (hence no cell mass and no sample)
// lies within r of the zone, up to the rounding of d.
//
// To keep that band thin, the triangles that meet it are refined first (midpoint subdivision:
// all three edges of a triangle that needs it, the neighbours split on the marked edges so the
// mesh stays conforming) until each has its longest edge at most `tolerance`: a triangle T with
// longest edge L(T) > tolerance is split while some vertex has d < r + L(T), some has d >= r
// and some carries density. Then vertices zeroed have d < r + tolerance, and the density is
// unchanged wherever d >= r + 2 tolerance. Subdivision at edge midpoints keeps the density's
// linear interpolation, so the refined mesh carries the same density outside that band.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "base/vec3.h"
#include "geometry/corner_split.h"
#include "geometry/distance_field.h"
#include "geometry/surface_mesh.h"

namespace capscatter {

// The most triangles a refinement may produce by default (an error otherwise: raise the
// tolerance).
constexpr int64_t kMaxRefinedFaces = 20000000;

// Inputs: mesh (its vertices, faces, per-vertex density), zone, distance r >= 0 and tolerance
// > 0 (finite), threads (0 = all cores; the result does not depend on it), max_faces.
// Output: the refined mesh with the density zeroed as above: the input's vertices first, then
// the midpoints; each face with the winding of its input face parent[f] and its corners'
// barycentrics there. Throws Error(INVALID_ARGUMENT) for
// a bad r or tolerance, or when the refinement would exceed max_faces triangles.
DerivedMesh exclude_zone(const SurfaceMesh& mesh, const DistanceField& zone, double distance,
                         double tolerance, int threads, int64_t max_faces = kMaxRefinedFaces);

}  // namespace capscatter
