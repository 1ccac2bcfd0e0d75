// test_rpd.cpp — the mathematics of the restricted power diagram.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstring>
#include <random>

#include "base/error.h"
#include "base/parallel.h"
#include "diagram/power_triangulation.h"
#include "diagram/restricted_power_diagram.h"
#include "test_meshes.h"

using namespace capscatter;
using namespace capscatter_test;

namespace {

// Independent 2D reference: the power cell of site i in the unit square, by clipping the square
// with the half-planes of ALL other sites, area and centroid by the shoelace formula.
struct Cell2D {
  double area = 0, cx = 0, cy = 0;
};
Cell2D power_cell_in_square(const std::vector<Vec3>& x, const std::vector<double>& w, size_t i) {
  std::vector<std::pair<double, double>> poly = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  for (size_t j = 0; j < x.size(); ++j) {
    if (j == i) continue;
    // |p-xi|^2 - wi <= |p-xj|^2 - wj  <=>  a.p <= b
    const double ax = 2 * (x[j].x - x[i].x), ay = 2 * (x[j].y - x[i].y);
    const double b = (x[j].x * x[j].x + x[j].y * x[j].y - w[j]) - (x[i].x * x[i].x + x[i].y * x[i].y - w[i]);
    std::vector<std::pair<double, double>> out;
    for (size_t k = 0; k < poly.size(); ++k) {
      const auto P = poly[k], Q = poly[(k + 1) % poly.size()];
      const double fp = ax * P.first + ay * P.second - b, fq = ax * Q.first + ay * Q.second - b;
      if (fp <= 0) out.push_back(P);
      if ((fp < 0) != (fq < 0) && fp != 0 && fq != 0) {
        const double s = fp / (fp - fq);
        out.push_back({P.first + s * (Q.first - P.first), P.second + s * (Q.second - P.second)});
      }
    }
    poly = out;
    if (poly.size() < 3) return {};
  }
  Cell2D c;
  for (size_t k = 0; k < poly.size(); ++k) {
    const auto P = poly[k], Q = poly[(k + 1) % poly.size()];
    const double cr = P.first * Q.second - Q.first * P.second;
    c.area += 0.5 * cr;
    c.cx += (P.first + Q.first) * cr / 6;
    c.cy += (P.second + Q.second) * cr / 6;
  }
  c.cx /= c.area;
  c.cy /= c.area;
  return c;
}

std::vector<Vec3> random_square_sites(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.02, 0.98);
  std::vector<Vec3> x;
  for (int i = 0; i < n; ++i) x.emplace_back(U(rng), U(rng), 0.0);
  return x;
}

RpdResult rpd(const SurfaceMesh& m, const std::vector<Vec3>& x, const std::vector<double>& w,
              bool energy = false, int threads = 0) {
  RpdOptions o;
  o.threads = threads;
  o.want_energy = energy;
  RpdResult r;
  evaluate_rpd(m, x, w, o, r);
  return r;
}

template <class Vector>
double sum(const Vector& v) {
  double s = 0;
  for (double a : v) s += a;
  return s;
}

}  // namespace

TEST(Rpd, FourQuadrantsAreExact) {
  const SurfaceMesh m = build(grid_square(1));
  const std::vector<Vec3> x = {{0.25, 0.25, 0}, {0.75, 0.25, 0}, {0.25, 0.75, 0}, {0.75, 0.75, 0}};
  const RpdResult r = rpd(m, x, {});
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(r.mass[i], 0.25, 1e-15);
    const Vec3 b = r.centroid(i, x[i]);
    EXPECT_NEAR(b.x, x[i].x, 1e-15);
    EXPECT_NEAR(b.y, x[i].y, 1e-15);
    EXPECT_EQ(r.valence[i], 2);  // the diagonal cell touches at the centre point only
  }
}

