// test_metrics.cpp — quality metrics (native/src/metrics/metrics.h) on constructed cases with known
// answers, and the exact nearest-neighbour search against brute force.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "base/error.h"
#include "geometry/nearest_neighbours.h"
#include "geometry/surface_mesh.h"
#include "metrics/metrics.h"

using namespace capscatter;

namespace {

// Rectangle [0,w]x[0,h] at z = 0 as an (nx x ny) grid of quads split in two, interior vertices
// jittered (so no mesh edge lies on a lattice bisector), optional density rho(x, y).
SurfaceMesh rectangle_mesh(double w, double h, int nx, int ny, double jitter, unsigned seed,
                           double (*rho)(double, double) = nullptr) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> v, d;
  std::vector<int32_t> f;
  for (int i = 0; i <= nx; ++i)
    for (int j = 0; j <= ny; ++j) {
      double x = w * i / nx, y = h * j / ny;
      if (i > 0 && i < nx && j > 0 && j < ny) {
        x += jitter * u(rng) * w / nx;
        y += jitter * u(rng) * h / ny;
      }
      v.insert(v.end(), {x, y, 0.0});
      d.push_back(rho ? rho(x, y) : 1.0);
    }
  auto id = [&](int i, int j) { return i * (ny + 1) + j; };
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) {
      f.insert(f.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      f.insert(f.end(), {id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return make_surface_mesh(v.data(), static_cast<int32_t>(v.size() / 3), f.data(),
                           static_cast<int32_t>(f.size() / 3), rho ? d.data() : nullptr);
}

std::vector<double> brute_nn(const std::vector<Vec3>& p) {
  std::vector<double> out(p.size(), std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < p.size(); ++i)
    for (size_t j = 0; j < p.size(); ++j)
      if (i != j) {
        const double dx = p[i].x - p[j].x, dy = p[i].y - p[j].y, dz = p[i].z - p[j].z;
        out[i] = std::min(out[i], std::sqrt(dx * dx + dy * dy + dz * dz));
      }
  return out;
}

}  // namespace

TEST(NearestNeighbours, MatchesBruteForceOnVariedSets) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g(0, 1);
  std::vector<std::vector<Vec3>> sets;
  std::vector<Vec3> a, b, c, d;
  for (int i = 0; i < 700; ++i) a.emplace_back(u(rng), u(rng), u(rng));             // volume
  for (int i = 0; i < 700; ++i) b.emplace_back(u(rng), 3 * u(rng), 0.0);            // planar
  for (int i = 0; i < 500; ++i) c.emplace_back(1e-3 * g(rng), g(rng), 1e3 + g(rng)); // clustered, offset
  for (int i = 0; i < 300; ++i) d.emplace_back(std::floor(8 * u(rng)), 0.5, 0.0);   // duplicates, on a line
  for (auto* s : {&a, &b, &c, &d}) {
    const std::vector<double> got = nearest_neighbour_distances(*s, 2);
    const std::vector<double> want = brute_nn(*s);
    ASSERT_EQ(got.size(), want.size());
    for (size_t i = 0; i < got.size(); ++i) ASSERT_EQ(got[i], want[i]) << "point " << i;
  }
  EXPECT_TRUE(std::isinf(nearest_neighbour_distances({Vec3(1, 2, 3)}, 1)[0]));
  EXPECT_EQ(nearest_neighbour_distances({Vec3(1, 2, 3), Vec3(1, 2, 3)}, 1)[1], 0.0);
}

// A hexagonal lattice of spacing a tiling the rectangle [0, cols a] x [0, rows a sqrt(3)/2]
// exactly (A = n a^2 sqrt(3)/2), so the hexagonal packing spacing is a. We count INTERIOR cells
// only (sites at least 1.5 a from the rectangle's boundary; boundary cells are cut by it and
// have fewer neighbours): every one of them must have valence 6 and the exact hexagon's mass.
TEST(Metrics, HexagonalLatticeHasValenceSixAndUnitDeltas) {
  const int rows = 12, cols = 10;
  const double a = 0.37, h = a * std::sqrt(3.0) / 2;
  const SurfaceMesh mesh = rectangle_mesh(cols * a, rows * h, 7, 9, 0.35, 5);
  std::vector<Vec3> sites;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) sites.emplace_back((c + 0.25 + 0.5 * (r % 2)) * a, (r + 0.5) * h, 0.0);
  const Metrics m = evaluate_metrics(mesh, sites, {}, {}, 2);
  ASSERT_EQ(m.n, rows * cols);
  EXPECT_EQ(m.empty_cells, 0);
  EXPECT_NEAR(m.hex_spacing, a, 1e-14);
  EXPECT_NEAR(m.delta_min, 1.0, 1e-12);
  EXPECT_NEAR(m.delta_avg, 1.0, 1e-12);
  int interior = 0;
  for (int i = 0; i < m.n; ++i) {
    const Vec3& p = sites[i];
    if (p.x < 1.5 * a || p.x > cols * a - 1.5 * a || p.y < 1.5 * a || p.y > rows * h - 1.5 * a) continue;
    ++interior;
    EXPECT_EQ(m.valence[i], 6) << "site " << i;
    EXPECT_NEAR(m.mass[i], a * h, 1e-13);
    EXPECT_NEAR(m.rel_error[i], 0.0, 1e-12);
  }
  EXPECT_GE(interior, 40);
  int total = 0;
  for (int k = 0; k < 16; ++k) total += m.valence_histogram[k];
  EXPECT_EQ(total, m.n);
}

