// smoothed_aggregation.cpp — see smoothed_aggregation.h.
#include "solver/smoothed_aggregation.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

namespace capscatter {

namespace {

using RowMatrix = Eigen::SparseMatrix<double, Eigen::RowMajor>;

constexpr double kStrength = 0.08;        // strong coupling: |a_ij| >= kStrength sqrt(a_ii a_jj) on level 0...
constexpr double kStrengthDecay = 0.5;    // ...times this per level (coarse stencils are wider and weaker)
constexpr Eigen::Index kCoarsest = 80;    // a level this small is solved directly
constexpr Eigen::Index kMaxDirect = 300;  // ...and a stalled coarsening too, up to this size (the
                                          // dense eigensolver's time grows as the cube)
constexpr double kMinReduction = 0.7;     // stop when aggregation keeps more than this share of the nodes
constexpr int kMaxLevels = 16;
constexpr int32_t kUnassigned = -1, kIsolated = -2;

// Gershgorin bound of the spectral radius of D^-1 A: max_i sum_j |a_ij| / a_ii.
double jacobi_radius_bound(const RowMatrix& A) {
  double bound = 0;
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    double diag = 0, sum = 0;
    for (RowMatrix::InnerIterator it(A, i); it; ++it) {
      sum += std::abs(it.value());
      if (it.col() == i) diag = it.value();
    }
    if (diag > 0) bound = std::max(bound, sum / diag);
  }
  return bound > 0 ? bound : 1.0;
}

// Inputs: A [n x n] as the header requires; theta: the strength threshold.
// Outputs: agg [n], the aggregate of each node (0..count-1) or kIsolated for a node without
//          strong neighbours (left to the smoother); returns count. Vaněk et al.'s three
//          passes, each in index order: roots whose strong neighbourhood is still free take it
//          whole; the other nodes join the root aggregate they are most strongly coupled to;
//          any node left over starts an aggregate with its free strong neighbours.
int32_t aggregate(const RowMatrix& A, double theta, std::vector<int32_t>& agg) {
  const Eigen::Index n = A.rows();
  const Eigen::VectorXd diag = A.diagonal();
  std::vector<Eigen::Index> offset(n + 1, 0);
  std::vector<int32_t> strong;
  std::vector<double> coupling;
  for (Eigen::Index i = 0; i < n; ++i) {
    for (RowMatrix::InnerIterator it(A, i); it; ++it) {
      const Eigen::Index j = it.col();
      if (j == i || !(diag[i] > 0 && diag[j] > 0)) continue;
      if (std::abs(it.value()) >= theta * std::sqrt(diag[i] * diag[j])) {
        strong.push_back(static_cast<int32_t>(j));
        coupling.push_back(std::abs(it.value()));
      }
    }
    offset[i + 1] = static_cast<Eigen::Index>(strong.size());
  }
  agg.assign(n, kUnassigned);
  for (Eigen::Index i = 0; i < n; ++i)
    if (offset[i] == offset[i + 1]) agg[i] = kIsolated;
  int32_t count = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (agg[i] != kUnassigned) continue;
    bool free = true;
    for (Eigen::Index s = offset[i]; s < offset[i + 1] && free; ++s) free = agg[strong[s]] == kUnassigned;
    if (!free) continue;
    agg[i] = count;
    for (Eigen::Index s = offset[i]; s < offset[i + 1]; ++s) agg[strong[s]] = count;
    ++count;
  }
  const std::vector<int32_t> roots = agg;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (agg[i] != kUnassigned) continue;
    double best = 0;
    for (Eigen::Index s = offset[i]; s < offset[i + 1]; ++s)
      if (roots[strong[s]] >= 0 && coupling[s] > best) {
        best = coupling[s];
        agg[i] = roots[strong[s]];
      }
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    if (agg[i] != kUnassigned) continue;
    agg[i] = count;
    for (Eigen::Index s = offset[i]; s < offset[i + 1]; ++s)
      if (agg[strong[s]] == kUnassigned) agg[strong[s]] = count;
    ++count;
  }
  return count;
}

