// conjugate_gradient.cpp — see conjugate_gradient.h.
#include "solver/conjugate_gradient.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace capscatter {

CgStats conjugate_gradient(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b, Eigen::VectorXd& x,
                           double tolerance, int max_iterations, const std::function<void()>& step_done) {
  const Eigen::Index n = A.cols();
  Eigen::VectorXd inverse_diagonal(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double d = A.coeff(i, i);
    inverse_diagonal[i] = d == 0 ? 1.0 : 1.0 / d;
  }
  const Preconditioner jacobi = [&inverse_diagonal](const Eigen::VectorXd& r, Eigen::VectorXd& z) {
    z = inverse_diagonal.cwiseProduct(r);
  };
  return conjugate_gradient(A, b, x, tolerance, max_iterations, jacobi, kCgReportIterations, step_done);
}

CgStats conjugate_gradient(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b, Eigen::VectorXd& x,
                           double tolerance, int max_iterations, const Preconditioner& precondition,
                           int report_iterations, const std::function<void()>& step_done) {
  const Eigen::Index n = A.cols();
  CgStats stats;
  x.setZero(n);
  const double b2 = b.squaredNorm();
  if (b2 == 0) return stats;
  // The product row by row (A is symmetric, so A^T p = A p): the same sums as Eigen's solver.
  const auto At = A.transpose();
  const double threshold = std::max(tolerance * tolerance * b2, std::numeric_limits<double>::min());
  Eigen::VectorXd r = b;  // b - A x at x = 0
  double r2 = r.squaredNorm();
  if (r2 >= threshold) {
    Eigen::VectorXd p(n), z(n), Ap(n);
    precondition(r, p);
    double rz = r.dot(p);
    int i = 0;
    while (i < max_iterations) {
      Ap.noalias() = At * p;
      const double alpha = rz / p.dot(Ap);
      x += alpha * p;
      r -= alpha * Ap;
      r2 = r.squaredNorm();
      if (r2 < threshold) break;
      precondition(r, z);
      const double rz_old = rz;
      rz = r.dot(z);
      p = z + (rz / rz_old) * p;
      ++i;
      if (step_done && i % report_iterations == 0) step_done();
    }
    stats.iterations = i;
  }
  stats.relative_residual = std::sqrt(r2 / b2);
  return stats;
}

}  // namespace capscatter
