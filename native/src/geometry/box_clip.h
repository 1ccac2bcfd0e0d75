// box_clip.h — the part of a surface inside an axis-aligned box of the xy plane (tiles).
//
// A tiled scatter (bpy-free runner, capscatter_mesh_clip_box) samples each tile on the surface
// over a rectangle [x0, x1] x [y0, y1] of the ground plane (z unbounded; infinite bounds allowed).
// Every triangle is clipped exactly by the four half-spaces (Sutherland-Hodgman on its convex
// polygon) and the pieces fan-triangulated; the density is linear, so it is interpolated at the new
// vertices and the clipped pieces carry exactly their share of the mass. A new vertex on an input
// edge is computed from that edge's endpoints in index order, so the pieces of two triangles
// sharing the edge share the vertex (bit-identical) and the clipped surface stays connected.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "geometry/surface_mesh.h"

namespace capscatter {

// [x0, x1, y0, y1]; x0 <= x1, y0 <= y1 (infinities allowed, NaN not).
using XyBox = std::array<double, 4>;

// Throws Error(INVALID_ARGUMENT) for a NaN bound or an empty interval.
void check_box(const XyBox& box);

struct ClippedMesh {
  std::vector<double> vertices;   // [3 nv]
  std::vector<int32_t> triangles; // [3 nt]
  std::vector<double> density;    // [nv]
  std::vector<int32_t> parent;    // [nt] the input triangle each piece comes from
};

// The surface inside `box`: pieces of the triangles of `mesh` (in input order, each fanned from
// its first clipped vertex). Triangles wholly inside are kept whole; no piece is dropped for being
// small (zero-area pieces are legal triangles).
ClippedMesh clip_to_box(const SurfaceMesh& mesh, const XyBox& box);

// The mass of the surface inside `box` (sum over the clipped pieces, in triangle order, of
// area x mean density: the formula of SurfaceMesh::face_mass), without building the mesh.
double box_mass(const SurfaceMesh& mesh, const XyBox& box);

}  // namespace capscatter