TEST(Rpd, PlanarSquareMatches2DPowerDiagram) {
  const SurfaceMesh m = build(grid_square(7));  // triangle edges cut through the cells
  for (int weighted = 0; weighted < 2; ++weighted) {
    const std::vector<Vec3> x = random_square_sites(60, 7 + weighted);
    std::vector<double> w(x.size(), 0.0);
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> U(0, 0.004);
    if (weighted)
      for (double& wi : w) wi = U(rng);
    const RpdResult r = rpd(m, x, w);
    for (size_t i = 0; i < x.size(); ++i) {
      const Cell2D ref = power_cell_in_square(x, w, i);
      EXPECT_NEAR(r.mass[i], ref.area, 1e-14) << "site " << i;
      if (ref.area > 0) {
        const Vec3 b = r.centroid(int32_t(i), x[i]);
        EXPECT_NEAR(b.x, ref.cx, 1e-12);
        EXPECT_NEAR(b.y, ref.cy, 1e-12);
      }
    }
    EXPECT_NEAR(sum(r.mass), 1.0, 1e-13);
  }
}

TEST(Rpd, CollinearSitesMatch2DPowerDiagram) {
  // All sites on one line: CGAL's triangulation has dimension 1; cells are slabs.
  const SurfaceMesh m = build(grid_square(5));
  std::vector<Vec3> x;
  std::vector<double> w;
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> U(0.05, 0.95), W(-0.002, 0.002);
  for (int i = 0; i < 40; ++i) {
    const double t = U(rng);
    x.emplace_back(t, 0.2 + 0.5 * t, 0.0);
    w.push_back(W(rng));
  }
  const RpdResult r = rpd(m, x, w);
  int nonempty = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double ref = power_cell_in_square(x, w, i).area;
    // Thin slabs (width ~1% of their length) lose about two digits in either evaluation.
    EXPECT_NEAR(r.mass[i], ref, 1e-11 * ref) << "site " << i;
    nonempty += ref > 0;
  }
  EXPECT_GT(nonempty, 20);
  EXPECT_NEAR(sum(r.mass), 1.0, 1e-13);
  const RpdResult one = rpd(m, {{0.3, 0.3, 0.0}}, {});  // dimension 0
  EXPECT_NEAR(one.mass[0], 1.0, 1e-14);
}

TEST(Rpd, TotalMassWithDensityOnSphere) {
  const Arrays a = icosphere(3);
  std::vector<double> rho(a.nv());
  for (int v = 0; v < a.nv(); ++v) rho[v] = 0.2 + a.V[3 * v] * a.V[3 * v] + std::max(0.0, a.V[3 * v + 2]);
  const SurfaceMesh m = build(a, &rho);
  const auto x = random_surface_points(m, 500, 11);
  const std::vector<double> w = random_weights(x.size(), 0.01, 5);
  const RpdResult r = rpd(m, x, w);
  EXPECT_NEAR(sum(r.mass) / m.total_mass, 1.0, 1e-12);
  // First moments partition too: sum of moments = integral of rho * p over the whole surface.
  Vec3 total;
  for (const Vec3& q : r.moment) total += q;
  Vec3 expect;
  for (size_t f = 0; f < m.faces.size(); ++f) {
    const auto& t = m.faces[f];
    const double A = m.face_area[f];
    const double r0 = m.density[t[0]], r1 = m.density[t[1]], r2 = m.density[t[2]];
    expect += (A / 12) * ((2 * r0 + r1 + r2) * m.vertices[t[0]] + (r0 + 2 * r1 + r2) * m.vertices[t[1]] +
                          (r0 + r1 + 2 * r2) * m.vertices[t[2]]);
  }
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(total[k], expect[k], 1e-12);
}

namespace {

// The finite-difference cases: 200 random weighted sites on an icosphere with a linear density.
struct DerivativeCase {
  SurfaceMesh m;
  std::vector<Vec3> x;
  std::vector<double> w;
};
DerivativeCase derivative_case() {
  const Arrays a = icosphere(3);
  std::vector<double> rho(a.nv());
  for (int v = 0; v < a.nv(); ++v) rho[v] = 1.0 + 0.5 * a.V[3 * v + 1];
  DerivativeCase c{build(a, &rho), {}, {}};
  c.x = random_surface_points(c.m, 200, 21);
  c.w = random_weights(c.x.size(), 0.005, 9);
  return c;
}

}  // namespace

