// test_candidate_neighbours.cpp — the kd-tree candidate rows and the RPD evaluated with them:
// the same cells as with the regular triangulation, on several meshes and weight amplitudes.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "diagram/candidate_neighbours.h"
#include "diagram/restricted_power_diagram.h"
#include "test_meshes.h"

using namespace capscatter;
using namespace capscatter_test;

namespace {

RpdResult evaluate(const SurfaceMesh& m, const std::vector<Vec3>& x, const std::vector<double>& w,
                   RpdOptions::Neighbours source, int threads = 0) {
  RpdOptions o;
  o.threads = threads;
  o.want_energy = true;
  o.want_moment_derivative = true;
  o.neighbours = source;
  RpdResult r;
  evaluate_rpd(m, x, w, o, r);
  return r;
}

// The coupling of pair (i, j) in r (0 when j is not in i's row).
double coupling(const RpdResult& r, int32_t i, int32_t j) {
  const auto b = r.adj_index.begin() + r.adj_offset[i], e = r.adj_index.begin() + r.adj_offset[i + 1];
  const auto it = std::lower_bound(b, e, j);
  return it != e && *it == j ? r.coupling[it - r.adj_index.begin()] : 0.0;
}

// Waves of amplitude `amp` over the unit square (nearly flat for small amp).
double wave_height(double x, double y, double amp) { return amp * std::sin(9.0 * x) * std::cos(7.0 * y); }

// The height field of wave_height on an n x n grid.
Arrays wavy_grid(int n, double amp) {
  Arrays a = grid_square(n);
  for (int v = 0; v < a.nv(); ++v) a.V[3 * v + 2] = wave_height(a.V[3 * v], a.V[3 * v + 1], amp);
  return a;
}

// Every cell the same as the triangulation's: masses, moments, energies, couplings and valences,
// to rounding relative to the mean cell.
void expect_same_cells(const SurfaceMesh& m, const std::vector<Vec3>& x, const std::vector<double>& w) {
  const RpdResult rt = evaluate(m, x, w, RpdOptions::Neighbours::kTriangulation);
  const RpdResult cand = evaluate(m, x, w, RpdOptions::Neighbours::kCandidates);
  ASSERT_EQ(rt.candidate_passes, 0);
  ASSERT_GE(cand.candidate_passes, 1);
  const int32_t n = static_cast<int32_t>(x.size());
  const double mean = m.total_mass / n, scale = std::sqrt(mean);
  for (int32_t i = 0; i < n; ++i) {
    ASSERT_NEAR(cand.mass[i], rt.mass[i], 1e-11 * mean) << "site " << i;
    for (int a = 0; a < 3; ++a) ASSERT_NEAR(cand.moment[i][a], rt.moment[i][a], 1e-10 * mean * (1 + norm(x[i])));
    ASSERT_NEAR(cand.energy[i], rt.energy[i], 1e-10 * mean * scale * scale);
    ASSERT_EQ(cand.valence[i], rt.valence[i]) << "site " << i;
    for (int32_t s = rt.adj_offset[i]; s < rt.adj_offset[i + 1]; ++s)
      ASSERT_NEAR(coupling(cand, i, rt.adj_index[s]), rt.coupling[s], 1e-9 * (1 + std::abs(rt.coupling[s])));
    for (int32_t s = cand.adj_offset[i]; s < cand.adj_offset[i + 1]; ++s)
      ASSERT_NEAR(coupling(rt, i, cand.adj_index[s]), cand.coupling[s], 1e-9 * (1 + std::abs(cand.coupling[s])));
  }
}

}  // namespace

TEST(CandidateNeighbours, KthNeighbourDistanceIsTheBruteForceOne) {
  const SurfaceMesh m = build(icosphere(3));
  const auto x = random_surface_points(m, 500, 11);
  const WeightedSiteTree tree(x, {});
  for (int32_t i = 0; i < 500; i += 7) {
    std::vector<double> d;
    for (int32_t j = 0; j < 500; ++j)
      if (j != i) d.push_back(norm(x[j] - x[i]));
    std::sort(d.begin(), d.end());
    EXPECT_DOUBLE_EQ(tree.kth_neighbour_distance(i, 1), d[0]);
    EXPECT_DOUBLE_EQ(tree.kth_neighbour_distance(i, 6), d[5]);
  }
  const std::vector<Vec3> two = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_TRUE(std::isinf(WeightedSiteTree(two, {}).kth_neighbour_distance(0, 2)));
}

