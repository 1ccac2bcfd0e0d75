// test_local_feature_size.cpp — the local feature size (poles, clamp, Lipschitz envelope), the
// adaptive density built from it, and its C ABI.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "base/error.h"
#include "capscatter.h"
#include "geometry/dense_surface_sampling.h"
#include "geometry/local_feature_size.h"
#include "test_meshes.h"

using namespace capscatter;
using namespace capscatter_test;

namespace {

Arrays scaled(Arrays a, double s) {
  for (double& x : a.V) x *= s;
  return a;
}

// Two parallel unit squares gap apart (z = 0 and z = gap), each an n x n grid.
Arrays two_sheets(int n, double gap) {
  Arrays a = grid_square(n, 0.0), b = grid_square(n, gap);
  const int32_t offset = a.nv();
  a.V.insert(a.V.end(), b.V.begin(), b.V.end());
  for (int32_t i : b.F) a.F.push_back(i + offset);
  return a;
}

void expect_lipschitz_and_clamped(const SurfaceMesh& m, const std::vector<double>& lfs) {
  const double diagonal = m.bbox_diagonal();
  for (double l : lfs) {
    EXPECT_GE(l, kLfsFloorFraction * diagonal);
    EXPECT_LE(l, diagonal);
  }
  for (const auto& t : m.faces)
    for (int k = 0; k < 3; ++k) {
      const int32_t u = t[k], v = t[(k + 1) % 3];
      const double edge = norm(m.vertices[u] - m.vertices[v]);
      EXPECT_LE(lfs[v], lfs[u] + edge * (1 + 1e-12)) << "edge " << u << "-" << v;
      EXPECT_LE(lfs[u], lfs[v] + edge * (1 + 1e-12)) << "edge " << u << "-" << v;
    }
}

}  // namespace

TEST(LocalFeatureSize, SphereOfRadiusRHasLfsR) {
  const double r = 2.5;
  const SurfaceMesh m = build(scaled(icosphere(3), r));
  const std::vector<double> lfs = local_feature_size(m);
  ASSERT_EQ(lfs.size(), m.vertices.size());
  for (double l : lfs) {
    EXPECT_GT(l, 0.9 * r);
    EXPECT_LT(l, 1.02 * r);
  }
  expect_lipschitz_and_clamped(m, lfs);
}

TEST(LocalFeatureSize, CloseParallelSheetsHaveHalfTheGap) {
  const double gap = 0.06;
  const SurfaceMesh m = build(two_sheets(50, gap));  // spacing 0.02: the poles sit within it
  const std::vector<double> lfs = local_feature_size(m);
  for (size_t v = 0; v < m.vertices.size(); ++v) {
    const Vec3& p = m.vertices[v];
    if (p.x < 0.2 || p.x > 0.8 || p.y < 0.2 || p.y > 0.8) continue;
    EXPECT_GT(lfs[v], 0.45 * gap) << v;
    EXPECT_LT(lfs[v], 0.6 * gap) << v;
  }
  expect_lipschitz_and_clamped(m, lfs);
}

TEST(LocalFeatureSize, FlatSheetHasNoFeatureAndTheUpperClamp) {
  const SurfaceMesh m = build(grid_square(10));
  const std::vector<double> lfs = local_feature_size(m);
  for (double l : lfs) EXPECT_EQ(l, m.bbox_diagonal());
}

TEST(LocalFeatureSize, TinyFeatureIsClampedAndSpreadsOnlyByDistance) {
  // A sphere with one vertex pulled out into a spike: the poles near the spike come close to the
  // surface, the floor holds, and far from the spike lfs stays the sphere's radius.
  Arrays a = icosphere(3);
  for (int k = 0; k < 3; ++k) a.V[k] *= 1.3;  // vertex 0 pushed outwards
  const SurfaceMesh m = build(a);
  const std::vector<double> lfs = local_feature_size(m);
  expect_lipschitz_and_clamped(m, lfs);
  EXPECT_LT(lfs[0], 0.3);
  for (size_t v = 0; v < m.vertices.size(); ++v)
    if (norm(m.vertices[v] - m.vertices[0]) > 1.2) EXPECT_GT(lfs[v], 0.85) << v;
}

