// test_laplacians.h — graph Laplacians and right-hand sides built in code for the linear-solver
// tests.
#pragma once

#include <Eigen/Sparse>
#include <random>
#include <vector>

namespace capscatter_test {

// The edges of a k x k grid graph on nodes first .. first + k^2 - 1 (row by row), to its right
// and lower neighbours and, when `triangulated`, to the lower right one too (valence 6 inside,
// as a centroidal power diagram's): couplings c uniform in [lo, hi] drawn in that order, -c
// added to the triplets `t` at (a, b) and (b, a), c to diag[a] and diag[b].
inline void add_grid_edges(int k, int first, bool triangulated, double lo, double hi, std::mt19937& rng,
                           std::vector<Eigen::Triplet<double>>& t, std::vector<double>& diag) {
  std::uniform_real_distribution<double> u(lo, hi);
  auto edge = [&](int a, int b) {
    const double c = u(rng);
    t.emplace_back(a, b, -c);
    t.emplace_back(b, a, -c);
    diag[a] += c;
    diag[b] += c;
  };
  for (int j = 0; j < k; ++j)
    for (int i = 0; i < k; ++i) {
      const int v = first + j * k + i;
      if (i + 1 < k) edge(v, v + 1);
      if (j + 1 < k) edge(v, v + k);
      if (triangulated && i + 1 < k && j + 1 < k) edge(v, v + k + 1);
    }
}

// n standard normal values from the seed (a right-hand side or a vector to apply an operator to).
inline Eigen::VectorXd random_vector(Eigen::Index n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  Eigen::VectorXd b(n);
  for (Eigen::Index i = 0; i < n; ++i) b[i] = g(rng);
  return b;
}

}  // namespace capscatter_test