TEST(CandidateNeighbours, RowsAreSymmetricAndHoldEverySiteThatCanCutWithinTheRadius) {
  const SurfaceMesh m = build(wavy_grid(20, 0.05));
  const int32_t n = 800;
  const auto x = random_surface_points(m, n, 5);
  const std::vector<double> w = random_weights(n, 2e-3, 6);
  const WeightedSiteTree tree(x, w);
  Buffer<double> radius(n);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(0.01, 0.08);
  for (double& r : radius) r = U(rng);
  PowerTriangulation rows;
  build_candidate_rows(x, tree, radius, 2, rows);
  ASSERT_EQ(rows.n, n);
  int64_t needed = 0;
  auto in_row = [&](int32_t i, int32_t j) {
    return std::binary_search(rows.adj_index.begin() + rows.adj_offset[i],
                              rows.adj_index.begin() + rows.adj_offset[i + 1], j);
  };
  for (int32_t i = 0; i < n; ++i) {
    EXPECT_TRUE(std::is_sorted(rows.adj_index.begin() + rows.adj_offset[i],
                               rows.adj_index.begin() + rows.adj_offset[i + 1]));
    EXPECT_EQ(rows.hidden[i], 0);
    for (int32_t s = rows.adj_offset[i]; s < rows.adj_offset[i + 1]; ++s) {
      EXPECT_NE(rows.adj_index[s], i);
      EXPECT_TRUE(in_row(rows.adj_index[s], i));
    }
    // Brute force: j can beat i at a point within radius[i] of x_i.
    const double R = radius[i];
    for (int32_t j = 0; j < n; ++j) {
      if (j == i) continue;
      if (norm(x[j] - x[i]) < R + std::sqrt(std::max(0.0, R * R + w[j] - w[i]))) {
        ++needed;
        EXPECT_TRUE(in_row(i, j)) << i << " " << j;
      }
    }
  }
  EXPECT_GT(needed, 4 * n);
  EXPECT_EQ(rows.morton_order.size(), static_cast<size_t>(n));
}

TEST(CandidateNeighbours, TheCellsAreTheTriangulationsOnFlatWavyAndCurvedSurfaces) {
  struct Case {
    Arrays mesh;
    int n;
  };
  const std::vector<Case> cases = {{grid_square(24), 600},    {wavy_grid(40, 0.002), 900},
                                   {wavy_grid(40, 0.05), 900}, {icosphere(4), 1500},
                                   {wavy_grid(30, 0.3), 500}};
  for (size_t c = 0; c < cases.size(); ++c) {
    SCOPED_TRACE("case " + std::to_string(c));
    const SurfaceMesh m = build(cases[c].mesh);
    const auto x = random_surface_points(m, cases[c].n, 20 + c);
    const double cell = m.total_area / cases[c].n;
    for (double amplitude : {0.0, 0.1 * cell, 0.5 * cell}) {
      SCOPED_TRACE("weights " + std::to_string(amplitude / cell) + " cell areas");
      expect_same_cells(m, x, amplitude > 0 ? random_weights(x.size(), amplitude, 30 + c) : std::vector<double>{});
    }
  }
}

TEST(CandidateNeighbours, ACellBeyondItsFirstRadiusIsClippedAgainWithALargerOne) {
  // One heavy site takes a cell several spacings wide: its reach exceeds the first radius (0.8
  // times its sixth neighbour's distance), so a second pass with a grown radius is needed, and
  // the cells are still the triangulation's.
  const SurfaceMesh m = build(wavy_grid(30, 0.02));
  const auto x = random_surface_points(m, 700, 41);
  std::vector<double> w(x.size(), 0.0);
  w[17] = 0.02;  // about 14 cell areas
  const RpdResult cand = evaluate(m, x, w, RpdOptions::Neighbours::kCandidates);
  EXPECT_GE(cand.candidate_passes, 2);
  expect_same_cells(m, x, w);
}

