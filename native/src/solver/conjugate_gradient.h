// conjugate_gradient.h — preconditioned conjugate gradients on a symmetric sparse matrix, with a
// report between fixed blocks of iterations.
//
// The iteration is the textbook one (Hestenes-Stiefel with a preconditioner; Saad, "Iterative
// Methods for Sparse Linear Systems", Algorithm 9.1). With the diagonal preconditioner it is in
// the order of operations of Eigen's ConjugateGradient with Lower|Upper, so it gives the same
// bits. It exists because a solve to a tight tolerance at 100K unknowns runs many iterations:
// the caller's progress report (which may cancel) must be able to run inside it.
#pragma once

#include <Eigen/Sparse>
#include <functional>

namespace capscatter {

// Iterations between two calls of `step_done` inside a solve.
constexpr int kCgReportIterations = 64;

struct CgStats {
  int iterations = 0;
  double relative_residual = 0;  // |b - A x| / |b| at return
};

// Inputs: A [n x n] symmetric (both triangles stored) with a positive diagonal where it is not
//         zero; b [n]; tolerance: stop at |b - A x| <= tolerance |b|; max_iterations >= 0;
//         step_done (optional): called after every kCgReportIterations iterations, may throw.
// Outputs: x [n] from x = 0 (x = 0 when b = 0). The preconditioner is 1 / A_ii (1 where A_ii = 0).
CgStats conjugate_gradient(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b, Eigen::VectorXd& x,
                           double tolerance, int max_iterations, const std::function<void()>& step_done = {});

// z = M^-1 r for a symmetric positive definite M.
using Preconditioner = std::function<void(const Eigen::VectorXd& r, Eigen::VectorXd& z)>;

// As above with the preconditioner `precondition`, and step_done called after every
// `report_iterations` (>= 1) iterations.
CgStats conjugate_gradient(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b, Eigen::VectorXd& x,
                           double tolerance, int max_iterations, const Preconditioner& precondition,
                           int report_iterations, const std::function<void()>& step_done = {});

}  // namespace capscatter
