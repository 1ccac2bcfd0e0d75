// test_features.cpp — feature edges by angle, the feature graph and its checks, the skeleton
// projection, feature-preserving sampling (feature_constraint.h) and their C ABI.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "base/error.h"
#include "capscatter.h"
#include "diagram/restricted_power_diagram.h"
#include "geometry/feature_graph.h"
#include "geometry/feature_skeleton.h"
#include "sampling/feature_constraint.h"
#include "sampling/sampler.h"
#include "test_meshes.h"

using namespace capscatter;
using namespace capscatter_test;

namespace {

// Cube [0,1]^3, each face an n x n grid of 2 n^2 triangles, outward oriented, vertices shared.
Arrays grid_cube(int n) {
  Arrays a;
  std::map<std::array<int, 3>, int32_t> index;
  auto vertex = [&](std::array<int, 3> g) {
    auto it = index.find(g);
    if (it != index.end()) return it->second;
    const int32_t id = a.nv();
    for (int k = 0; k < 3; ++k) a.V.push_back(double(g[k]) / n);
    index[g] = id;
    return id;
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          auto at = [&](int di, int dj) {
            std::array<int, 3> g{};
            g[axis] = side * n;
            g[u] = i + di;
            g[v] = j + dj;
            return vertex(g);
          };
          const int32_t p = at(0, 0), q = at(1, 0), r = at(1, 1), s = at(0, 1);
          if (side) a.F.insert(a.F.end(), {p, q, r, p, r, s});
          else a.F.insert(a.F.end(), {p, r, q, p, s, r});
        }
    }
  return a;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    EXPECT_EQ(e.status(), CAPSCATTER_ERROR_INVALID_ARGUMENT);
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return "";
}

// Distance of p to the nearest cube edge (the cube's 12 edges).
double cube_edge_distance(const Vec3& p) {
  double best = 1e300;
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    for (double a : {0.0, 1.0})
      for (double b : {0.0, 1.0}) best = std::min(best, std::hypot(p[u] - a, p[v] - b));
  }
  return best;
}

}  // namespace

TEST(FeatureEdges, CubeEdgesByAngleOnly) {
  const SurfaceMesh m = build(grid_cube(3));
  // 12 cube edges of 3 mesh edges each; the flat diagonals and grid lines are not features.
  EXPECT_EQ(detect_feature_edges(m, 60, false).size(), 36u);
  EXPECT_EQ(detect_feature_edges(m, 89, true).size(), 36u);  // closed: no boundary
  EXPECT_EQ(detect_feature_edges(m, 91, false).size(), 0u);
  EXPECT_EQ(detect_feature_edges(m, -1, true).size(), 0u);
  const std::vector<MeshEdge> e = detect_feature_edges(m, 60, false);
  EXPECT_TRUE(std::is_sorted(e.begin(), e.end()));
  for (const MeshEdge& x : e) EXPECT_LT(x[0], x[1]);
}

TEST(FeatureEdges, OrientationOfEachTriangleIsTakenIntoAccount) {
  // A flat grid with every other triangle flipped: no fold anywhere, so no edge by angle.
  Arrays a = grid_square(4);
  for (int32_t f = 0; f < a.nt(); f += 2) std::swap(a.F[3 * f + 1], a.F[3 * f + 2]);
  const SurfaceMesh m = build(a);
  EXPECT_EQ(detect_feature_edges(m, 10, false).size(), 0u);
  EXPECT_EQ(detect_feature_edges(m, -1, true).size(), 16u);  // 4 sides of 4 edges
}

TEST(FeatureEdges, AngleOutsideItsDomainIsAnError) {
  const SurfaceMesh m = build(grid_square(2));
  EXPECT_NE(error_of([&] { detect_feature_edges(m, 181, false); }).find("[0, 180]"), std::string::npos);
  error_of([&] { detect_feature_edges(m, std::nan(""), false); });
}

