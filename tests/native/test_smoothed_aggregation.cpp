// test_smoothed_aggregation.cpp — the multigrid preconditioner of the weight solver's CG: a
// symmetric positive operator (what CG needs), built the same way every time, and iterations
// that do not grow with the size of the system, on graph Laplacians shaped like the coupling
// Laplacian (a triangulated grid with random couplings, its shift of 1e-12, held rows,
// ungrounded components).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <stdexcept>
#include <vector>

#include "solver/conjugate_gradient.h"
#include "solver/smoothed_aggregation.h"
#include "test_laplacians.h"

using namespace capscatter;
using capscatter_test::random_vector;

namespace {

// The coupling Laplacian of `copies` separate k x k triangulated grids (each quad split along a
// diagonal: valence 6 inside, as a centroidal power diagram's), couplings in [0.2, 5], plus
// `held` isolated rows of the largest diagonal (as weight_solver.cpp assembles held sites) and
// the shift 1e-12 of the largest diagonal on every row.
Eigen::SparseMatrix<double> coupling_laplacian(int k, int copies, int held, unsigned seed) {
  std::mt19937 rng(seed);
  const int n = copies * k * k + held;
  std::vector<Eigen::Triplet<double>> t;
  std::vector<double> diag(n, 0.0);
  for (int c = 0; c < copies; ++c) capscatter_test::add_grid_edges(k, c * k * k, true, 0.2, 5.0, rng, t, diag);
  const double dmax = *std::max_element(diag.begin(), diag.end());
  for (int h = copies * k * k; h < n; ++h) diag[h] = dmax;
  for (int i = 0; i < n; ++i) t.emplace_back(i, i, diag[i] + 1e-12 * dmax);
  Eigen::SparseMatrix<double> L(n, n);
  L.setFromTriplets(t.begin(), t.end());
  return L;
}

// b with its mean over each grid removed (the range of the Laplacian, as CouplingLaplacian
// projects a right-hand side); the held rows keep theirs.
Eigen::VectorXd projected(Eigen::VectorXd b, int k, int copies) {
  for (int c = 0; c < copies; ++c) b.segment(c * k * k, k * k).array() -= b.segment(c * k * k, k * k).mean();
  return b;
}

CgStats multigrid_cg(const Eigen::SparseMatrix<double>& L, const SmoothedAggregation& mg, const Eigen::VectorXd& b,
                     double tolerance, Eigen::VectorXd& x) {
  const Preconditioner cycle = [&mg](const Eigen::VectorXd& r, Eigen::VectorXd& z) { mg.apply(r, z); };
  return conjugate_gradient(L, b, x, tolerance, 10000, cycle, 10);
}

}  // namespace

// CG needs a symmetric positive definite preconditioner: <M r, s> = <r, M s> to rounding, and
// <M r, r> > 0, also on the near-kernel (the constants) and on held rows.
TEST(SmoothedAggregation, IsASymmetricPositiveOperator) {
  const Eigen::SparseMatrix<double> L = coupling_laplacian(60, 2, 25, 3);
  const SmoothedAggregation mg(L);
  ASSERT_GE(mg.levels(), 3);
  for (unsigned s = 0; s < 6; ++s) {
    const Eigen::VectorXd r = random_vector(L.rows(), 10 + s), q = random_vector(L.rows(), 40 + s);
    Eigen::VectorXd mr, mq;
    mg.apply(r, mr);
    mg.apply(q, mq);
    EXPECT_NEAR(mr.dot(q), r.dot(mq), 1e-12 * mr.norm() * q.norm());
    EXPECT_GT(mr.dot(r), 0.0);
  }
  Eigen::VectorXd ones = Eigen::VectorXd::Ones(L.rows()), m1;
  mg.apply(ones, m1);
  EXPECT_GT(m1.dot(ones), 0.0);
}

// The hierarchy is a pure function of the matrix: two builds give the same bits.
TEST(SmoothedAggregation, SameBitsFromTwoBuilds) {
  const Eigen::SparseMatrix<double> L = coupling_laplacian(50, 1, 0, 5);
  const SmoothedAggregation a(L), b(L);
  ASSERT_EQ(a.levels(), b.levels());
  for (int l = 0; l < a.levels(); ++l) EXPECT_EQ(a.rows(l), b.rows(l));
  const Eigen::VectorXd r = random_vector(L.rows(), 1);
  Eigen::VectorXd za, zb;
  a.apply(r, za);
  b.apply(r, zb);
  EXPECT_EQ(0, std::memcmp(za.data(), zb.data(), sizeof(double) * za.size()));
}