// Four sites at the quadrant centres of the unit square: equal capacities exactly; each cell
// shares an edge with two others (the diagonal one touches at a point only).
TEST(Metrics, QuadrantLayoutIsExact) {
  const SurfaceMesh mesh = rectangle_mesh(1, 1, 3, 4, 0.3, 1);
  const std::vector<Vec3> s = {{0.25, 0.25, 0}, {0.75, 0.25, 0}, {0.25, 0.75, 0}, {0.75, 0.75, 0}};
  const Metrics m = evaluate_metrics(mesh, s, {}, {}, 1);
  EXPECT_EQ(m.empty_cells, 0);
  EXPECT_LT(m.max_rel_capacity_error, 1e-13);
  EXPECT_LT(m.capacity_variance, 1e-14);
  EXPECT_EQ(m.valence_histogram[2], 4);
  const double spacing = std::sqrt(2.0 / (std::sqrt(3.0) * 4));
  EXPECT_NEAR(m.delta_min, 0.5 / spacing, 1e-13);
  EXPECT_NEAR(m.delta_avg, 0.5 / spacing, 1e-13);
}

// Two sites on the unit square: bisector at x = 0.4 without weights (masses 0.4 / 0.6), moved to
// x = 0.5 by the power weights (w0 - w1 = 0.08), or matched by given targets.
TEST(Metrics, TwoSitesErrorsWeightsAndTargets) {
  const SurfaceMesh mesh = rectangle_mesh(1, 1, 2, 2, 0.2, 2);
  const std::vector<Vec3> s = {{0.2, 0.5, 0}, {0.6, 0.5, 0}};
  const Metrics plain = evaluate_metrics(mesh, s, {}, {}, 1);
  EXPECT_NEAR(plain.mass[0], 0.4, 1e-14);
  EXPECT_NEAR(plain.max_rel_capacity_error, 0.2, 1e-13);
  EXPECT_NEAR(plain.rms_rel_capacity_error, 0.2, 1e-13);
  EXPECT_NEAR(plain.capacity_variance, 0.1, 1e-13);
  EXPECT_EQ(plain.valence_histogram[1], 2);
  const Metrics weighted = evaluate_metrics(mesh, s, {0.08, 0.0}, {}, 1);
  EXPECT_LT(weighted.max_rel_capacity_error, 1e-13);
  const Metrics targeted = evaluate_metrics(mesh, s, {}, {0.4, 0.6}, 1);
  EXPECT_LT(targeted.max_rel_capacity_error, 1e-13);
  const Metrics wrong = evaluate_metrics(mesh, s, {}, {0.6, 0.4}, 1);
  EXPECT_NEAR(wrong.max_rel_capacity_error, 0.5, 1e-13);  // |0.4 - 0.6| / 0.4
}