TEST(FeatureGraph, BadEdgesAreNamed) {
  const SurfaceMesh m = build(grid_square(2));  // 9 vertices
  EXPECT_NE(error_of([&] { make_feature_graph(m, {{0, 1}, {0, 9}}); }).find("feature edge 1 (0, 9)"), std::string::npos);
  EXPECT_NE(error_of([&] { make_feature_graph(m, {{3, 3}}); }).find("itself"), std::string::npos);
  EXPECT_NE(error_of([&] { make_feature_graph(m, {{0, 8}}); }).find("not an edge"), std::string::npos);
  EXPECT_NE(error_of([&] { make_feature_graph(m, {{-1, 2}}); }).find("outside"), std::string::npos);
}

TEST(FeatureGraph, CornersOfACubeAndOfAnOpenCurve) {
  const SurfaceMesh cube = build(grid_cube(2));
  const FeatureGraph g = make_feature_graph(cube, detect_feature_edges(cube, 60, false));
  ASSERT_EQ(g.corners.size(), 8u);  // three curves meet at every cube vertex
  for (int32_t v : g.corners)
    for (int k = 0; k < 3; ++k) EXPECT_TRUE(cube.vertices[v][k] == 0 || cube.vertices[v][k] == 1);
  // The boundary of a square: a closed curve turning by 90 degrees at the 4 corners.
  const SurfaceMesh sq = build(grid_square(3));
  const FeatureGraph b = make_feature_graph(sq, detect_feature_edges(sq, -1, true));
  EXPECT_EQ(b.corners.size(), 4u);
  // One straight open chain (reversed and repeated pairs are the same edges): 2 ends.
  const FeatureGraph c = make_feature_graph(sq, {{0, 1}, {2, 1}, {1, 0}});
  EXPECT_EQ(c.edges.size(), 2u);
  EXPECT_EQ(c.corners, (std::vector<int32_t>{0, 2}));
}

TEST(FeatureGraph, EdgesWithoutMassAreLeftOut) {
  const Arrays a = grid_square(2);
  std::vector<double> rho(a.nv(), 1.0);
  rho[0] = rho[1] = rho[3] = rho[4] = 0;  // the corner square (0, 1, 4, 3) has no mass
  const SurfaceMesh m = build(a, &rho);
  const FeatureGraph g = make_feature_graph(m, {{0, 1}, {1, 2}});
  ASSERT_EQ(g.edges.size(), 1u);
  EXPECT_EQ(g.edges[0], (MeshEdge{1, 2}));
}

TEST(FeatureSkeleton, ClosestPointsLieOnTheEdgesAndOnTheSurface) {
  const SurfaceMesh m = build(grid_cube(2));
  const FeatureGraph g = make_feature_graph(m, detect_feature_edges(m, 60, false));
  const SurfaceProjector projector(m);
  const FeatureSkeleton skeleton(projector, g);
  for (const Vec3& q : {Vec3(0.3, -0.2, -0.1), Vec3(0.5, 0.5, 1.4), Vec3(1.2, 0.7, 0.5)}) {
    const SurfacePoint p = skeleton.project(q);
    EXPECT_LT(cube_edge_distance(p.position), 1e-15);
    const auto& t = m.faces[p.face];
    const Vec3 back = (1 - p.u - p.v) * m.vertices[t[0]] + p.u * m.vertices[t[1]] + p.v * m.vertices[t[2]];
    EXPECT_EQ(norm(back - p.position), 0.0);
  }
  EXPECT_NEAR(norm(skeleton.project(Vec3(0.3, -0.2, -0.1)).position - Vec3(0.3, 0, 0)), 0, 1e-15);
}

