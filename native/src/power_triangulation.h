// power_triangulation.h — neighbours of weighted sites in the 3D regular triangulation.
//
// The power cell of site i is the intersection of the half-spaces {pow_i <= pow_j} over its
// neighbours j in the regular triangulation (the dual of the power diagram), so these
// neighbour lists are all the RPD needs from CGAL. Sites whose 3D power cell is empty are
// "hidden" (not vertices of the triangulation) and get no neighbours.
#pragma once

#include <cstdint>
#include <vector>

#include "buffer.h"
#include "vec3.h"

namespace capscatter {

struct PowerTriangulation {
  int32_t n = 0;
  Buffer<uint8_t> hidden;        // [n]
  Buffer<int32_t> adj_offset;    // [n+1] CSR rows
  Buffer<int32_t> adj_index;     // neighbours, sorted increasingly within a row
  Buffer<int32_t> morton_order;  // sites in Morton order (point location start hints)
  Buffer<uint64_t> morton_key;     // Morton key of each entry of morton_order
  Vec3 key_lo;                           // Morton frame: lower corner
  double key_inv_extent = 0;             // Morton frame: 1 / extent
};

// Build the regular triangulation of sites [n] with weights [n] (power distance |p-x|^2 - w).
// Deterministic: the insertion order is a pure function of the input.
PowerTriangulation build_power_triangulation(const std::vector<Vec3>& sites,
                                             const std::vector<double>& weights);

}  // namespace capscatter
