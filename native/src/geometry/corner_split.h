// corner_split.h — a per-vertex density that carries given per-corner values exactly.
//
// The sampler's density is per vertex and linear over each triangle. A density given per
// triangle corner (a face or corner attribute, a slope mask) can differ between the faces
// around a vertex; such a vertex gets one copy per distinct value, so that each triangle
// interpolates exactly its own corner values (the restricted power diagram works triangle by
// triangle and needs no shared vertices).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "base/vec3.h"

namespace capscatter {

// A mesh derived from an input mesh: its faces in the input's order (each from input face
// parent[f], corner k at barycentric parent_uv[f][k] = (u, v) of that face).
struct DerivedMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<int32_t, 3>> faces;
  std::vector<double> density;                        // per vertex
  std::vector<int32_t> parent;                        // per face
  std::vector<std::array<std::array<double, 2>, 3>> parent_uv;  // per face corner
};

// Inputs: vertices [nv], faces [nt], corner_values [nt][3] (finite).
// Output: each vertex keeps its index and the value of its first corner (in corner order
// 3 f + k); a corner with another value gets a copy of its vertex per distinct value, appended
// in (vertex, value) order; unused vertices get 0. Faces keep their order and winding, with
// parent[f] = f. Throws Error(INVALID_ARGUMENT) for an index out of range or a non-finite value,
// or beyond 2^31 - 1 vertices.
DerivedMesh split_corners(const std::vector<Vec3>& vertices,
                          const std::vector<std::array<int32_t, 3>>& faces,
                          const std::vector<std::array<double, 3>>& corner_values);

// Barycentric (u, v) in face `parent[f]` of the point at (u, v) of derived face f.
std::array<double, 2> parent_barycentric(const DerivedMesh& mesh, int32_t f, double u, double v);

}  // namespace capscatter