// The curves of a cube's edges: 12, each from corner to corner, arc lengths adding up along them.
TEST(FeatureCurves, ChainsBetweenCornersWithTheirArcLengths) {
  const SurfaceMesh m = build(grid_cube(3));
  const FeatureGraph g = make_feature_graph(m, detect_feature_edges(m, 60, false));
  const FeatureCurves c = feature_curves(m, g);
  ASSERT_EQ(c.length.size(), 12u);
  for (size_t k = 0; k < c.length.size(); ++k) {
    EXPECT_NEAR(c.length[k], 1.0, 1e-15);
    EXPECT_EQ(c.between_corners[k], 1);
    ASSERT_EQ(c.edges[k].size(), 3u);
    for (size_t j = 0; j < 3; ++j) {
      const int32_t e = c.edges[k][j];
      EXPECT_EQ(c.edge_curve[e], (int32_t)k);
      EXPECT_DOUBLE_EQ(std::min(c.edge_arc[e][0], c.edge_arc[e][1]), c.edge_start[k][j]);
      EXPECT_NEAR(std::abs(c.edge_arc[e][1] - c.edge_arc[e][0]), 1.0 / 3, 1e-15);
    }
  }
}

// Feature-preserving sampling on a cube with its 12 edges: exact capacities, no empty cell, the
// corners hold samples, the samples near an edge are on it, the same bytes for 1 and 2 threads.
TEST(FeatureSampling, CubeEdgesKeepTheirSamples) {
  const SurfaceMesh m = build(grid_cube(6));
  SamplerInput in;
  in.group_counts = {300};
  in.feature_edges = detect_feature_edges(m, 60, false);
  SamplerOptions o1, o2;
  o1.threads = 1;
  o2.threads = 2;
  const SamplerResult a = run_sampler(m, in, o1), b = run_sampler(m, in, o2);
  const double h = std::sqrt(2.0 * 6 / (std::sqrt(3.0) * 300));
  int on_edges = 0, corners = 0;
  for (size_t i = 0; i < a.points.size(); ++i) {
    EXPECT_LE(std::abs(a.masses[i] / a.targets[i] - 1), 1e-4);
    EXPECT_GT(a.masses[i], 0);
    const double d = cube_edge_distance(a.points[i].position);
    EXPECT_TRUE(d < 1e-15 || d >= 0.3 * h) << "sample " << i << " at " << d / h << " spacings from an edge";
    on_edges += d < 1e-15;
    const Vec3& p = a.points[i].position;
    const bool corner = (p.x == 0 || p.x == 1) && (p.y == 0 || p.y == 1) && (p.z == 0 || p.z == 1);
    corners += corner;
    // Corner clearance: on an edge, only a corner's sample is nearer than 0.7 h to a cube vertex.
    double to_vertex = 1e300;
    for (int v = 0; v < 8; ++v) to_vertex = std::min(to_vertex, norm(p - Vec3(v & 1, (v >> 1) & 1, (v >> 2) & 1)));
    if (d < 1e-15 && !corner) EXPECT_GE(to_vertex, kCornerClearance * h * (1 - 1e-12)) << "sample " << i;
    EXPECT_EQ(p.x, b.points[i].position.x);
    EXPECT_EQ(p.y, b.points[i].position.y);
    EXPECT_EQ(p.z, b.points[i].position.z);
    EXPECT_EQ(a.weights[i], b.weights[i]);
  }
  EXPECT_EQ(corners, 8);
  // 12 unit edges at spacing about h: 12 / h samples give or take the corners' share.
  EXPECT_GT(on_edges, 0.8 * 12 / h);
  EXPECT_LT(on_edges, 1.25 * 12 / h + 8);
  EXPECT_NE(a.stats_json.find("\"feature_corners\": 8"), std::string::npos) << a.stats_json;
}