// Appendix B, Theorem 6: d m_i / d w_j = -c_ij, d m_i / d w_i = sum_j c_ij; and the moment moves
// with the mass: d moment_i / d w_j = -g_ij, d moment_i / d w_i = sum_j g_ij.
TEST(Rpd, HessianMatchesFiniteDifferences) {
  const DerivativeCase c = derivative_case();
  const SurfaceMesh& m = c.m;
  const std::vector<Vec3>& x = c.x;
  const std::vector<double>& w = c.w;
  RpdOptions o;
  o.want_moment_derivative = true;
  RpdResult r;
  evaluate_rpd(m, x, w, o, r);
  ASSERT_EQ(r.coupling_moment.size(), r.adj_index.size());
  EXPECT_TRUE(rpd(m, x, w).coupling_moment.empty());  // only when asked
  const double h = 1e-7;
  int checked = 0;
  for (int j : {0, 17, 63, 150}) {
    std::vector<double> wp = w, wm = w;
    wp[j] += h;
    wm[j] -= h;
    const RpdResult rp = rpd(m, x, wp), rm = rpd(m, x, wm);
    double diag = 0, moment_scale = 0;
    Vec3 moment_diag;
    for (int32_t s = r.adj_offset[j]; s < r.adj_offset[j + 1]; ++s) {
      diag += r.coupling[s];
      moment_diag += r.coupling_moment[s];
      moment_scale += norm(r.coupling_moment[s]);
    }
    const double fd_jj = (rp.mass[j] - rm.mass[j]) / (2 * h);
    EXPECT_NEAR(fd_jj, diag, 1e-5 * std::abs(diag)) << "diagonal " << j;
    const Vec3 fd_moment_jj = (1 / (2 * h)) * (rp.moment[j] - rm.moment[j]);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(fd_moment_jj[k], moment_diag[k], 1e-5 * moment_scale) << "diagonal " << j;
    for (int32_t s = r.adj_offset[j]; s < r.adj_offset[j + 1]; ++s) {
      const int32_t i = r.adj_index[s];
      const double fd_ij = (rp.mass[i] - rm.mass[i]) / (2 * h);
      EXPECT_NEAR(fd_ij, -r.coupling[s], 1e-5 * diag + 1e-9) << "pair " << i << "," << j;
      const Vec3 fd_moment_ij = (1 / (2 * h)) * (rp.moment[i] - rm.moment[i]);
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(fd_moment_ij[k], -r.coupling_moment[s][k], 1e-5 * moment_scale + 1e-9) << "pair " << i << "," << j;
      if (r.coupling[s] > 0) ++checked;
    }
  }
  EXPECT_GT(checked, 12);
}

// Theorem 5: for fixed weights, dF/dx_i = 2 m_i (x_i - b_i), F = E - sum_i w_i (m_i - t_i).
TEST(Rpd, PositionGradientMatchesFiniteDifferences) {
  const Arrays a = icosphere(3);
  std::vector<double> rho(a.nv());
  for (int v = 0; v < a.nv(); ++v) rho[v] = 1.0 + 0.5 * a.V[3 * v];
  const SurfaceMesh m = build(a, &rho);
  const auto x = random_surface_points(m, 150, 31);
  const std::vector<double> w = random_weights(x.size(), 0.005, 13);
  const double target = m.total_mass / x.size();
  auto F = [&](const std::vector<Vec3>& xs) {
    const RpdResult r = rpd(m, xs, w, true);
    double f = 0;
    for (size_t i = 0; i < xs.size(); ++i) f += r.energy[i] - w[i] * (r.mass[i] - target);
    return f;
  };
  const RpdResult r = rpd(m, x, w, true);
  const double h = 1e-6;
  for (int i : {0, 40, 99}) {
    const Vec3 b = r.centroid(i, x[i]);
    for (int k = 0; k < 3; ++k) {
      std::vector<Vec3> xp = x, xm = x;
      xp[i][k] += h;
      xm[i][k] -= h;
      const double fd = (F(xp) - F(xm)) / (2 * h);
      const double analytic = 2 * r.mass[i] * (x[i][k] - b[k]);
      EXPECT_NEAR(fd, analytic, 1e-6 * r.mass[i]) << "site " << i << " axis " << k;
    }
  }
}