// Gustavson's row-by-row product: entries of row i of the result accumulate in a dense row
// (`row`, `seen`, sized to the result's columns) in the order of the inputs' entries, so the
// result is a pure function of the inputs; each row's columns are sorted.
template <class RowEntries>
RowMatrix accumulate_rows(Eigen::Index rows, Eigen::Index cols, const RowEntries& row_entries) {
  std::vector<double> row(cols, 0.0);
  std::vector<uint8_t> seen(cols, 0);
  std::vector<int> touched, outer(rows + 1, 0), inner;
  std::vector<double> values;
  for (Eigen::Index i = 0; i < rows; ++i) {
    touched.clear();
    row_entries(i, [&](int j, double v) {
      if (!seen[j]) {
        seen[j] = 1;
        touched.push_back(j);
      }
      row[j] += v;
    });
    std::sort(touched.begin(), touched.end());
    for (int j : touched) {
      inner.push_back(j);
      values.push_back(row[j]);
      row[j] = 0;
      seen[j] = 0;
    }
    outer[i + 1] = static_cast<int>(inner.size());
  }
  const Eigen::Map<const RowMatrix> view(rows, cols, static_cast<Eigen::Index>(inner.size()), outer.data(),
                                         inner.data(), values.data());
  return RowMatrix(view);
}

// C = A B (row-major), by accumulate_rows.
RowMatrix multiply(const RowMatrix& A, const RowMatrix& B) {
  return accumulate_rows(A.rows(), B.cols(), [&](Eigen::Index i, const auto& add) {
    for (RowMatrix::InnerIterator a(A, i); a; ++a)
      for (RowMatrix::InnerIterator b(B, a.col()); b; ++b) add(static_cast<int>(b.col()), a.value() * b.value());
  });
}

// A breadth-first order of the graph of A (its off-diagonal entries), from the first node not
// yet reached each time: order[k] is the k-th node. Neighbours lie close together in it, so the
// aggregates (built in index order) are compact and the products and cycles read nearby memory
// whatever order the caller's rows come in.
std::vector<int> breadth_first_order(const RowMatrix& A) {
  const Eigen::Index n = A.rows();
  std::vector<int> order;
  order.reserve(n);
  std::vector<uint8_t> reached(n, 0);
  for (Eigen::Index start = 0; start < n; ++start) {
    if (reached[start]) continue;
    reached[start] = 1;
    order.push_back(static_cast<int>(start));
    for (size_t head = order.size() - 1; head < order.size(); ++head)
      for (RowMatrix::InnerIterator it(A, order[head]); it; ++it)
        if (!reached[it.col()]) {
          reached[it.col()] = 1;
          order.push_back(static_cast<int>(it.col()));
        }
  }
  return order;
}

// Row and column k of the result are row and column order[k] of A.
RowMatrix permuted(const RowMatrix& A, const std::vector<int>& order) {
  const Eigen::Index n = A.rows();
  std::vector<int> position(n), outer(n + 1, 0), inner;
  std::vector<double> values;
  inner.reserve(A.nonZeros());
  values.reserve(A.nonZeros());
  for (Eigen::Index k = 0; k < n; ++k) position[order[k]] = static_cast<int>(k);
  std::vector<std::pair<int, double>> row;
  for (Eigen::Index k = 0; k < n; ++k) {
    row.clear();
    for (RowMatrix::InnerIterator it(A, order[k]); it; ++it) row.emplace_back(position[it.col()], it.value());
    std::sort(row.begin(), row.end());
    for (const auto& [j, v] : row) {
      inner.push_back(j);
      values.push_back(v);
    }
    outer[k + 1] = static_cast<int>(inner.size());
  }
  const Eigen::Map<const RowMatrix> view(n, n, static_cast<Eigen::Index>(inner.size()), outer.data(), inner.data(),
                                         values.data());
  return RowMatrix(view);
}

// The smoothed prolongator (I - D^-1 omega A) P_tent [n x count], P_tent the indicator of the
// aggregates; smoother = omega / A_ii.
RowMatrix smoothed_prolongator(const RowMatrix& A, const std::vector<int32_t>& agg, int32_t count,
                               const Eigen::VectorXd& smoother) {
  return accumulate_rows(A.rows(), count, [&](Eigen::Index i, const auto& add) {
    if (agg[i] >= 0) add(agg[i], 1.0);
    for (RowMatrix::InnerIterator a(A, i); a; ++a)
      if (agg[a.col()] >= 0) add(agg[a.col()], -smoother[i] * a.value());
  });
}