// fill_curve_gaps: a straight curve between two rows of samples 0.45 spacings off it on either
// side, staggered by half of their 0.9-spacing pitch, lies in cells that each hold 0.45 spacings
// of it and no sample within 0.3: by chord and reach none goes onto it. The stretches longer
// than kFeatureGapRun spacings give their longest chord's cell to it, so along the curve no
// stretch of cells off it is longer than that.
TEST(FeatureConstraintCells, StretchesOfShortChordsGiveACellToTheCurve) {
  const SurfaceMesh m = build(grid_square(20));
  std::vector<MeshEdge> edges;  // y = 0.5 from x = 0.2 to 0.8 (grid vertices 21 apart)
  for (int i = 4; i < 16; ++i) edges.push_back({10 * 21 + i, 10 * 21 + i + 1});
  const FeatureGraph graph = make_feature_graph(m, edges);
  const SurfaceProjector projector(m);
  const FeatureConstraint features(projector, graph);
  const double h = 0.1, pitch = 0.9 * h;
  std::vector<SurfacePoint> points;
  for (int row = 0; row < 7; ++row)
    for (int side : {-1, 1})
      for (int k = 0; k * pitch < 1; ++k) {
        const double x = (k + (side > 0 ? 0.25 : 0.75) + 0.5 * row) * pitch;
        const double y = 0.5 + side * (0.45 + 0.8 * row) * h;
        if (x < 1 && y > 0 && y < 1) points.push_back(projector.project(Vec3(std::fmod(x, 1.0), y, 0)));
      }
  std::vector<Vec3> x = positions_of(points);
  RpdResult rpd;
  evaluate_rpd(m, x, {}, RpdOptions(), rpd);
  const std::vector<double> spacing(points.size(), h);
  const std::vector<uint8_t> flags = features.crossed_cells(rpd, points, {}, spacing);
  int flagged = 0;
  for (uint8_t f : flags) flagged += f;
  EXPECT_GE(flagged, 2);
  double run = 0, longest = 0;
  for (double t = 0.2; t <= 0.8; t += 1e-4) {  // the owners along the curve (weights 0: nearest)
    size_t owner = 0;
    for (size_t i = 1; i < x.size(); ++i)
      if (norm2(x[i] - Vec3(t, 0.5, 0)) < norm2(x[owner] - Vec3(t, 0.5, 0))) owner = i;
    run = flags[owner] ? 0 : run + 1e-4;
    longest = std::max(longest, run);
  }
  EXPECT_LE(longest, kFeatureGapRun * h + 1e-3);
}

// The reach rule holds for a sample the last constraint put on a curve whose cell no longer
// meets it: with a weight far below its neighbours' it owns nothing, and it stays on the curve.
TEST(FeatureConstraintCells, ASampleOnACurveWithoutItsCellStaysOnIt) {
  const SurfaceMesh m = build(grid_square(20));
  std::vector<MeshEdge> edges;  // y = 0.5 from x = 0.2 to 0.8
  for (int i = 4; i < 16; ++i) edges.push_back({10 * 21 + i, 10 * 21 + i + 1});
  const FeatureGraph graph = make_feature_graph(m, edges);
  const SurfaceProjector projector(m);
  FeatureConstraint features(projector, graph);
  std::vector<SurfacePoint> points;
  for (int j = 0; j < 10; ++j)
    for (int i = 0; i < 10; ++i) points.push_back(projector.project(Vec3(0.05 + 0.1 * i, 0.03 + 0.1 * j, 0)));
  points.push_back(projector.project(Vec3(0.52, 0.5, 0)));  // on the curve
  std::vector<uint8_t> put(points.size(), 0);
  put.back() = 1;
  features.constrain(put, std::vector<double>(points.size(), 0.0), points);  // (no corners pinned)
  std::vector<double> weights(points.size(), 0.0);
  weights.back() = -1;
  RpdResult rpd;
  evaluate_rpd(m, positions_of(points), weights, RpdOptions(), rpd);
  ASSERT_EQ(rpd.mass.back(), 0.0);
  const std::vector<uint8_t> flags = features.crossed_cells(rpd, points, weights, std::vector<double>(points.size(), 0.1));
  EXPECT_EQ(flags.back(), 1);
}