TEST(CandidateNeighbours, ASecondPassReclipsOnlyTheChunksAroundTheGrownCellsWithTheSameBits) {
  // Sites on a jittered lattice (their first radii certify every cell) but one heavy cell, on a
  // mesh of 77 chunks of triangles: the second pass re-clips the chunks its floods and its new
  // neighbours' floods met, and keeps the others' records. A reach box makes every pass clip
  // every chunk; the cells must be the same bits either way.
  const SurfaceMesh m = build(wavy_grid(140, 0.02));
  const int64_t chunks = (static_cast<int64_t>(m.spatial_order.size()) + 511) / 512;
  constexpr int kSide = 77;
  std::mt19937 rng(43);
  std::uniform_real_distribution<double> jitter(-0.15, 0.15);
  std::vector<Vec3> x;
  for (int b = 0; b < kSide; ++b)
    for (int a = 0; a < kSide; ++a) {
      const double u = (a + 0.5 + jitter(rng)) / kSide, v = (b + 0.5 + jitter(rng)) / kSide;
      x.push_back(Vec3(u, v, wave_height(u, v, 0.02)));
    }
  std::vector<double> w(x.size(), 0.0);
  w[38 * kSide + 38] = 10.0 / (kSide * kSide);  // about ten cell areas
  RpdOptions o;
  o.want_moment_derivative = true;
  o.neighbours = RpdOptions::Neighbours::kCandidates;
  RpdResult cached, full;
  evaluate_rpd(m, x, w, o, cached);
  const std::array<double, 4> everywhere{-1e300, 1e300, -1e300, 1e300};
  o.reach_box = &everywhere;
  evaluate_rpd(m, x, w, o, full);
  ASSERT_GE(cached.candidate_passes, 2);
  EXPECT_EQ(full.candidate_passes, cached.candidate_passes);
  EXPECT_EQ(full.candidate_chunks_clipped, -1);
  EXPECT_GE(cached.candidate_chunks_clipped, chunks + 1);
  EXPECT_LE(cached.candidate_chunks_clipped, chunks + chunks / 4);
  EXPECT_EQ(0, std::memcmp(cached.mass.data(), full.mass.data(), full.mass.size() * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(cached.moment.data(), full.moment.data(), full.moment.size() * sizeof(Vec3)));
  EXPECT_EQ(cached.adj_index, full.adj_index);
  EXPECT_EQ(0, std::memcmp(cached.coupling.data(), full.coupling.data(), full.coupling.size() * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(cached.coupling_moment.data(), full.coupling_moment.data(),
                           full.coupling_moment.size() * sizeof(Vec3)));
  EXPECT_EQ(0, std::memcmp(cached.reach.data(), full.reach.data(), full.reach.size() * sizeof(double)));
  expect_same_cells(m, x, w);
}

TEST(CandidateNeighbours, CoincidentSitesAreLeftToTheTriangulation) {
  const SurfaceMesh m = build(grid_square(6));
  auto x = random_surface_points(m, 40, 3);
  x.push_back(x[0]);
  const RpdResult r = evaluate(m, x, {}, RpdOptions::Neighbours::kCandidates);
  EXPECT_EQ(r.candidate_passes, 0);
  EXPECT_EQ(std::min(r.mass[0], r.mass.back()), 0.0);
}

TEST(CandidateNeighbours, BitIdenticalWhateverTheThreadCount) {
  const SurfaceMesh m = build(wavy_grid(50, 0.05));
  const auto x = random_surface_points(m, 4000, 8);
  const std::vector<double> w = random_weights(x.size(), 0.2 / 4000, 9);
  const RpdResult r1 = evaluate(m, x, w, RpdOptions::Neighbours::kCandidates, 1);
  const RpdResult r2 = evaluate(m, x, w, RpdOptions::Neighbours::kCandidates, 2);
  ASSERT_GE(r1.candidate_passes, 1);
  EXPECT_EQ(r1.candidate_passes, r2.candidate_passes);
  EXPECT_EQ(0, std::memcmp(r1.mass.data(), r2.mass.data(), r1.mass.size() * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(r1.moment.data(), r2.moment.data(), r1.moment.size() * sizeof(Vec3)));
  EXPECT_EQ(r1.adj_index, r2.adj_index);
  EXPECT_EQ(0, std::memcmp(r1.coupling.data(), r2.coupling.data(), r1.coupling.size() * sizeof(double)));
}
