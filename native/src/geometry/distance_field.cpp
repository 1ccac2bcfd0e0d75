// distance_field.cpp — CGAL AABB trees (triangles, segments) and a kd-tree (points).
#include "geometry/distance_field.h"

#include <CGAL/AABB_segment_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Orthogonal_k_neighbor_search.h>
#include <CGAL/Search_traits_3.h>

#include <cmath>
#include <limits>
#include <string>

#include "base/error.h"
#include "base/parallel.h"

namespace capscatter {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using Triangle = K::Triangle_3;
using Segment = K::Segment_3;
using TriangleTree = CGAL::AABB_tree<CGAL::AABB_traits<
    K, CGAL::AABB_triangle_primitive<K, std::vector<Triangle>::const_iterator>>>;
using SegmentTree = CGAL::AABB_tree<CGAL::AABB_traits<
    K, CGAL::AABB_segment_primitive<K, std::vector<Segment>::const_iterator>>>;
using PointSearch = CGAL::Orthogonal_k_neighbor_search<CGAL::Search_traits_3<K>>;

void check_index(int32_t index, int32_t n_vertices, const char* what, int64_t item) {
  if (index < 0 || index >= n_vertices)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, std::string("zone ") + what + " " +
                                                std::to_string(item) + " uses vertex " +
                                                std::to_string(index) + ", out of range");
}
}  // namespace

struct DistanceField::Trees {
  std::vector<Triangle> triangles;
  std::vector<Segment> segments;
  std::vector<Point> points;
  TriangleTree triangle_tree;
  SegmentTree segment_tree;
  PointSearch::Tree point_tree;
};

DistanceField::DistanceField(const double* vertices, int32_t n_vertices, const int32_t* triangles,
                             int32_t n_triangles, const int32_t* edges, int32_t n_edges)
    : trees_(new Trees) {
  if (n_vertices <= 0 || !vertices || n_triangles < 0 || n_edges < 0 ||
      (n_triangles > 0 && !triangles) || (n_edges > 0 && !edges))
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "the zone has no geometry");
  std::vector<Point> p(n_vertices);
  for (int32_t v = 0; v < n_vertices; ++v) {
    const double* c = vertices + 3 * int64_t(v);
    if (!std::isfinite(c[0]) || !std::isfinite(c[1]) || !std::isfinite(c[2]))
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
           "zone vertex " + std::to_string(v) + " has a non-finite coordinate");
    p[v] = Point(c[0], c[1], c[2]);
  }
  std::vector<char> used(n_vertices, 0);
  Trees& t = *trees_;
  auto add_segment = [&](int32_t a, int32_t b) {
    if (p[a] == p[b]) return;  // a zero-length edge is its end point, kept below
    t.segments.emplace_back(p[a], p[b]);
    used[a] = used[b] = 1;
  };
  for (int64_t f = 0; f < n_triangles; ++f) {
    const int32_t* i = triangles + 3 * f;
    for (int k = 0; k < 3; ++k) check_index(i[k], n_vertices, "triangle", f);
    Triangle tri(p[i[0]], p[i[1]], p[i[2]]);
    if (tri.is_degenerate()) {
      add_segment(i[0], i[1]);
      add_segment(i[1], i[2]);
      add_segment(i[2], i[0]);
    } else {
      t.triangles.push_back(tri);
      used[i[0]] = used[i[1]] = used[i[2]] = 1;
    }
  }
  for (int64_t e = 0; e < n_edges; ++e) {
    const int32_t* i = edges + 2 * e;
    for (int k = 0; k < 2; ++k) check_index(i[k], n_vertices, "edge", e);
    add_segment(i[0], i[1]);
  }
  for (int32_t v = 0; v < n_vertices; ++v)
    if (!used[v]) t.points.push_back(p[v]);
  // Distance queries start from a reference point of the tree (no lazily built accelerator,
  // which would race between concurrent first queries).
  if (!t.triangles.empty()) {
    t.triangle_tree.insert(t.triangles.begin(), t.triangles.end());
    t.triangle_tree.build();
    t.triangle_tree.do_not_accelerate_distance_queries();
  }
  if (!t.segments.empty()) {
    t.segment_tree.insert(t.segments.begin(), t.segments.end());
    t.segment_tree.build();
    t.segment_tree.do_not_accelerate_distance_queries();
  }
  if (!t.points.empty()) {
    t.point_tree.insert(t.points.begin(), t.points.end());
    t.point_tree.build();
  }
}

DistanceField::~DistanceField() = default;

double DistanceField::distance(const Vec3& q) const {
  const Point x(q.x, q.y, q.z);
  const Trees& t = *trees_;
  double d2 = std::numeric_limits<double>::infinity();
  if (!t.triangles.empty()) d2 = std::min(d2, t.triangle_tree.squared_distance(x));
  if (!t.segments.empty()) d2 = std::min(d2, t.segment_tree.squared_distance(x));
  if (!t.points.empty()) {
    PointSearch search(t.point_tree, x, 1);
    d2 = std::min(d2, search.begin()->second);
  }
  return std::sqrt(d2);
}

std::vector<double> DistanceField::distances(const std::vector<Vec3>& points, int threads) const {
  std::vector<double> out(points.size());
  parallel_chunks(int64_t(points.size()), 256, threads, [&](int64_t, int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i) out[i] = distance(points[i]);
  });
  return out;
}

}  // namespace capscatter