// even_out: the samples constrain() put on a curve between two corners, however unevenly, end
// at equal gaps (equal local spacings) in their order; with more of them than the corner
// clearance allows at equal gaps, the end gaps are the clearance and the inner ones equal.
TEST(FeatureConstraintCells, EvenOutSpreadsACurvesSamplesBetweenItsCorners) {
  const SurfaceMesh m = build(grid_square(20));
  std::vector<MeshEdge> edges;  // y = 0.5 from x = 0.2 to 0.8; its ends are corners
  for (int i = 4; i < 16; ++i) edges.push_back({10 * 21 + i, 10 * 21 + i + 1});
  const FeatureGraph graph = make_feature_graph(m, edges);
  const SurfaceProjector projector(m);
  for (const std::vector<double>& xs : {std::vector<double>{0.3, 0.33, 0.6, 0.75},
                                        std::vector<double>{0.25, 0.3, 0.31, 0.4, 0.5, 0.52, 0.7, 0.78}}) {
    FeatureConstraint features(projector, graph);
    std::vector<SurfacePoint> points{projector.project(Vec3(0.2, 0.5, 0)), projector.project(Vec3(0.8, 0.5, 0))};
    for (double x : xs) points.push_back(projector.project(Vec3(x, 0.5, 0)));
    points.push_back(projector.project(Vec3(0.5, 0.2, 0)));  // off the curve, not flagged
    features.pin_corners(points, std::vector<double>(points.size(), 0.1));
    std::vector<uint8_t> flags(points.size(), 1);
    flags.back() = 0;
    const double h = 0.1;
    const std::vector<double> spacing(points.size(), h), clearance(points.size(), kCornerClearance * h);
    features.constrain(flags, clearance, points);
    features.even_out(spacing, clearance, points);
    const size_t k = xs.size();
    const double equal = 0.6 / (k + 1), end = std::max(equal, kCornerClearance * h);
    const double inner = (0.6 - 2 * end) / (k - 1);
    for (size_t j = 0; j < k; ++j) {
      EXPECT_NEAR(points[2 + j].position.x, 0.2 + end + j * inner, 1e-12) << "sample " << j << " of " << k;
      EXPECT_EQ(points[2 + j].position.y, 0.5);
    }
    EXPECT_EQ(points[0].position.x, 0.2);
    EXPECT_EQ(points[1].position.x, 0.8);
    EXPECT_EQ(points.back().position.y, 0.2);
  }
}

// Corners closer than kCornerMerge local spacings share one sample: on y = 0.5 from x = 0.2 to
// 0.8 with a step of 0.05 up at x = 0.8 (spacing 0.1), the turn at (0.8, 0.5) (two edges) is the
// group's centre and the step's end (one edge) joins it; the step is not constrained, and the
// long curve's samples keep the clearance from its end at the centre.
TEST(FeatureConstraintCells, CornersCloserThanTheMergeRadiusShareOneSample) {
  const SurfaceMesh m = build(grid_square(20));
  std::vector<MeshEdge> edges;
  for (int i = 4; i < 16; ++i) edges.push_back({10 * 21 + i, 10 * 21 + i + 1});
  edges.push_back({10 * 21 + 16, 11 * 21 + 16});  // (0.8, 0.5) - (0.8, 0.55)
  const FeatureGraph graph = make_feature_graph(m, edges);
  ASSERT_EQ(graph.corners.size(), 3u);
  const SurfaceProjector projector(m);
  FeatureConstraint features(projector, graph);
  std::vector<SurfacePoint> points;
  for (int j = 0; j < 10; ++j)
    for (int i = 0; i < 10; ++i) points.push_back(projector.project(Vec3(0.05 + 0.1 * i, 0.03 + 0.1 * j, 0)));
  const double h = 0.1;
  const std::vector<double> spacing(points.size(), h);
  features.pin_corners(points, spacing);
  EXPECT_EQ(features.corner_count(), 2);
  EXPECT_EQ(features.graph_corner_count(), 3);
  int32_t at_step_end = 0, at_turn = 0;
  for (const SurfacePoint& p : points) {
    at_step_end += norm(p.position - Vec3(0.8, 0.55, 0)) < 1e-12;
    at_turn += norm(p.position - Vec3(0.8, 0.5, 0)) < 1e-12;
  }
  EXPECT_EQ(at_step_end, 0);
  EXPECT_EQ(at_turn, 1);
  // A sample beside the step only: not flagged, not projected.
  points[0] = projector.project(Vec3(0.815, 0.53, 0));
  RpdResult rpd;
  evaluate_rpd(m, positions_of(points), std::vector<double>(points.size(), 0.0), RpdOptions(), rpd);
  const std::vector<uint8_t> flags = features.crossed_cells(rpd, points, {}, spacing);
  EXPECT_EQ(flags[0], 0);
  // The clearance from the long curve's end at the centre is kCornerClearance spacings.
  std::vector<uint8_t> put(points.size(), 0);
  put[1] = 1;
  points[1] = projector.project(Vec3(0.78, 0.5, 0));
  features.constrain(put, std::vector<double>(points.size(), kCornerClearance * h), points);
  EXPECT_NEAR(points[1].position.x, 0.8 - kCornerClearance * h, 1e-12);
}