TEST(Rpd, EnergyIsExactForCubicIntegrand) {
  // One site at the origin, density linear in x on the unit square: integral of
  // (1 + x)(x^2 + y^2) over [0,1]^2 = (1/3 + 1/4) + (1/3 + 1/2 * 1/3) = 7/12 + 1/2.
  const Arrays a = grid_square(3);
  std::vector<double> rho(a.nv());
  for (int v = 0; v < a.nv(); ++v) rho[v] = 1.0 + a.V[3 * v];
  const SurfaceMesh m = build(a, &rho);
  const RpdResult r = rpd(m, {{0, 0, 0}}, {}, true);
  EXPECT_NEAR(r.energy[0], 7.0 / 12.0 + 0.5, 1e-14);
  EXPECT_NEAR(r.mass[0], 1.5, 1e-14);
}

TEST(Rpd, HiddenAndFarSitesAreEmpty) {
  const SurfaceMesh m = build(grid_square(4));
  std::vector<Vec3> x = {{0.3, 0.5, 0}, {0.7, 0.5, 0}, {0.5, 0.5, 0.01}, {10, 10, 10}, {0.2, 0.2, 0}};
  std::vector<double> w = {0.5, 0.5, -5.0, 0.0, -3.0};
  const RpdResult r = rpd(m, x, w);
  EXPECT_EQ(r.mass[2], 0.0);  // hidden by its heavy neighbours
  EXPECT_EQ(r.mass[3], 0.0);  // far away, its cell misses the surface
  EXPECT_EQ(r.mass[4], 0.0);
  EXPECT_EQ(r.valence[2], 0);
  EXPECT_NEAR(r.mass[0] + r.mass[1], 1.0, 1e-14);
  EXPECT_NEAR(r.mass[0], 0.5, 1e-14);
}

TEST(Rpd, SitesOffTheSurfaceAndDuplicates) {
  const SurfaceMesh m = build(grid_square(5));
  // Lifting every site by the same height changes nothing (power cells are prisms over the plane).
  auto x = random_square_sites(30, 4);
  const RpdResult flat = rpd(m, x, {});
  for (Vec3& p : x) p.z = 0.3;
  const RpdResult lifted = rpd(m, x, {});
  for (size_t i = 0; i < x.size(); ++i) EXPECT_NEAR(flat.mass[i], lifted.mass[i], 1e-14);
  // A duplicate site: one copy gets the cell, the other is empty, the total is kept.
  x.push_back(x[0]);
  const RpdResult dup = rpd(m, x, {});
  EXPECT_EQ(std::min(dup.mass[0], dup.mass.back()), 0.0);
  EXPECT_NEAR(sum(dup.mass), 1.0, 1e-13);
}

TEST(Rpd, DegenerateNonManifoldAndSeveralComponents) {
  Arrays a = grid_square(3);
  // A second component (shifted copy), a zero-area triangle and a fin on a non-manifold edge.
  const int32_t nv = a.nv();
  for (int v = 0; v < nv; ++v) a.V.insert(a.V.end(), {a.V[3 * v] + 3, a.V[3 * v + 1], 0});
  const int32_t nt = a.nt();
  for (int f = 0; f < nt; ++f)
    a.F.insert(a.F.end(), {a.F[3 * f] + nv, a.F[3 * f + 1] + nv, a.F[3 * f + 2] + nv});
  a.F.insert(a.F.end(), {0, 1, 2});  // degenerate: three collinear vertices of the grid's edge
  a.V.insert(a.V.end(), {0.0, 0.0, 1.0});
  a.F.insert(a.F.end(), {0, 1, a.nv() - 1});  // a fin sharing edge (0,1) with the grid: non-manifold
  const SurfaceMesh m = build(a);
  EXPECT_NEAR(m.total_area, 2.0 + 0.5 / 3.0, 1e-14);
  const auto x = random_surface_points(m, 80, 8);
  const RpdResult r = rpd(m, x, {});
  EXPECT_NEAR(sum(r.mass) / m.total_mass, 1.0, 1e-13);
}

