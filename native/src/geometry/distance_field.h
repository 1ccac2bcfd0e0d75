// distance_field.h — Euclidean distance from points to a set of geometry (triangles, segments
// and isolated points), the zone of an exclusion or a proximity mask.
//
// The set is given as plain arrays: vertices, triangles (index triples) and edges (index pairs);
// a vertex that no triangle or edge uses is an isolated point. Zero-area triangles count as
// their edges and zero-length edges as their end point, so every piece of the set is measured.
// Distances are exact up to double rounding (CGAL AABB trees over the triangles and the
// segments, a kd-tree over the points); queries are const and thread-safe, and each answer
// depends only on its query point (deterministic whatever the thread count).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "base/vec3.h"

namespace capscatter {

class DistanceField {
 public:
  // Throws Error(INVALID_ARGUMENT) for an empty set, non-finite coordinates or an index out of
  // range (the message names the first offender).
  DistanceField(const double* vertices, int32_t n_vertices, const int32_t* triangles,
                int32_t n_triangles, const int32_t* edges, int32_t n_edges);
  ~DistanceField();
  DistanceField(const DistanceField&) = delete;
  DistanceField& operator=(const DistanceField&) = delete;

  // Distance from q to the closest point of the set.
  double distance(const Vec3& q) const;
  // distance() of every point, in parallel (threads: 0 = all cores).
  std::vector<double> distances(const std::vector<Vec3>& points, int threads) const;

 private:
  struct Trees;
  std::unique_ptr<Trees> trees_;
};

}  // namespace capscatter
