// feature_skeleton.h — closest points on the feature skeleton (the polyline graph of the feature
// edges, geometry/feature_graph.h), as points of the sampling surface.
//
// Feature-preserving sampling projects samples onto the skeleton (Zhang et al. 2016, section 5).
// A point of feature edge (a, b) at parameter t is returned as the point of the edge's massive
// triangle whose barycentric coordinate opposite the edge is exactly 0, so it lies on the
// edge (up to the rounding of (1-t) a + t b) and on the surface at once.
// Queries are const and thread-safe (the CGAL AABB tree is built in the constructor).
#pragma once

#include <cstdint>
#include <memory>

#include "geometry/feature_graph.h"
#include "geometry/surface_projection.h"

namespace capscatter {

class FeatureSkeleton {
 public:
  // graph must not be empty and must outlive the skeleton, as must the projector's mesh.
  FeatureSkeleton(const SurfaceProjector& projector, const FeatureGraph& graph);
  ~FeatureSkeleton();
  FeatureSkeleton(const FeatureSkeleton&) = delete;
  FeatureSkeleton& operator=(const FeatureSkeleton&) = delete;

  // A point of the skeleton: feature edge `edge` at parameter t in [0, 1] (t = 0: its first vertex).
  struct EdgePoint {
    int32_t edge;
    double t;
  };
  // The closest point of the skeleton to q (ties: CGAL's deterministic traversal order).
  EdgePoint closest(const Vec3& q) const;
  // The same as a surface point: on_edge(closest(q)).
  SurfacePoint project(const Vec3& q) const;
  // The point of feature edge k at parameter t in [0, 1] (t = 0: its first vertex).
  SurfacePoint on_edge(int32_t k, double t) const;
  // Corner c of the graph as a surface point.
  SurfacePoint corner(int32_t c) const;

 private:
  const SurfaceProjector& projector_;
  const FeatureGraph& graph_;
  struct Tree;
  std::unique_ptr<Tree> tree_;
};

// Parameter t in [0, 1] of the closest point to q on the segment (a, b) (0 when a == b).
double closest_segment_parameter(const Vec3& q, const Vec3& a, const Vec3& b);

}  // namespace capscatter