TEST(Rpd, BitIdenticalWhateverTheThreadCount) {
  const Arrays a = icosphere(4);
  const SurfaceMesh m = build(a);
  const auto x = random_surface_points(m, 3000, 3);
  const std::vector<double> w = random_weights(x.size(), 1e-4, 1);
  const RpdResult r1 = rpd(m, x, w, true, 1), r2 = rpd(m, x, w, true, 2), r0 = rpd(m, x, w, true, 0);
  for (const RpdResult* o : {&r2, &r0}) {
    EXPECT_EQ(0, std::memcmp(r1.mass.data(), o->mass.data(), r1.mass.size() * sizeof(double)));
    EXPECT_EQ(0, std::memcmp(r1.moment.data(), o->moment.data(), r1.moment.size() * sizeof(Vec3)));
    EXPECT_EQ(0, std::memcmp(r1.energy.data(), o->energy.data(), r1.energy.size() * sizeof(double)));
    EXPECT_EQ(0, std::memcmp(r1.coupling.data(), o->coupling.data(), r1.coupling.size() * sizeof(double)));
    EXPECT_EQ(r1.valence, o->valence);
  }
}

// The triangulation cache (Newton steps keep the sites) must never change a result: reused when
// the old triangulation is certified regular for the new weights, repaired by flips when a few
// facets are not, rebuilt otherwise.
TEST(Rpd, TriangulationCacheGivesTheSameBits) {
  const SurfaceMesh m = build(icosphere(3));
  const auto x = random_surface_points(m, 600, 17);
  const std::vector<double> w0 = random_weights(x.size(), 1e-3, 2);
  std::vector<double> tiny = w0, small = w0, large = w0;
  for (size_t i = 0; i < x.size(); ++i) {
    tiny[i] += 1e-13 * double(i % 7);         // no power test can change sign
    small[i] += 2e-4 * double((i * 7919) % 13) / 13.0;  // flips a few facets
    large[i] += 4e-2 * double((i * 7919) % 13) / 13.0;  // flips many facets
  }
  // A site at the centre with a very negative weight is hidden (sites on the sphere never are:
  // they are all extreme points).
  std::vector<Vec3> with_centre = x;
  with_centre.emplace_back(0.0, 0.0, 0.0);
  std::vector<double> hiding = w0;
  hiding.push_back(-1.0);
  PowerTriangulationCache cache;
  RpdOptions o;
  o.triangulation_cache = &cache;
  auto expect_same = [&](const std::vector<Vec3>& sites, const std::vector<double>& w) {
    RpdResult cached;
    evaluate_rpd(m, sites, w, o, cached);
    const RpdResult fresh = rpd(m, sites, w);
    ASSERT_EQ(cached.adj_index, fresh.adj_index);
    EXPECT_EQ(cached.adj_offset, fresh.adj_offset);
    EXPECT_EQ(0, std::memcmp(cached.mass.data(), fresh.mass.data(), fresh.mass.size() * sizeof(double)));
    EXPECT_EQ(0, std::memcmp(cached.coupling.data(), fresh.coupling.data(), fresh.coupling.size() * sizeof(double)));
    EXPECT_EQ(cached.valence, fresh.valence);
    EXPECT_EQ(cached.hidden, fresh.hidden);
  };
  expect_same(x, w0);
  EXPECT_EQ(cache.builds, 1);
  expect_same(x, tiny);
  EXPECT_EQ(cache.reuses, 1) << "a change far below every power test's margin keeps the triangulation";
  expect_same(x, small);
  EXPECT_EQ(cache.builds, 1);
  EXPECT_EQ(cache.repairs, 1) << "a few non-regular facets are flipped away";
  expect_same(x, w0);  // and back
  EXPECT_EQ(cache.repairs, 2);
  expect_same(x, large);
  EXPECT_EQ(cache.builds, 2) << "large weight changes flip too many facets to repair";
  expect_same(with_centre, hiding);
  expect_same(with_centre, hiding);
  EXPECT_EQ(cache.builds, 4) << "a triangulation with a hidden site is never reused";
  std::vector<Vec3> moved = x;
  moved[3].x += 1e-9;
  expect_same(moved, w0);
  EXPECT_EQ(cache.builds, 5) << "moved sites always rebuild";
  expect_same(moved, tiny);
  EXPECT_EQ(cache.reuses, 4);
  EXPECT_EQ(cache.repairs, 2);
}

