// smoothed_aggregation.h — an algebraic multigrid V-cycle, the preconditioner of the conjugate
// gradients on the coupling Laplacian (smoothed aggregation: Vaněk, Mandel and Brezina,
// "Algebraic multigrid by smoothed aggregation for second and fourth order elliptic problems",
// Computing 56, 1996).
//
// Reason: Jacobi-preconditioned CG needs O(sqrt n) iterations on the smooth modes of a graph
// Laplacian (the weight change that carries mass across the whole surface); a multigrid cycle
// damps every mode by about the same factor, so the iterations no longer grow with n.
//
// The hierarchy: the input's rows are renumbered breadth first, nodes are grouped into
// aggregates of strongly coupled neighbours (in index order, so it is a pure function of the
// matrix), the piecewise-constant prolongator of the aggregates (the constants span the
// Laplacian's near-kernel) is smoothed by one damped Jacobi step, and the coarse matrix is the
// Galerkin product P^T A P, down to a coarsest level solved by a dense pseudo-inverse (which
// also serves the singular blocks of ungrounded components).
// The cycle smooths by damped Jacobi, the same number of steps before and after, so it is a
// symmetric positive definite operator (the smoother alone contracts every mode), as CG's
// preconditioner must be.
#pragma once

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <functional>
#include <vector>

namespace capscatter {

class SmoothedAggregation {
 public:
  // Inputs: A [n x n] symmetric, both triangles stored, positive diagonal where a row has
  //         entries (the coupling Laplacian as weight_solver.cpp assembles it); step_done
  //         (optional): called between the steps of the setup (the ordering, then each level's
  //         aggregation, prolongator and coarse product), so that a long setup still reports;
  //         it may throw (a cancel).
  // Outputs: the hierarchy; levels() of them, the last one solved directly.
  explicit SmoothedAggregation(const Eigen::SparseMatrix<double>& A, const std::function<void()>& step_done = {});

  // z [n] = M^-1 r [n]: one V-cycle from z = 0.
  void apply(const Eigen::VectorXd& r, Eigen::VectorXd& z) const;

  int levels() const { return static_cast<int>(levels_.size()); }
  // Rows of level l (0: the input's, renumbered).
  Eigen::Index rows(int level) const { return levels_[level].A.rows(); }
  // Stored entries of level l's matrix and of its prolongator (0 on the last level).
  Eigen::Index nonzeros(int level) const { return levels_[level].A.nonZeros(); }
  Eigen::Index prolongator_nonzeros(int level) const { return levels_[level].P.nonZeros(); }

 private:
  using RowMatrix = Eigen::SparseMatrix<double, Eigen::RowMajor>;
  struct Level {
    RowMatrix A;              // this level's matrix
    RowMatrix P, R;           // prolongation to this level from the next, and R = P^T (not on the last)
    Eigen::VectorXd smoother;  // omega / A_ii (0 where A_ii = 0)
  };
  void cycle(size_t level, const Eigen::VectorXd& b, Eigen::VectorXd& x) const;

  std::vector<int> order_;  // level 0's rows are those of the input in this order (breadth first)
  std::vector<Level> levels_;
  Eigen::MatrixXd coarsest_inverse_;  // pseudo-inverse of the last level's matrix
};

}  // namespace capscatter