// Moore-Penrose inverse of the symmetric A, eigenvalues below 1e-10 of the largest taken as 0
// (the constants of an ungrounded component, whose only diagonal is the Laplacian's shift).
Eigen::MatrixXd pseudo_inverse(const RowMatrix& A) {
  const Eigen::MatrixXd dense = Eigen::MatrixXd(A);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(dense);
  const Eigen::VectorXd& lambda = eig.eigenvalues();
  const double cutoff = 1e-10 * lambda.cwiseAbs().maxCoeff();
  Eigen::VectorXd inverse(lambda.size());
  for (Eigen::Index k = 0; k < lambda.size(); ++k) inverse[k] = lambda[k] > cutoff ? 1.0 / lambda[k] : 0.0;
  return eig.eigenvectors() * inverse.asDiagonal() * eig.eigenvectors().transpose();
}

}  // namespace

SmoothedAggregation::SmoothedAggregation(const Eigen::SparseMatrix<double>& A, const std::function<void()>& step_done) {
  const auto report = [&step_done] {
    if (step_done) step_done();
  };
  // A is symmetric: its column-major arrays are those of its row-major storage.
  Eigen::SparseMatrix<double> compressed = A;
  compressed.makeCompressed();
  const Eigen::Map<const RowMatrix> rows(compressed.rows(), compressed.cols(), compressed.nonZeros(),
                                         compressed.outerIndexPtr(), compressed.innerIndexPtr(),
                                         compressed.valuePtr());
  const RowMatrix input(rows);
  order_ = breadth_first_order(input);
  levels_.push_back(Level{permuted(input, order_), {}, {}, {}});
  report();
  double theta = kStrength;
  for (;;) {
    Level& level = levels_.back();
    const Eigen::Index n = level.A.rows();
    // Damped Jacobi with omega = 4 / (3 rho), rho >= the radius of D^-1 A: every mode of the
    // upper half of the spectrum is damped by at least 3 (Vaněk et al.'s choice for the
    // prolongator's smoothing too).
    const double omega = 4.0 / (3.0 * jacobi_radius_bound(level.A));
    level.smoother.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const double d = level.A.coeff(i, i);
      level.smoother[i] = d > 0 ? omega / d : 0.0;
    }
    if (n <= kCoarsest || levels() >= kMaxLevels) break;
    std::vector<int32_t> agg;
    const int32_t count = aggregate(level.A, theta, agg);
    report();
    if (count == 0 || count > kMinReduction * n) break;
    level.P = smoothed_prolongator(level.A, agg, count, level.smoother);
    level.R = level.P.transpose();
    report();
    RowMatrix coarse = multiply(level.R, multiply(level.A, level.P));
    const RowMatrix coarse_t = coarse.transpose();
    coarse = 0.5 * (coarse + coarse_t);  // symmetric to the last bit, as CG's preconditioner must be
    levels_.push_back(Level{std::move(coarse), {}, {}, {}});
    report();
    theta *= kStrengthDecay;
  }
  if (levels_.back().A.rows() <= kMaxDirect) coarsest_inverse_ = pseudo_inverse(levels_.back().A);
}

void SmoothedAggregation::apply(const Eigen::VectorXd& r, Eigen::VectorXd& z) const {
  const Eigen::Index n = r.size();
  Eigen::VectorXd b(n), x;
  for (Eigen::Index k = 0; k < n; ++k) b[k] = r[order_[k]];
  cycle(0, b, x);
  z.resize(n);
  for (Eigen::Index k = 0; k < n; ++k) z[order_[k]] = x[k];
}

void SmoothedAggregation::cycle(size_t l, const Eigen::VectorXd& b, Eigen::VectorXd& x) const {
  const Level& level = levels_[l];
  if (l + 1 == levels_.size()) {
    // The last level: solved directly, or (a coarsening that stalled above kMaxDirect) one
    // Jacobi step, still a symmetric positive operator.
    if (coarsest_inverse_.size() > 0) x.noalias() = coarsest_inverse_ * b;
    else x = level.smoother.cwiseProduct(b);
    return;
  }
  x = level.smoother.cwiseProduct(b);  // pre-smoothing, from x = 0
  Eigen::VectorXd residual = b;
  residual.noalias() -= level.A * x;
  Eigen::VectorXd coarse_b(level.R.rows()), coarse_x;
  coarse_b.noalias() = level.R * residual;
  cycle(l + 1, coarse_b, coarse_x);
  x.noalias() += level.P * coarse_x;
  residual = b;  // post-smoothing: the same Jacobi step, so the cycle is symmetric
  residual.noalias() -= level.A * x;
  x += level.smoother.cwiseProduct(residual);
}

}  // namespace capscatter