TEST(LocalFeatureSize, DenseSamplingFillsLongEdgesAndLargeTrianglesOnly) {
  const SurfaceMesh m = build(grid_square(1));  // two triangles, sides 1, diagonal sqrt 2
  const std::vector<SurfaceSample> s = dense_surface_samples(m, 0.1);
  // 4 vertices; 9 points on each side, 14 on the diagonal; 91 grid nodes inside each triangle.
  ASSERT_EQ(s.size(), 4u + 4 * 9 + 14 + 2 * 91);
  for (const SurfaceSample& p : s) {
    EXPECT_EQ(p.position.z, 0.0);
    EXPECT_GE(std::min(p.position.x, p.position.y), 0.0);
    EXPECT_LE(std::max(p.position.x, p.position.y), 1.0);
    EXPECT_NEAR(std::abs(p.normal.z), 1.0, 1e-15);
  }
  for (size_t i = 0; i < s.size(); ++i)
    for (size_t j = i + 1; j < s.size(); ++j) EXPECT_GT(norm(s[i].position - s[j].position), 0.04);
  EXPECT_EQ(dense_surface_samples(m, 0.75).size(), 4u);  // nothing is longer than 2 x 0.75
}

TEST(LocalFeatureSize, LipschitzEnvelopeIsTheLargestOneLipschitzFunctionBelow) {
  const SurfaceMesh m = build(grid_square(4));  // spacing 0.25, diagonals of length 0.25 sqrt 2
  std::vector<double> f(m.vertices.size(), 10.0);
  f[0] = 0.0;  // corner (0, 0)
  lipschitz_envelope(m, f);
  // Graph distance from the corner: along the diagonal edges (i, i) and then straight.
  for (size_t v = 0; v < m.vertices.size(); ++v) {
    const double x = m.vertices[v].x, y = m.vertices[v].y;
    const double expected = std::sqrt(2.0) * std::min(x, y) + std::abs(x - y);
    EXPECT_NEAR(f[v], expected, 1e-12) << v;
  }
}

TEST(LocalFeatureSize, DensityIsLfsToMinusTwiceTheStrengthWithMaximumOne) {
  const SurfaceMesh m = build(grid_square(2));
  std::vector<double> lfs(m.vertices.size());
  for (size_t v = 0; v < lfs.size(); ++v) lfs[v] = 0.5 + 0.25 * v;
  const std::vector<double> uniform = lfs_density(m, lfs, 0.0);
  for (double r : uniform) EXPECT_EQ(r, 1.0);
  const std::vector<double> paper = lfs_density(m, lfs, 1.0);
  for (size_t v = 0; v < lfs.size(); ++v) EXPECT_NEAR(paper[v], std::pow(0.5 / lfs[v], 2), 1e-15);
  EXPECT_EQ(*std::max_element(paper.begin(), paper.end()), 1.0);
  const std::vector<double> strong = lfs_density(m, lfs, 2.0);
  for (size_t v = 0; v < lfs.size(); ++v) EXPECT_NEAR(strong[v], std::pow(0.5 / lfs[v], 4), 1e-15);
  EXPECT_THROW(lfs_density(m, lfs, -0.1), Error);
  EXPECT_THROW(lfs_density(m, lfs, 2.1), Error);
  EXPECT_THROW(lfs_density(m, lfs, NAN), Error);
}

TEST(LocalFeatureSize, CApiMatchesTheLibraryAndWritesNothingOnError) {
  const Arrays a = two_sheets(12, 0.1);
  capscatter_mesh* mesh = nullptr;
  ASSERT_EQ(capscatter_mesh_create(a.V.data(), a.nv(), a.F.data(), a.nt(), nullptr, &mesh), CAPSCATTER_OK);
  const SurfaceMesh m = build(a);
  const std::vector<double> lfs = local_feature_size(m);
  const std::vector<double> rho = lfs_density(m, lfs, 1.0);
  std::vector<double> got_lfs(a.nv(), -1), got_rho(a.nv(), -1);
  ASSERT_EQ(capscatter_density_lfs(mesh, 1.0, got_lfs.data(), got_rho.data()), CAPSCATTER_OK);
  EXPECT_EQ(got_lfs, lfs);
  EXPECT_EQ(got_rho, rho);
  ASSERT_EQ(capscatter_density_lfs(mesh, 0.5, nullptr, got_rho.data()), CAPSCATTER_OK);
  EXPECT_EQ(got_rho, lfs_density(m, lfs, 0.5));

  std::vector<double> untouched(a.nv(), -7);
  EXPECT_EQ(capscatter_density_lfs(mesh, 3.0, untouched.data(), untouched.data()),
            CAPSCATTER_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(capscatter_last_error()).find("strength"), std::string::npos);
  EXPECT_EQ(capscatter_density_lfs(nullptr, 1.0, untouched.data(), nullptr), CAPSCATTER_ERROR_INVALID_ARGUMENT);
  for (double x : untouched) EXPECT_EQ(x, -7);
  capscatter_mesh_free(mesh);
}
