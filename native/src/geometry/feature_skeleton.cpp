// feature_skeleton.cpp — CGAL AABB tree over the feature edges; points on them as surface points.
#include "geometry/feature_skeleton.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <numeric>
#include <vector>

#include "base/error.h"

namespace capscatter {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;

struct SkeletonData {
  const SurfaceMesh* mesh;
  const FeatureGraph* graph;
};

// Primitive: a feature edge index; its segment is built on the fly from the mesh.
struct EdgePrimitive {
  using Id = int32_t;
  using Datum = K::Segment_3;
  using Point = K::Point_3;
  using Shared_data = SkeletonData;
  Id id_ = -1;
  EdgePrimitive() = default;
  template <class Iterator>
  EdgePrimitive(Iterator it, const Shared_data&) : id_(*it) {}
  Id id() const { return id_; }
  static Point to_point(const Vec3& p) { return Point(p.x, p.y, p.z); }
  Datum datum(const Shared_data& d) const {
    const MeshEdge& e = d.graph->edges[id_];
    return Datum(to_point(d.mesh->vertices[e[0]]), to_point(d.mesh->vertices[e[1]]));
  }
  Point reference_point(const Shared_data& d) const { return to_point(d.mesh->vertices[d.graph->edges[id_][0]]); }
  static Shared_data construct_shared_data(const SkeletonData& d) { return d; }
};
using Traits = CGAL::AABB_traits<K, EdgePrimitive>;
using CgalTree = CGAL::AABB_tree<Traits>;

// Barycentric (u, v) in triangle t of the vertex `vertex` (one of its corners).
void corner_uv(const std::array<int32_t, 3>& t, int32_t vertex, double& u, double& v) {
  u = t[1] == vertex ? 1 : 0;
  v = t[2] == vertex ? 1 : 0;
}
}  // namespace

struct FeatureSkeleton::Tree {
  std::vector<int32_t> ids;
  CgalTree tree;
};

FeatureSkeleton::FeatureSkeleton(const SurfaceProjector& projector, const FeatureGraph& graph)
    : projector_(projector), graph_(graph), tree_(new Tree) {
  if (graph.empty()) fail(CAPSCATTER_ERROR_INTERNAL, "feature skeleton of an empty graph");
  tree_->ids.resize(graph.edges.size());
  std::iota(tree_->ids.begin(), tree_->ids.end(), 0);
  tree_->tree.insert(tree_->ids.begin(), tree_->ids.end(), SkeletonData{&projector.mesh(), &graph_});
  tree_->tree.build();
  tree_->tree.accelerate_distance_queries();
}

FeatureSkeleton::~FeatureSkeleton() = default;

double closest_segment_parameter(const Vec3& q, const Vec3& a, const Vec3& b) {
  const Vec3 d = b - a;
  const double len2 = norm2(d);
  if (!(len2 > 0)) return 0;
  return std::clamp(dot(q - a, d) / len2, 0.0, 1.0);
}

SurfacePoint FeatureSkeleton::on_edge(int32_t k, double t) const {
  const MeshEdge& e = graph_.edges[k];
  const int32_t f = graph_.edge_face[k];
  const auto& tri = projector_.mesh().faces[f];
  double ua, va, ub, vb;
  corner_uv(tri, e[0], ua, va);
  corner_uv(tri, e[1], ub, vb);
  return projector_.at(f, (1 - t) * ua + t * ub, (1 - t) * va + t * vb);
}

SurfacePoint FeatureSkeleton::corner(int32_t c) const {
  double u, v;
  corner_uv(projector_.mesh().faces[graph_.corner_face[c]], graph_.corners[c], u, v);
  return projector_.at(graph_.corner_face[c], u, v);
}

FeatureSkeleton::EdgePoint FeatureSkeleton::closest(const Vec3& q) const {
  const auto hit = tree_->tree.closest_point_and_primitive(K::Point_3(q.x, q.y, q.z));
  const int32_t k = hit.second;
  const MeshEdge& e = graph_.edges[k];
  const SurfaceMesh& m = projector_.mesh();
  return {k, closest_segment_parameter(q, m.vertices[e[0]], m.vertices[e[1]])};
}

SurfacePoint FeatureSkeleton::project(const Vec3& q) const {
  const EdgePoint p = closest(q);
  return on_edge(p.edge, p.t);
}

}  // namespace capscatter
