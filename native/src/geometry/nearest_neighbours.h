// nearest_neighbours.h — exact Euclidean nearest-neighbour distances of a point set.
//
// A uniform 3D grid (about 2 points per occupied cell row) searched in growing Chebyshev shells;
// the search for a point stops once the best distance found is <= r * h after shell r, because
// any point in shell r + 1 or farther is at least r * h away. The answer is exact (the same
// sqrt((dx^2 + dy^2) + dz^2) as a brute-force loop) and independent of the thread count.
#pragma once

#include <vector>

#include "base/vec3.h"

namespace capscatter {

// For every point, the distance to its nearest other point (0 for duplicates; +inf when there is
// only one point). threads: 0 = all cores.
std::vector<double> nearest_neighbour_distances(const std::vector<Vec3>& points, int threads);

}  // namespace capscatter
