// mesh_io.h — reading surface meshes for the CLI (.off .obj .ply .stl) into plain arrays.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace capscatter_cli {

struct MeshArrays {
  std::vector<double> vertices;    // [3*nv]
  std::vector<int32_t> triangles;  // [3*nt], polygons fan-triangulated, in file order
  std::vector<double> density;     // [nv] if the requested property exists, else empty
  std::vector<int32_t> source_face;  // [nt] index of the file face each triangle came from
};

// density_property: name of a per-vertex float property of a PLY ("" = none). If the name is
// given and the file has no such property, this fails. Every face needs at least 3 vertices
// with integer indices in range. Throws std::runtime_error naming "mesh '<path>'".
MeshArrays read_mesh(const std::string& path, const std::string& density_property);

}  // namespace capscatter_cli