// Each level keeps at most 70% of the nodes above it (aggregates of a strong neighbourhood:
// about a seventh on a triangulated grid), down to a small last level.
TEST(SmoothedAggregation, CoarsensDownToASmallLevel) {
  const Eigen::SparseMatrix<double> L = coupling_laplacian(120, 1, 0, 7);
  const SmoothedAggregation mg(L);
  for (int l = 1; l < mg.levels(); ++l) EXPECT_LE(mg.rows(l), 0.7 * mg.rows(l - 1)) << l;
  EXPECT_LE(mg.rows(mg.levels() - 1), 80);
}

// The point of it: Jacobi CG's iterations grow with the grid (like k), the multigrid's stay
// about flat, and both reach the tolerance on the same system. The sizes here run from 1.6K to
// 62.5K unknowns; on two ungrounded grids and held rows as on one grid.
TEST(SmoothedAggregation, IterationsDoNotGrowWithTheSize) {
  for (int copies : {1, 2}) {
    int first = 0;
    for (int k : {40, 100, 250 / copies}) {
      const Eigen::SparseMatrix<double> L = coupling_laplacian(k, copies, copies == 2 ? 10 : 0, 11 + k);
      const Eigen::VectorXd b = projected(random_vector(L.rows(), k), k, copies);
      const SmoothedAggregation mg(L);
      Eigen::VectorXd x, xj;
      const CgStats st = multigrid_cg(L, mg, b, 1e-8, x);
      EXPECT_LE(st.relative_residual, 1e-8);
      EXPECT_LE((L * x - b).norm(), 1.01e-8 * b.norm());
      const CgStats jacobi = conjugate_gradient(L, b, xj, 1e-8, 100000);
      EXPECT_LE(jacobi.relative_residual, 1e-8);
      EXPECT_LT(4 * st.iterations, jacobi.iterations) << "k " << k << " copies " << copies;
      if (first == 0) first = st.iterations;
      EXPECT_LE(st.iterations, first + 12) << "k " << k << " copies " << copies;
      EXPECT_LE(st.iterations, 40) << "k " << k << " copies " << copies;
    }
  }
}

// A matrix without strong couplings (here diagonal: every node isolated) does not coarsen; at
// 1200 rows, too many for the dense solve of a last level, the cycle is one damped Jacobi step
// (omega = 4 / 3 for a diagonal), not a dense eigensolve of the whole matrix.
TEST(SmoothedAggregation, AStalledCoarseningEndsInAJacobiStep) {
  const int n = 1200;
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < n; ++i) t.emplace_back(i, i, 1.0 + i % 7);
  Eigen::SparseMatrix<double> D(n, n);
  D.setFromTriplets(t.begin(), t.end());
  const SmoothedAggregation mg(D);
  EXPECT_EQ(mg.levels(), 1);
  const Eigen::VectorXd r = random_vector(n, 3);
  Eigen::VectorXd z;
  mg.apply(r, z);
  for (int i = 0; i < n; ++i) EXPECT_NEAR(z[i], 4.0 / 3.0 * r[i] / (1.0 + i % 7), 1e-15 * std::abs(r[i])) << i;
}

// The setup reports between its steps (the ordering, then per level), and a throw from the
// report (a cancel) leaves it at once.
TEST(SmoothedAggregation, SetupReportsBetweenItsStepsAndStopsOnAThrow) {
  const Eigen::SparseMatrix<double> L = coupling_laplacian(60, 1, 0, 4);
  int calls = 0;
  const SmoothedAggregation mg(L, [&calls] { ++calls; });
  EXPECT_GE(calls, 1 + 3 * (mg.levels() - 1));
  int before_throw = 0;
  EXPECT_THROW(SmoothedAggregation(L, [&before_throw] {
                 if (++before_throw == 2) throw std::runtime_error("cancelled");
               }),
               std::runtime_error);
  EXPECT_EQ(before_throw, 2);
}