// A curve between two junctions of different corner groups whose samples are fewer than
// kShortCurve local spacings apart along it carries no sample of its own: in an H of two
// upright curves x = 0.3 and x = 0.45 (y from 0.2 to 0.8) and the bar y = 0.5 between them,
// the bar is 1.5 spacings of 0.1 long (a sample 0.015 beside it is not flagged) but 1.67
// spacings of 0.09 (the same sample is within kFeatureReach of it and flagged). The junctions
// are more than a spacing apart, so each holds a sample either way. A curve of that length with
// a free end (a step from (0.8, 0.5) to (0.8, 0.65) at the end of y = 0.5) is constrained as
// usual: the sample 0.015 beside it is flagged at a spacing of 0.1.
TEST(FeatureConstraintCells, AShortCurveBetweenJunctionsCarriesNoSampleOfItsOwn) {
  const SurfaceMesh m = build(grid_square(20));
  std::vector<MeshEdge> edges;
  for (int i : {6, 9})
    for (int j = 4; j < 16; ++j) edges.push_back({j * 21 + i, (j + 1) * 21 + i});
  for (int i = 6; i < 9; ++i) edges.push_back({10 * 21 + i, 10 * 21 + i + 1});
  const FeatureGraph graph = make_feature_graph(m, edges);
  ASSERT_EQ(graph.corners.size(), 6u);
  std::vector<MeshEdge> step_edges;
  for (int i = 4; i < 16; ++i) step_edges.push_back({10 * 21 + i, 10 * 21 + i + 1});
  for (int j = 10; j < 13; ++j) step_edges.push_back({j * 21 + 16, (j + 1) * 21 + 16});
  const FeatureGraph step = make_feature_graph(m, step_edges);
  ASSERT_EQ(step.corners.size(), 3u);
  const SurfaceProjector projector(m);
  const auto flagged = [&](const FeatureGraph& graph, double h, const Vec3& at) {
    FeatureConstraint features(projector, graph);
    std::vector<SurfacePoint> points;
    for (int j = 0; j < 10; ++j)
      for (int i = 0; i < 10; ++i) points.push_back(projector.project(Vec3(0.05 + 0.1 * i, 0.03 + 0.1 * j, 0)));
    const std::vector<double> spacing(points.size(), h);
    features.pin_corners(points, spacing);
    EXPECT_EQ(features.corner_count(), (int32_t)graph.corners.size()) << h;
    points[0] = projector.project(at);
    RpdResult rpd;
    evaluate_rpd(m, positions_of(points), std::vector<double>(points.size(), 0.0), RpdOptions(), rpd);
    const std::vector<uint8_t> flags = features.crossed_cells(rpd, points, {}, spacing);
    std::vector<uint8_t> put(points.size(), 0);
    put[0] = 1;
    features.constrain(put, std::vector<double>(points.size(), kCornerClearance * h), points);
    EXPECT_EQ(features.on_curve(0), flags[0] == 1) << h;
    return flags[0] == 1;
  };
  EXPECT_FALSE(flagged(graph, 0.1, Vec3(0.38, 0.515, 0)));
  EXPECT_TRUE(flagged(graph, 0.09, Vec3(0.38, 0.515, 0)));
  EXPECT_TRUE(flagged(step, 0.1, Vec3(0.815, 0.58, 0)));
}