// Linear density rho = 1 + x (total mass 1.5): equal targets 0.75 each; the bisector x = s with
// s + s^2/2 = 0.75, s = sqrt(2.5) - 1, reached with weights w0 - w1 = 2 (x1 - x0) (s - mid).
TEST(Metrics, DensityWeightedCapacity) {
  const SurfaceMesh mesh = rectangle_mesh(1, 1, 4, 3, 0.3, 3, [](double x, double) { return 1 + x; });
  const double s = std::sqrt(2.5) - 1, x0 = 0.2, x1 = 0.8;
  const double dw = 2 * (x1 - x0) * (s - 0.5 * (x0 + x1));
  const Metrics m = evaluate_metrics(mesh, {{x0, 0.5, 0}, {x1, 0.5, 0}}, {dw, 0.0}, {}, 1);
  EXPECT_LT(m.max_rel_capacity_error, 1e-12);
  const Metrics u = evaluate_metrics(mesh, {{x0, 0.5, 0}, {x1, 0.5, 0}}, {}, {}, 1);
  EXPECT_NEAR(u.mass[0], 0.5 + 0.125, 1e-13);  // bisector at 0.5: 0.5 + 0.5^2/2
  EXPECT_NEAR(u.max_rel_capacity_error, (0.75 - 0.625) / 0.75, 1e-13);
}

TEST(Metrics, EmptyCellsAreCountedAndExcludedFromValence) {
  const SurfaceMesh mesh = rectangle_mesh(1, 1, 2, 2, 0.2, 4);
  // site 1 is hidden by its very negative weight; site 2 lies far off the surface
  const std::vector<Vec3> s = {{0.3, 0.5, 0}, {0.35, 0.5, 0}, {0.7, 0.5, 0}, {0.5, 0.5, 50}};
  const Metrics m = evaluate_metrics(mesh, s, {0, -10, 0, 0}, {}, 1);
  EXPECT_EQ(m.empty_cells, 2);
  EXPECT_EQ(m.mass[1], 0.0);
  EXPECT_EQ(m.mass[3], 0.0);
  EXPECT_NEAR(m.max_rel_capacity_error, 1.0, 1e-14);
  EXPECT_EQ(m.valence_histogram[1], 2);
  int total = 0;
  for (int k = 0; k < 16; ++k) total += m.valence_histogram[k];
  EXPECT_EQ(total, 2);
}

TEST(Metrics, BadInputIsRejected) {
  const SurfaceMesh mesh = rectangle_mesh(1, 1, 1, 1, 0, 0);
  auto status = [&](const std::vector<Vec3>& s, const std::vector<double>& w, const std::vector<double>& t) {
    try {
      evaluate_metrics(mesh, s, w, t, 1);
    } catch (const Error& e) {
      return e.status();
    }
    return 0;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(status({}, {}, {}), CAPSCATTER_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(status({{nan, 0, 0}}, {}, {}), CAPSCATTER_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(status({{0.5, 0.5, 0}}, {nan}, {}), CAPSCATTER_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(status({{0.5, 0.5, 0}}, {}, {0.0}), CAPSCATTER_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(status({{0.5, 0.5, 0}}, {}, {-1.0}), CAPSCATTER_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(status({{0.5, 0.5, 0}, {0.2, 0.2, 0}}, {0.0}, {}), CAPSCATTER_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(status({{0.5, 0.5, 0}}, {}, {}), 0);  // one site: deltas undefined, reported as 0
}

TEST(Metrics, IndependentOfThreadCount) {
  const SurfaceMesh mesh = rectangle_mesh(2, 1, 20, 10, 0.3, 9, [](double x, double y) { return 0.5 + x * y; });
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Vec3> s;
  std::vector<double> w;
  for (int i = 0; i < 3000; ++i) {
    s.emplace_back(2 * u(rng), u(rng), 0.01 * u(rng));
    w.push_back(1e-5 * u(rng));
  }
  const Metrics a = evaluate_metrics(mesh, s, w, {}, 1), b = evaluate_metrics(mesh, s, w, {}, 2);
  EXPECT_EQ(a.max_rel_capacity_error, b.max_rel_capacity_error);
  EXPECT_EQ(a.capacity_variance, b.capacity_variance);
  EXPECT_EQ(a.delta_min, b.delta_min);
  EXPECT_EQ(a.delta_avg, b.delta_avg);
  EXPECT_EQ(a.valence, b.valence);
}