// A repair by flips reports between its steps (step_done), and a cancel during it leaves a
// cache that is never reused: the next evaluation rebuilds, with a fresh evaluation's bits.
TEST(Rpd, RepairReportsAndACancelInItForgetsTheTriangulation) {
  const SurfaceMesh m = build(icosphere(3));
  const auto x = random_surface_points(m, 600, 17);
  const std::vector<double> w0 = random_weights(x.size(), 1e-3, 2);
  std::vector<double> small = w0;
  for (size_t i = 0; i < x.size(); ++i) small[i] += 2e-4 * double((i * 7919) % 13) / 13.0;
  PowerTriangulationCache cache;
  RpdOptions o;
  o.want_hessian = false;
  o.triangulation_cache = &cache;
  RpdResult r;
  evaluate_rpd(m, x, w0, o, r);
  int calls = 0;
  o.step_done = [&] { ++calls; };
  evaluate_rpd(m, x, small, o, r);
  ASSERT_EQ(cache.repairs, 1);
  EXPECT_GE(calls, 3 + 2) << "three inside the repair, then after the triangulation and the clipping";
  evaluate_rpd(m, x, w0, RpdOptions{}, r);  // back to w0 without the cache
  PowerTriangulationCache fresh_cache;
  o.triangulation_cache = &fresh_cache;
  o.step_done = nullptr;
  evaluate_rpd(m, x, w0, o, r);
  calls = 0;
  o.step_done = [&] {
    if (++calls == 2) fail(CAPSCATTER_ERROR_CANCELLED, "cancelled");
  };
  EXPECT_THROW(evaluate_rpd(m, x, small, o, r), Error);
  EXPECT_EQ(calls, 2);
  o.step_done = nullptr;
  evaluate_rpd(m, x, small, o, r);
  EXPECT_EQ(fresh_cache.builds, 2) << "a repair cut short by a cancel is never reused";
  const RpdResult fresh = rpd(m, x, small);
  ASSERT_EQ(r.adj_index, fresh.adj_index);
  EXPECT_EQ(0, std::memcmp(r.mass.data(), fresh.mass.data(), fresh.mass.size() * sizeof(double)));
}

