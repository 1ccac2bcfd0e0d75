// test_progress.cpp — reports (which may cancel) inside the long loops outside the RPD: the
// conjugate gradients of the weight solver and of the combined rounds, the steps of a combined
// round, and the randomness passes.
#include <gtest/gtest.h>

#include <Eigen/IterativeLinearSolvers>
#include <cstring>
#include <random>

#include "base/error.h"
#include "geometry/surface_mesh.h"
#include "geometry/surface_projection.h"
#include "sampling/randomness.h"
#include "solver/combined_round.h"
#include "solver/conjugate_gradient.h"
#include "test_laplacians.h"
#include "test_meshes.h"

using namespace capscatter;
using namespace capscatter_test;

namespace {

// The graph Laplacian of a k x k grid with random positive edge weights plus a small random
// diagonal: symmetric positive definite, and slow for CG (its condition grows like k^2).
Eigen::SparseMatrix<double> grid_laplacian(int k, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.5, 2.0);
  std::vector<Eigen::Triplet<double>> t;
  std::vector<double> diag(k * k, 0.0);
  add_grid_edges(k, 0, false, 0.5, 2.0, rng, t, diag);
  for (int i = 0; i < k * k; ++i) t.emplace_back(i, i, diag[i] + 1e-3 * u(rng));
  Eigen::SparseMatrix<double> L(k * k, k * k);
  L.setFromTriplets(t.begin(), t.end());
  return L;
}

// n random points of the mesh m, projected by proj (so each carries its face).
std::vector<SurfacePoint> random_points_on(const SurfaceProjector& proj, const SurfaceMesh& m, int n,
                                           unsigned seed) {
  std::vector<SurfacePoint> pts;
  for (const Vec3& x : random_surface_points(m, n, seed)) pts.push_back(proj.project(x));
  return pts;
}

}  // namespace

// Our CG is Eigen's Jacobi-preconditioned ConjugateGradient (Lower|Upper) step for step: the
// same iterations and the same bits, so moving the weight solver onto it changes no result.
TEST(ConjugateGradient, SameBitsAsEigensSolver) {
  const Eigen::SparseMatrix<double> L = grid_laplacian(60, 3);
  for (double tolerance : {1e-2, 1e-6, 1e-10})
    for (int max_iterations : {7, 150, 5000}) {
      const Eigen::VectorXd b = random_vector((int)L.rows(), 11);
      Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper,
                               Eigen::DiagonalPreconditioner<double>>
          eigen;
      eigen.setTolerance(tolerance);
      eigen.setMaxIterations(max_iterations);
      eigen.compute(L);
      const Eigen::VectorXd expected = eigen.solve(b);
      Eigen::VectorXd x;
      const CgStats st = conjugate_gradient(L, b, x, tolerance, max_iterations);
      EXPECT_EQ(st.iterations, (int)eigen.iterations()) << tolerance << " " << max_iterations;
      ASSERT_EQ(x.size(), expected.size());
      EXPECT_EQ(0, std::memcmp(x.data(), expected.data(), sizeof(double) * x.size()))
          << tolerance << " " << max_iterations;
      EXPECT_LE(st.relative_residual, std::max(tolerance, eigen.error() * 1.0000001));
    }
  Eigen::VectorXd x;
  EXPECT_EQ(conjugate_gradient(L, Eigen::VectorXd::Zero(L.rows()), x, 1e-8, 100).iterations, 0);
  EXPECT_EQ(x.size(), L.rows());
  EXPECT_EQ(x.norm(), 0.0);
}

// step_done runs after every kCgReportIterations iterations, and a throw from it (a cancel)
// leaves the solve at once.
TEST(ConjugateGradient, ReportsBetweenBlocksAndStopsOnAThrow) {
  const Eigen::SparseMatrix<double> L = grid_laplacian(80, 5);
  const Eigen::VectorXd b = random_vector((int)L.rows(), 2);
  int calls = 0;
  Eigen::VectorXd x;
  const CgStats st = conjugate_gradient(L, b, x, 1e-12, 100000, [&] { ++calls; });
  ASSERT_GT(st.iterations, 3 * kCgReportIterations);
  EXPECT_EQ(calls, st.iterations / kCgReportIterations);
  calls = 0;
  EXPECT_THROW(conjugate_gradient(L, b, x, 1e-12, 100000,
                                  [&] {
                                    if (++calls == 2) fail(CAPSCATTER_ERROR_CANCELLED, "cancelled");
                                  }),
               Error);
  EXPECT_EQ(calls, 2);
}

// The separation passes report after each pass's search and every kRandomnessReportSamples
// visits; a throw from the report stops them there.
TEST(Randomness, SeparationReportsWithinItsPasses) {
  const SurfaceMesh m = build(grid_square(20));
  SurfaceProjector proj(m);
  const std::vector<SurfacePoint> pts = random_points_on(proj, m, 20000, 3);
  const double spacing = std::sqrt(2.0 * m.total_area / (std::sqrt(3.0) * pts.size()));
  std::vector<double> sigma(pts.size(), 0.3 * spacing), target(pts.size(), 0.75 * spacing);
  int calls = 0;
  std::vector<SurfacePoint> a = pts;
  Rng rng(1);
  const PerturbStats st = separate_close_samples(proj, sigma, target, 2, rng, a, [&] { ++calls; });
  ASSERT_GT(st.flagged, 2 * kRandomnessReportSamples) << "random points: many too close";
  EXPECT_GE(calls, 2 + st.flagged / kRandomnessReportSamples);
  std::vector<SurfacePoint> b = pts;
  Rng again(1);
  calls = 0;
  EXPECT_THROW(separate_close_samples(proj, sigma, target, 2, again, b,
                                      [&] {
                                        if (++calls == 2) fail(CAPSCATTER_ERROR_CANCELLED, "cancelled");
                                      }),
               Error);
  EXPECT_EQ(calls, 2);
}

// perturb_samples reports every kRandomnessReportSamples flagged samples.
TEST(Randomness, PerturbationReportsWithinItsPass) {
  const SurfaceMesh m = build(grid_square(20));
  SurfaceProjector proj(m);
  std::vector<SurfacePoint> pts = random_points_on(proj, m, 20000, 4);
  std::vector<uint8_t> flags(pts.size(), 1);
  std::vector<double> sigma(pts.size(), 1e-3), sep(pts.size(), 1e-4);
  int calls = 0;
  Rng rng(2);
  const PerturbStats st = perturb_samples(proj, flags, sigma, sep, rng, pts, [&] { ++calls; });
  EXPECT_EQ(st.flagged, 20000);
  EXPECT_EQ(calls, 20000 / kRandomnessReportSamples);
}

// A combined round reports between its steps (the assembly, the Newton direction, the Lloyd
// move), also when its CG solves are short.
TEST(CombinedRound, ReportsBetweenItsSteps) {
  const SurfaceMesh m = build(grid_square(10));
  SurfaceProjector proj(m);
  const auto sites = random_surface_points(m, 300, 1);
  std::vector<SurfacePoint> points;
  for (const Vec3& x : sites) points.push_back(proj.project(x));
  RpdOptions o;
  o.want_moment_derivative = true;
  RpdResult r;
  evaluate_rpd(m, sites, {}, o, r);
  const std::vector<double> targets(sites.size(), m.total_mass / sites.size());
  std::vector<double> weights(sites.size(), 0.0);
  int calls = 0;
  combined_round(proj, r, targets, 0.5, 1, nullptr, false, points, weights, {}, [&] { ++calls; });
  EXPECT_GE(calls, 3);
}