// More corners holding a sample than samples: the unit cube's 8 corners, a spacing of 0.1 (so
// none share a sample), 5 samples. (Corners at least a spacing apart seldom outnumber the
// samples: 5 samples on this cube have a spacing of 1.2, and its corners would share.)
TEST(FeatureSampling, MoreCornersThanSamplesIsAnError) {
  const SurfaceMesh m = build(grid_cube(2));
  const FeatureGraph graph = make_feature_graph(m, detect_feature_edges(m, 60, false));
  const SurfaceProjector projector(m);
  FeatureConstraint features(projector, graph);
  std::vector<SurfacePoint> points;
  for (int i = 0; i < 5; ++i) points.push_back(projector.project(Vec3(0.1 + 0.2 * i, 0.5, 0)));
  EXPECT_NE(error_of([&] { features.pin_corners(points, std::vector<double>(points.size(), 0.1)); }).find("8 corners"),
            std::string::npos);
}

// The C ABI: capscatter_feature_edges (count, then the pairs; a short buffer is an error), and
// capscatter_sample_features refuses a bad pair, a negative count, a missing array with no
// result.
TEST(FeatureCapi, EdgesAndSamplerOptions) {
  const Arrays a = grid_cube(2);
  capscatter_mesh* mesh = nullptr;
  ASSERT_EQ(capscatter_mesh_create(a.V.data(), a.nv(), a.F.data(), a.nt(), nullptr, &mesh), CAPSCATTER_OK);
  int64_t count = 0;
  ASSERT_EQ(capscatter_feature_edges(mesh, 60, 0, &count, nullptr), CAPSCATTER_OK);
  EXPECT_EQ(count, 24);
  std::vector<int32_t> pairs(2 * count, -1);
  int64_t small = count - 1;
  EXPECT_EQ(capscatter_feature_edges(mesh, 60, 0, &small, pairs.data()), CAPSCATTER_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(pairs[0], -1);  // nothing written
  ASSERT_EQ(capscatter_feature_edges(mesh, 60, 0, &count, pairs.data()), CAPSCATTER_OK);
  EXPECT_EQ(capscatter_feature_edges(mesh, 200, 0, &count, nullptr), CAPSCATTER_ERROR_INVALID_ARGUMENT);

  const int32_t bad[] = {0, 1, 0, 4000};
  const int32_t n[] = {40};
  capscatter_result* r = reinterpret_cast<capscatter_result*>(1);
  auto sample = [&](const int32_t* edges, int32_t count) {
    return capscatter_sample_features(mesh, 1, n, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, edges,
                                      count, nullptr, &r);
  };
  EXPECT_EQ(sample(bad, 2), CAPSCATTER_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(r, nullptr);
  EXPECT_NE(std::string(capscatter_last_error()).find("feature edge 1"), std::string::npos);
  EXPECT_EQ(sample(bad, -1), CAPSCATTER_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(sample(nullptr, 3), CAPSCATTER_ERROR_INVALID_ARGUMENT);
  ASSERT_EQ(sample(pairs.data(), (int32_t)count), CAPSCATTER_OK);
  capscatter_result_free(r);
  capscatter_mesh_free(mesh);
}