// Large inputs use CGAL's parallel insertion on many threads (its order depends on thread
// timing; 8 threads here, oversubscribed on a smaller machine): the rows, and so every output,
// must be those of one thread; also with duplicates (inserted sequentially) and on a lattice
// (degenerate power tests).
TEST(Rpd, ParallelInsertionGivesTheSameBits) {
  constexpr int kMany = 8;  // power_triangulation.cpp inserts in parallel from 8 threads on
  const SurfaceMesh m = build(icosphere(4));
  auto x = random_surface_points(m, 40000, 5);
  const std::vector<double> w = random_weights(x.size(), 2e-5, 3);
  for (int variant = 0; variant < 2; ++variant) {
    if (variant == 1) x[7] = x[11];  // an exact duplicate
    const RpdResult one = rpd(m, x, w, false, 1), two = rpd(m, x, w, false, kMany);
    ASSERT_EQ(one.adj_index, two.adj_index);
    EXPECT_EQ(one.hidden, two.hidden);
    EXPECT_EQ(0, std::memcmp(one.mass.data(), two.mass.data(), one.mass.size() * sizeof(double)));
    EXPECT_EQ(0, std::memcmp(one.coupling.data(), two.coupling.data(), one.coupling.size() * sizeof(double)));
  }
  // A repair by flips of the parallel insertion's triangulation (CGAL's concurrent data
  // structure) gives the rows of a rebuild on one thread.
  PowerTriangulationCache cache;
  RpdOptions o;
  o.threads = kMany;
  o.triangulation_cache = &cache;
  RpdResult cached;
  // On an ellipsoid every site is extreme, so none is hidden (a hidden site always rebuilds);
  // unlike a sphere, its points are not all co-spherical (every power test near degenerate).
  std::vector<Vec3> y = random_surface_points(m, 40000, 5);
  for (Vec3& p : y) {
    p = (1.0 / norm(p)) * p;
    p.y *= 0.7;
    p.z *= 1.3;
  }
  evaluate_rpd(m, y, w, o, cached);
  EXPECT_EQ(cache.parallel_builds, 1) << "40K sites on 8 threads: CGAL's parallel insertion";
  std::vector<double> stepped = w;
  for (size_t i = 0; i < y.size(); ++i) stepped[i] += 2e-7 * double((i * 7919) % 13) / 13.0;
  evaluate_rpd(m, y, stepped, o, cached);
  EXPECT_EQ(cache.repairs, 1);
  const RpdResult fresh = rpd(m, y, stepped, false, 1);
  ASSERT_EQ(cached.adj_index, fresh.adj_index);
  EXPECT_EQ(0, std::memcmp(cached.mass.data(), fresh.mass.data(), fresh.mass.size() * sizeof(double)));
  const SurfaceMesh plane = build(grid_square(40));
  std::vector<Vec3> lattice;
  for (int j = 0; j < 200; ++j)
    for (int i = 0; i < 200; ++i) lattice.emplace_back((i + 0.5) / 200, (j + 0.5) / 200, 0.0);
  const RpdResult a = rpd(plane, lattice, {}, false, 1), b = rpd(plane, lattice, {}, false, kMany);
  EXPECT_EQ(a.adj_index, b.adj_index);
  EXPECT_EQ(0, std::memcmp(a.mass.data(), b.mass.data(), a.mass.size() * sizeof(double)));
}

// On fewer than 8 threads the regular triangulation is always inserted sequentially: CGAL's
// parallel insertion loses on 2 cores, most of all while another process holds a core.
TEST(Rpd, TwoThreadsInsertSequentially) {
  const SurfaceMesh m = build(icosphere(4));
  const auto x = random_surface_points(m, 40000, 5);
  for (int threads : {2, 0}) {
    PowerTriangulationCache cache;
    RpdOptions o;
    o.threads = threads;
    o.want_hessian = false;
    o.triangulation_cache = &cache;
    RpdResult r;
    evaluate_rpd(m, x, {}, o, r);
    EXPECT_EQ(cache.builds, 1);
    const int resolved = threads > 0 ? threads : tbb::this_task_arena::max_concurrency();
    EXPECT_EQ(cache.parallel_builds, resolved >= 8 ? 1 : 0) << "threads " << threads;
  }
}

// One long evaluation reports within its two long steps too (step_done), not only after them:
// between batches of the CGAL insertion (many sites, a mesh of one chunk) and between groups of
// triangles in the clipping (a large mesh, few sites). After each step it reports once.
TEST(Rpd, ReportsWithinTheInsertionAndTheClipping) {
  const SurfaceMesh sphere = build(icosphere(4));  // 5120 triangles: one group of the clipping
  const SurfaceMesh plane = build(grid_square(100));  // 20000 triangles
  for (int threads : {1, 8}) {  // 30000 sites on 8 threads: CGAL's parallel insertion
    int calls = 0;
    RpdOptions o;
    o.threads = threads;
    o.want_hessian = false;
    o.step_done = [&] { ++calls; };
    RpdResult r;
    evaluate_rpd(sphere, random_surface_points(sphere, 30000, 9), {}, o, r);
    EXPECT_GE(calls, 2 + 2) << "reports between batches of the insertion";
    calls = 0;
    evaluate_rpd(plane, random_surface_points(plane, 50, 9), {}, o, r);
    EXPECT_GE(calls, 2 + 1) << "reports between groups of the clipping";
  }
}

// A cancel (step_done throws) at the first report of a long insertion stops the evaluation
// there: no further report, and the cache keeps no half-built triangulation (the next call with
// the same sites builds one, and gives the bits of a fresh evaluation).
TEST(Rpd, CancelInTheInsertionStopsThere) {
  const SurfaceMesh m = build(icosphere(4));
  const auto x = random_surface_points(m, 30000, 4);
  RpdOptions plain;
  plain.want_hessian = false;
  RpdResult fresh;
  evaluate_rpd(m, x, {}, plain, fresh);
  for (int threads : {1, 8}) {  // 8: CGAL's parallel insertion
    PowerTriangulationCache cache;
    int calls = 0;
    RpdOptions o = plain;
    o.threads = threads;
    o.triangulation_cache = &cache;
    o.step_done = [&] {
      ++calls;
      fail(CAPSCATTER_ERROR_CANCELLED, "cancelled");
    };
    RpdResult r;
    EXPECT_THROW(evaluate_rpd(m, x, {}, o, r), Error);
    EXPECT_EQ(calls, 1);
    o.step_done = nullptr;
    evaluate_rpd(m, x, {}, o, r);
    EXPECT_EQ(cache.builds, 2) << "a triangulation cut short by a cancel is never reused";
    EXPECT_EQ(cache.reuses, 0);
    ASSERT_EQ(r.adj_index, fresh.adj_index);
    EXPECT_EQ(0, std::memcmp(r.mass.data(), fresh.mass.data(), fresh.mass.size() * sizeof(double)));
  }
}

TEST(Rpd, RejectsNonFiniteSites) {
  const SurfaceMesh m = build(grid_square(2));
  std::vector<Vec3> x = {{0.5, 0.5, 0}, {NAN, 0.1, 0}};
  try {
    rpd(m, x, {});
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.status(), CAPSCATTER_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(e.what()).find("site 1"), std::string::npos);
  }
  EXPECT_THROW(rpd(m, {}, {}), Error);
  EXPECT_THROW(rpd(m, {{0, 0, 0}}, {INFINITY}), Error);
  EXPECT_THROW(rpd(m, {{0, 0, 0}}, {1.0, 2.0}), Error);
}

// The ordered reduction behind the RPD (parallel.h): every chunk is produced once, consumed once,
// in chunk order, from the slot it was produced in; with any thread count.
TEST(Parallel, OrderedChunksAreConsumedInOrder) {
  for (int threads : {1, 2, 0}) {
    const int64_t count = 10007, chunk = 64;
    const int slots = ordered_slots(threads);
    std::vector<int64_t> slot_chunk(slots, -1), consumed;
    std::vector<int> produced(chunk_count(count, chunk), 0);
    int64_t covered = 0;
    parallel_chunks_ordered(
        count, chunk, threads, slots,
        [&](int64_t c, int64_t begin, int64_t end, int slot) {
          slot_chunk[slot] = c;
          ++produced[c];
          EXPECT_EQ(begin, c * chunk);
          EXPECT_EQ(end, std::min(count, (c + 1) * chunk));
        },
        [&](int64_t c, int slot) {
          EXPECT_EQ(slot_chunk[slot], c) << "slot reused before its chunk was consumed";
          consumed.push_back(c);
          covered += std::min(count, (c + 1) * chunk) - c * chunk;
        });
    ASSERT_EQ(consumed.size(), produced.size()) << "threads " << threads;
    for (size_t c = 0; c < consumed.size(); ++c) {
      EXPECT_EQ(consumed[c], static_cast<int64_t>(c));
      EXPECT_EQ(produced[c], 1);
    }
    EXPECT_EQ(covered, count);
  }
}
