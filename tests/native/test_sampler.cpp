// test_sampler.cpp — weight solver, Lloyd/projection, sampler.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "base/error.h"
#include "diagram/restricted_power_diagram.h"
#include "geometry/surface_mesh.h"
#include "geometry/surface_projection.h"
#include "sampling/randomness.h"
#include "sampling/sampler.h"
#include "solver/combined_round.h"
#include "solver/weight_solver.h"
#include "test_meshes.h"

using namespace capscatter;

namespace {

struct Arrays {
  std::vector<double> v;
  std::vector<int32_t> f;
};

// Unit square [0,1]^2 at z = 0 split into k*k quads (open mesh with a boundary).
Arrays plane(int k) {
  Arrays a;
  for (int j = 0; j <= k; ++j)
    for (int i = 0; i <= k; ++i) a.v.insert(a.v.end(), {(double)i / k, (double)j / k, 0.0});
  for (int j = 0; j < k; ++j)
    for (int i = 0; i < k; ++i) {
      const int p = j * (k + 1) + i;
      a.f.insert(a.f.end(), {p, p + 1, p + k + 2, p, p + k + 2, p + k + 1});
    }
  return a;
}

// Icosphere of radius r centred at c, `levels` 4-to-1 subdivisions.
Arrays sphere(int levels, double r = 1.0, Vec3 c = Vec3()) {
  const double t = (1 + std::sqrt(5.0)) / 2;
  std::vector<Vec3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<int32_t, 3>> f = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11},
                                           {1, 5, 9}, {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                           {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8}, {3, 8, 9},
                                           {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      auto key = std::make_pair(std::min(a, b), std::max(a, b));
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back(0.5 * (v[a] + v[b]));
      return mid[key] = (int)v.size() - 1;
    };
    std::vector<std::array<int32_t, 3>> g;
    for (auto& tr : f) {
      const int a = midpoint(tr[0], tr[1]), b = midpoint(tr[1], tr[2]), cc = midpoint(tr[2], tr[0]);
      g.push_back({tr[0], a, cc});
      g.push_back({tr[1], b, a});
      g.push_back({tr[2], cc, b});
      g.push_back({a, b, cc});
    }
    f.swap(g);
  }
  Arrays out;
  for (auto& p : v) {
    const Vec3 q = c + (r / norm(p)) * p;
    out.v.insert(out.v.end(), {q.x, q.y, q.z});
  }
  for (auto& tr : f) out.f.insert(out.f.end(), {tr[0], tr[1], tr[2]});
  return out;
}

SurfaceMesh make(const Arrays& a, const std::vector<double>* density = nullptr) {
  return make_surface_mesh(a.v.data(), (int32_t)a.v.size() / 3, a.f.data(), (int32_t)a.f.size() / 3,
                           density ? density->data() : nullptr);
}

// Area-uniform random points: random triangle by area, then uniform inside it.
std::vector<Vec3> random_sites(const SurfaceMesh& mesh, int n, uint64_t seed) {
  Rng rng(seed);
  std::vector<double> cdf;
  double acc = 0;
  for (double a : mesh.face_area) cdf.push_back(acc += a);
  std::vector<Vec3> x(n);
  for (auto& p : x) {
    const size_t f = std::min(cdf.size() - 1, (size_t)(std::upper_bound(cdf.begin(), cdf.end(), rng.uniform() * acc) - cdf.begin()));
    const double s = std::sqrt(rng.uniform()), r = rng.uniform();
    const auto& t = mesh.faces[f];
    p = (1 - s) * mesh.vertices[t[0]] + (s * (1 - r)) * mesh.vertices[t[1]] + (s * r) * mesh.vertices[t[2]];
  }
  return x;
}

RpdResult eval(const SurfaceMesh& mesh, const std::vector<Vec3>& x, const std::vector<double>& w,
               bool energy = false) {
  RpdOptions o;
  o.want_energy = energy;
  RpdResult r;
  evaluate_rpd(mesh, x, w, o, r);
  return r;
}

double F_of(const RpdResult& r, const std::vector<double>& w, const std::vector<double>& t) {
  double f = 0;
  for (int i = 0; i < r.n; ++i) f += r.energy[i] - w[i] * (r.mass[i] - t[i]);
  return f;
}

}  // namespace

// Paper eq. (3): dF/dw_i = t_i - m_i, checked by central differences of F itself.
TEST(WeightSolver, GradientOfFMatchesFiniteDifferences) {
  const SurfaceMesh mesh = make(sphere(3));
  const int n = 40;
  const auto x = random_sites(mesh, n, 7);
  std::vector<double> w(n), t(n, mesh.total_mass / n);
  Rng rng(3);
  for (auto& wi : w) wi = 0.02 * (rng.uniform() - 0.5);
  const RpdResult r0 = eval(mesh, x, w, true);
  const double h = 1e-6;
  for (int j : {0, 5, 17, 39}) {
    auto wp = w, wm = w;
    wp[j] += h;
    wm[j] -= h;
    const double fd = (F_of(eval(mesh, x, wp, true), wp, t) - F_of(eval(mesh, x, wm, true), wm, t)) / (2 * h);
    EXPECT_NEAR(fd, t[j] - r0.mass[j], 1e-6 * mesh.total_mass) << "site " << j;
  }
}

// Appendix B, Theorem 6: d m_i / d w_j = -c_ij and d m_i / d w_i = sum_j c_ij.
TEST(WeightSolver, HessianMatchesFiniteDifferences) {
  const SurfaceMesh mesh = make(sphere(3));
  const int n = 40;
  const auto x = random_sites(mesh, n, 11);
  std::vector<double> w(n, 0.0);
  const RpdResult r0 = eval(mesh, x, w);
  const double h = 1e-7;
  int checked = 0;
  for (int j : {1, 8, 23}) {
    auto wp = w, wm = w;
    wp[j] += h;
    wm[j] -= h;
    const RpdResult rp = eval(mesh, x, wp), rm = eval(mesh, x, wm);
    double diag = 0;
    for (int s = r0.adj_offset[j]; s < r0.adj_offset[j + 1]; ++s) diag += r0.coupling[s];
    EXPECT_NEAR((rp.mass[j] - rm.mass[j]) / (2 * h), diag, 1e-4 * diag + 1e-9);
    for (int s = r0.adj_offset[j]; s < r0.adj_offset[j + 1]; ++s) {
      const int i = r0.adj_index[s];
      const double fd = (rp.mass[i] - rm.mass[i]) / (2 * h);
      EXPECT_NEAR(fd, -r0.coupling[s], 1e-4 * diag + 1e-9) << "pair " << i << "," << j;
      ++checked;
    }
  }
  EXPECT_GT(checked, 6);
}

static void expect_newton_converges(const SurfaceMesh& mesh, int n, uint64_t seed, double tol,
                                    std::vector<Vec3> x = {}) {
  if (x.empty()) x = random_sites(mesh, n, seed);
  std::vector<double> t(n), w;
  double sum = 0;
  for (int i = 0; i < n; ++i) sum += (t[i] = 1.0 + (i % 3));  // three capacities 1:2:3
  for (auto& ti : t) ti *= mesh.total_mass / sum;
  WeightSolverOptions o;
  o.tolerance = tol;
  RpdResult rpd;
  const WeightSolverStats st = solve_weights(mesh, x, t, o, nullptr, w, rpd);
  ASSERT_TRUE(st.converged) << "max error " << st.max_rel_error;
  EXPECT_LT(st.iterations, 40);
  // Independent re-evaluation at the returned weights.
  const RpdResult check = eval(mesh, x, w);
  for (int i = 0; i < n; ++i) EXPECT_LE(std::abs(check.mass[i] - t[i]) / t[i], tol) << i;
}

TEST(WeightSolver, NewtonConvergesOnSphere) { expect_newton_converges(make(sphere(3)), 200, 1, 1e-10); }
TEST(WeightSolver, NewtonConvergesOnPlane) { expect_newton_converges(make(plane(24)), 300, 2, 1e-10); }
// From 1000 sites on the linear solves use the multigrid preconditioner (weight_solver.cpp).
TEST(WeightSolver, NewtonConvergesWithTheMultigrid) {
  expect_newton_converges(make(sphere(4)), 3000, 3, 1e-10);
}

// Two spheres far apart: cells of one never touch the other until a weight offset makes one
// cell reach across; the solver must still meet every target.
// Two spheres far apart: cells of one never touch the other until a weight offset makes one
// cell reach across; the solver must still meet every target. Sites are apportioned to the
// spheres by mass as the sampler does, which leaves an imbalance of a fraction of a cell.
// Also with 1500 sites, where the multigrid preconditions the solves of both components.
TEST(WeightSolver, ConvergesOnTwoDistantComponents) {
  const Arrays a = sphere(3), b = sphere(3, 0.6, Vec3(4, 0, 0));
  Arrays ab = a;
  const int32_t off = (int32_t)a.v.size() / 3;
  ab.v.insert(ab.v.end(), b.v.begin(), b.v.end());
  for (int32_t idx : b.f) ab.f.push_back(idx + off);
  for (const int n : {150, 1500}) {
    SCOPED_TRACE(n);
    const int nb = (int)std::lround(n * 0.36 / 1.36);  // mass ratio of the spheres (0.6^2 : 1)
    std::vector<Vec3> x = random_sites(make(a), n - nb, 5);
    for (const Vec3& p : random_sites(make(b), nb, 6)) x.push_back(p);
    expect_newton_converges(make(ab), n, 0, 1e-8, x);
  }
}

// WeightSolverOptions::min_step: a solve that has to damp its steps (most sites crowded into a
// corner of the plane, equal targets, from W = 0: its first accepted step is 1/16 of the Newton
// step) converges without it, and with a min_step at or below every step it accepts, to the
// same bits; with a min_step above that first step the line search stops there, not
// converged, at the state it started from (W = 0 and its evaluation), every cell non-empty.
TEST(WeightSolver, MinStepGivesUpOnADampedStep) {
  const SurfaceMesh mesh = make(plane(24));
  const int n = 120;
  std::vector<Vec3> x = random_sites(mesh, n, 4);
  for (int i = 0; i < 100; ++i) x[i] = Vec3(0.25 * x[i].x, 0.25 * x[i].y, 0.0);
  const std::vector<double> t(n, mesh.total_mass / n);
  WeightSolverOptions o;
  o.tolerance = 1e-8;
  std::vector<double> w_free;
  RpdResult r_free;
  const WeightSolverStats free = solve_weights(mesh, x, t, o, nullptr, w_free, r_free);
  ASSERT_TRUE(free.converged) << free.max_rel_error;
  for (double below : {1e-300, 1.0 / 16}) {
    o.min_step = below;
    std::vector<double> w;
    RpdResult r;
    const WeightSolverStats st = solve_weights(mesh, x, t, o, nullptr, w, r);
    EXPECT_TRUE(st.converged) << below;
    EXPECT_EQ(st.iterations, free.iterations) << below;
    EXPECT_EQ(w, w_free) << below;
  }
  o.min_step = 0.1;
  std::vector<double> w_stop;
  RpdResult r_stop;
  const WeightSolverStats stop = solve_weights(mesh, x, t, o, nullptr, w_stop, r_stop);
  EXPECT_FALSE(stop.converged);
  EXPECT_EQ(stop.iterations, 0);
  EXPECT_LT(stop.evaluations, free.evaluations);
  EXPECT_EQ(w_stop, std::vector<double>(n, 0.0));
  const RpdResult check = eval(mesh, x, w_stop);
  double worst = 0;
  for (int i = 0; i < n; ++i) {
    EXPECT_GT(check.mass[i], 0) << i;
    EXPECT_EQ(check.mass[i], r_stop.mass[i]) << i;
    worst = std::max(worst, std::abs(check.mass[i] - t[i]) / t[i]);
  }
  EXPECT_EQ(worst, stop.max_rel_error);
}

// glued_direction: dw_i = dw_j for every glued pair (a chain of two pairs is one unknown), and
// L dw = t - m on that subspace: the rows of an unglued site exactly, the sum of the rows of
// each glued set; without pairs it is newton_direction's solve.
TEST(WeightSolver, GluedDirectionKeepsThePairsAndSolvesTheRest) {
  const SurfaceMesh mesh = make(sphere(3));
  const int n = 40;
  const auto x = random_sites(mesh, n, 5);
  std::vector<double> w(n), t(n, mesh.total_mass / n), g(n);
  Rng rng(9);
  for (auto& wi : w) wi = 0.02 * (rng.uniform() - 0.5);
  const RpdResult r = eval(mesh, x, w);
  for (int i = 0; i < n; ++i) g[i] = t[i] - r.mass[i];
  const std::vector<SitePair> glued = {{3, 11}, {11, 17}, {25, 30}};
  const std::vector<double> dw = glued_direction(r, g, nullptr, glued, 1e-13, -1);
  EXPECT_EQ(dw[3], dw[11]);
  EXPECT_EQ(dw[11], dw[17]);
  EXPECT_EQ(dw[25], dw[30]);
  EXPECT_NE(dw[3], dw[25]);
  std::vector<double> Ldw(n, 0.0);
  double scale = 0;
  for (int i = 0; i < n; ++i) {
    for (int s = r.adj_offset[i]; s < r.adj_offset[i + 1]; ++s) Ldw[i] += r.coupling[s] * (dw[i] - dw[r.adj_index[s]]);
    scale = std::max(scale, std::abs(g[i]));
  }
  for (int i = 0; i < n; ++i)
    if (i != 3 && i != 11 && i != 17 && i != 25 && i != 30) EXPECT_NEAR(Ldw[i], g[i], 1e-9 * scale) << i;
  EXPECT_NEAR(Ldw[3] + Ldw[11] + Ldw[17], g[3] + g[11] + g[17], 1e-9 * scale);
  EXPECT_NEAR(Ldw[25] + Ldw[30], g[25] + g[30], 1e-9 * scale);
  EXPECT_GT(std::abs(Ldw[25] - g[25]), 1e-6 * scale);  // the pair's own rows are not met
  std::vector<double> plain;
  newton_direction(r, t, CouplingLaplacian(r), 1e-13, -1, plain);
  const std::vector<double> none = glued_direction(r, g, nullptr, {}, 1e-13, -1);
  double size = 0;
  for (double d : plain) size = std::max(size, std::abs(d));
  for (int i = 0; i < n; ++i) EXPECT_NEAR(none[i], plain[i], 1e-9 * size) << i;
}

static void expect_on_surface(const SurfaceMesh& mesh, const SamplerResult& r) {
  for (const SurfacePoint& p : r.points) {
    ASSERT_GE(p.face, 0);
    ASSERT_LT(p.face, (int32_t)mesh.faces.size());
    EXPECT_GE(p.u, 0);
    EXPECT_GE(p.v, 0);
    EXPECT_LE(p.u + p.v, 1 + 1e-12);
    const auto& f = mesh.faces[p.face];
    const Vec3 q = (1 - p.u - p.v) * mesh.vertices[f[0]] + p.u * mesh.vertices[f[1]] + p.v * mesh.vertices[f[2]];
    EXPECT_LE(norm(q - p.position), 1e-12 * mesh.bbox_diagonal());
    EXPECT_NEAR(norm(p.normal), 1.0, 1e-9);
  }
}

static void expect_capacities(const SurfaceMesh& mesh, const SamplerResult& r, double tol) {
  std::vector<Vec3> x;
  for (auto& p : r.points) x.push_back(p.position);
  const RpdResult check = eval(mesh, x, r.weights);
  double sum = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    EXPECT_GT(check.mass[i], 0);
    EXPECT_LE(std::abs(check.mass[i] - r.targets[i]) / r.targets[i], tol) << i;
    sum += r.targets[i];
  }
  EXPECT_NEAR(sum, mesh.total_mass, 1e-9 * mesh.total_mass);
}

TEST(Sampler, MultiCapacityTargetsMet) {
  const SurfaceMesh mesh = make(sphere(3));
  SamplerInput in;
  in.group_counts = {90, 30};
  in.group_capacity = {1.0, 3.0};
  SamplerOptions o;
  o.seed = 42;
  const SamplerResult r = run_sampler(mesh, in, o);
  ASSERT_EQ(r.points.size(), 120u);
  int c0 = 0, c1 = 0;
  for (size_t i = 0; i < r.groups.size(); ++i) {
    (r.groups[i] == 0 ? c0 : c1)++;
    const double expect = (r.groups[i] == 0 ? 1.0 : 3.0) * mesh.total_mass / 180.0;
    EXPECT_NEAR(r.targets[i], expect, 1e-12 * expect);
  }
  EXPECT_EQ(c0, 90);
  EXPECT_EQ(c1, 30);
  expect_capacities(mesh, r, 1e-4);
  expect_on_surface(mesh, r);
}

TEST(Sampler, TightToleranceReachableWithDensity) {
  const Arrays a = plane(20);
  std::vector<double> rho;
  for (size_t i = 0; i < a.v.size() / 3; ++i) rho.push_back(0.2 + a.v[3 * i] * a.v[3 * i]);
  const SurfaceMesh mesh = make(a, &rho);
  SamplerInput in;
  in.group_counts = {150};
  SamplerOptions o;
  o.tolerance = 1e-8;
  const SamplerResult r = run_sampler(mesh, in, o);
  expect_capacities(mesh, r, 1e-8);
  expect_on_surface(mesh, r);
}

TEST(Sampler, ZeroDensityRegionGetsNoSample) {
  const Arrays a = plane(16);
  std::vector<double> rho;
  for (size_t i = 0; i < a.v.size() / 3; ++i) rho.push_back(a.v[3 * i] < 0.5 ? 0.0 : 1.0);
  const SurfaceMesh mesh = make(a, &rho);
  SamplerInput in;
  in.group_counts = {60};
  const SamplerResult r = run_sampler(mesh, in, SamplerOptions());
  for (auto& p : r.points) EXPECT_GE(p.position.x, 0.5 - 1.0 / 16 - 1e-12);
  expect_capacities(mesh, r, 1e-4);
}

// Also at 1500 samples, whose solves go through the multigrid preconditioner.
TEST(Sampler, SameResultForAnyThreadCount) {
  const SurfaceMesh mesh = make(sphere(3));
  for (const int32_t n : {150, 1500}) {
    SCOPED_TRACE(n);
    SamplerInput in;
    in.group_counts = {n};
    SamplerOptions o1, o2;
    o1.threads = 1;
    o2.threads = 2;
    const SamplerResult a = run_sampler(mesh, in, o1), b = run_sampler(mesh, in, o2);
    ASSERT_EQ(a.points.size(), b.points.size());
    for (size_t i = 0; i < a.points.size(); ++i) {
      EXPECT_EQ(a.points[i].position.x, b.points[i].position.x);
      EXPECT_EQ(a.points[i].position.y, b.points[i].position.y);
      EXPECT_EQ(a.points[i].position.z, b.points[i].position.z);
      EXPECT_EQ(a.weights[i], b.weights[i]);
    }
  }
}

// The combined rounds converge (combined_round.h): the stopping test is met before the round
// cap and no round empties a cell. (With the weights carried over as they were, without the
// predicted barycenters and the diagram-keeping change, the rounds oscillated: seeds 1-3 here
// gave one reset to W = 0 each and two of them ran into the 12-round cap.)
TEST(Sampler, CombinedRoundsConvergeWithSmallWeights) {
  const SurfaceMesh mesh = make(sphere(4));
  SamplerInput in;
  in.group_counts = {1000};
  SamplerOptions o;
  o.seed = 3;
  const SamplerResult r = run_sampler(mesh, in, o);
  auto stat = [&](const std::string& key) {
    const size_t at = r.stats_json.find("\"" + key + "\": ");
    EXPECT_NE(at, std::string::npos) << key;
    return std::stod(r.stats_json.substr(at + key.size() + 4));
  };
  EXPECT_LT(stat("rounds"), 12);
  EXPECT_EQ(stat("round_resets"), 0);
  expect_capacities(mesh, r, 1e-4);
}

TEST(Sampler, WarmStartKeepsAnUnchangedLayout) {
  const SurfaceMesh mesh = make(sphere(3));
  SamplerInput in;
  in.group_counts = {100};
  const SamplerResult a = run_sampler(mesh, in, SamplerOptions());
  SamplerInput again = in;
  for (auto& p : a.points) again.init_positions.push_back(p.position);
  again.init_weights = a.weights;
  const SamplerResult b = run_sampler(mesh, again, SamplerOptions());
  for (size_t i = 0; i < a.points.size(); ++i) EXPECT_LE(norm(a.points[i].position - b.points[i].position), 1e-12);
  expect_capacities(mesh, b, 1e-4);
}

// With their triangles and barycentrics the samples of a previous run are taken exactly as they
// were (no search); a sample whose (face, u, v) does not reproduce its position is projected.
TEST(Sampler, WarmStartWithTrianglesKeepsSamplesExactly) {
  const SurfaceMesh mesh = make(sphere(3));
  SamplerInput in;
  in.group_counts = {100};
  const SamplerResult a = run_sampler(mesh, in, SamplerOptions());
  SamplerInput again = in;
  for (auto& p : a.points) {
    again.init_positions.push_back(p.position);
    again.init_faces.push_back(p.face);
    again.init_uv.insert(again.init_uv.end(), {p.u, p.v});
  }
  again.init_weights = a.weights;
  again.init_faces[7] = (again.init_faces[7] + 40) % (int32_t)mesh.faces.size();  // stale triangle
  const SamplerResult b = run_sampler(mesh, again, SamplerOptions());
  for (size_t i = 0; i < a.points.size(); ++i) {
    if (i == 7) {
      EXPECT_LE(norm(a.points[i].position - b.points[i].position), 1e-12);  // projected back
      continue;
    }
    EXPECT_EQ(a.points[i].position.x, b.points[i].position.x);
    EXPECT_EQ(a.points[i].face, b.points[i].face);
    EXPECT_EQ(a.points[i].u, b.points[i].u);
  }
  expect_capacities(mesh, b, 1e-4);
  again.init_uv.pop_back();
  EXPECT_THROW(run_sampler(mesh, again, SamplerOptions()), Error);
}

TEST(Sampler, CancelThrowsCancelled) {
  const SurfaceMesh mesh = make(sphere(2));
  SamplerInput in;
  in.group_counts = {50};
  SamplerOptions o;
  int calls = 0;
  o.progress = [&](const char*, double) { return ++calls >= 3; };
  try {
    run_sampler(mesh, in, o);
    FAIL() << "not cancelled";
  } catch (const Error& e) {
    EXPECT_EQ(e.status(), CAPSCATTER_ERROR_CANCELLED);
  }
  EXPECT_EQ(calls, 3);
}

static int status_of(const SurfaceMesh& mesh, const SamplerInput& in, SamplerOptions o = SamplerOptions()) {
  try {
    run_sampler(mesh, in, o);
    return CAPSCATTER_OK;
  } catch (const Error& e) {
    return e.status();
  }
}

TEST(Sampler, BadInputsAreRejected) {
  const SurfaceMesh mesh = make(sphere(1));
  SamplerInput in;
  EXPECT_EQ(status_of(mesh, in), CAPSCATTER_ERROR_INVALID_ARGUMENT);  // no group
  in.group_counts = {0};
  EXPECT_EQ(status_of(mesh, in), CAPSCATTER_ERROR_INVALID_ARGUMENT);  // n < 1
  in.group_counts = {10, 5};
  in.group_capacity = {1.0, 0.0};
  EXPECT_EQ(status_of(mesh, in), CAPSCATTER_ERROR_INVALID_ARGUMENT);  // theta <= 0
  in.group_capacity = {1.0, std::nan("")};
  EXPECT_EQ(status_of(mesh, in), CAPSCATTER_ERROR_INVALID_ARGUMENT);  // theta NaN
  in.group_capacity = {1.0, -2.0};
  EXPECT_EQ(status_of(mesh, in), CAPSCATTER_ERROR_INVALID_ARGUMENT);
  in.group_capacity = {};
  in.group_counts = {(int32_t)max_samples_for(mesh) + 1};
  EXPECT_EQ(status_of(mesh, in), CAPSCATTER_ERROR_INVALID_ARGUMENT);  // too many samples
  in.group_counts = {4};
  in.init_positions = {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  EXPECT_EQ(status_of(mesh, in), CAPSCATTER_ERROR_INVALID_ARGUMENT);  // warm start count
  in.init_positions.push_back(Vec3(-1, 0, 0));
  in.init_groups = {0, 0, 1, 0};
  EXPECT_EQ(status_of(mesh, in), CAPSCATTER_ERROR_INVALID_ARGUMENT);  // group out of range
  SamplerInput ok;
  ok.group_counts = {5};
  SamplerOptions bad;
  bad.tolerance = 0;
  EXPECT_EQ(status_of(mesh, ok, bad), CAPSCATTER_ERROR_INVALID_ARGUMENT);
  // Zero density everywhere is refused when the mesh is built.
  const Arrays a = sphere(1);
  const std::vector<double> zero(a.v.size() / 3, 0.0);
  try {
    make(a, &zero);
    FAIL() << "zero-density mesh accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.status(), CAPSCATTER_ERROR_ZERO_MASS);
  }
}

TEST(Randomness, RngIsPortable) {
  Rng a(123), b(123);
  for (int i = 0; i < 100; ++i) {
    const double x = a.uniform();
    EXPECT_EQ(x, b.uniform());
    EXPECT_GE(x, 0);
    EXPECT_LT(x, 1);
  }
  // mt19937_64's 10000th output for the default seed is fixed by the C++ standard.
  std::mt19937_64 e;
  e.discard(9999);
  EXPECT_EQ(e(), 9981545732273789042ull);
}

// Separation: a jittered grid on the plane with a few samples pushed next to a neighbour.
TEST(Randomness, SeparationOnlyEverIncreasesNearestDistances) {
  const SurfaceMesh m = make(plane(16));
  SurfaceProjector proj(m);
  const int k = 20;
  const double spacing = 1.0 / k;
  std::vector<SurfacePoint> pts;
  for (int j = 0; j < k; ++j)
    for (int i = 0; i < k; ++i) pts.push_back(proj.project(Vec3((i + 0.5) * spacing, (j + 0.5) * spacing, 0)));
  for (int c : {21, 97, 210, 333}) pts[c] = proj.project(pts[c + 1].position + Vec3(0.1 * spacing, 0.02 * spacing, 0));
  auto nearest = [&](const std::vector<SurfacePoint>& p) {
    std::vector<double> d(p.size(), 1e300);
    for (size_t a = 0; a < p.size(); ++a)
      for (size_t b = 0; b < p.size(); ++b)
        if (a != b) d[a] = std::min(d[a], norm(p[a].position - p[b].position));
    return d;
  };
  const std::vector<double> before = nearest(pts);
  const double min_before = *std::min_element(before.begin(), before.end());
  std::vector<double> sigma(pts.size(), 0.3 * spacing), target(pts.size(), 0.75 * spacing);
  std::vector<SurfacePoint> once = pts;
  Rng rng(7), rng_again(7);
  const PerturbStats st = separate_close_samples(proj, sigma, target, 1, rng, pts);
  separate_close_samples(proj, sigma, target, 1, rng_again, once);
  EXPECT_GE(st.flagged, 8);  // the four pushed samples and their partners
  EXPECT_GE(st.moved, 4);
  const std::vector<double> after = nearest(pts);
  const double min_after = *std::min_element(after.begin(), after.end());
  EXPECT_GT(min_after, 2 * min_before);
  for (size_t a = 0; a < pts.size(); ++a) {
    EXPECT_NEAR(pts[a].position.z, 0.0, 1e-15);  // still on the plane
    EXPECT_EQ(pts[a].position.x, once[a].position.x) << "same seed, same moves";
    if (before[a] >= 0.75 * spacing) EXPECT_GE(after[a], std::min(before[a], min_after) - 1e-15);
  }
}

// Combined rounds (combined_round.h): the first-order cells after a weight step, and the weight
// change that keeps the diagram in place while the sites move.
TEST(CombinedRound, PredictedCellsMatchTheEvaluationAfterASmallStep) {
  const SurfaceMesh m = make(sphere(3));
  const std::vector<Vec3> x = capscatter_test::random_surface_points(m, 300, 5);
  const std::vector<double> w = capscatter_test::random_weights(x.size(), 0.002, 3);
  RpdOptions o;
  o.want_moment_derivative = true;
  RpdResult r;
  evaluate_rpd(m, x, w, o, r);
  const std::vector<double> step = capscatter_test::random_weights(x.size(), 2e-5, 4);
  // Residual of the prediction relative to the change, for the step and half of it: first
  // order means the relative residual is small and halves with the step.
  auto relative_residual = [&](double scale) {
    std::vector<double> dw(step.size()), w2 = w;
    for (size_t i = 0; i < dw.size(); ++i) w2[i] += (dw[i] = scale * step[i]);
    RpdResult after;
    evaluate_rpd(m, x, w2, o, after);
    Buffer<double> mass;
    Buffer<Vec3> moment;
    predict_cells(r, dw, 0, mass, moment);
    double change = 0, residual = 0, mass_change = 0, mass_residual = 0;
    for (size_t i = 0; i < x.size(); ++i) {
      change += norm(after.moment[i] - r.moment[i]);
      residual += norm(after.moment[i] - moment[i]);
      mass_change += std::abs(after.mass[i] - r.mass[i]);
      mass_residual += std::abs(after.mass[i] - mass[i]);
    }
    EXPECT_GT(change, 0);
    EXPECT_LT(mass_residual, 1e-2 * mass_change);
    return residual / change;
  };
  const double full = relative_residual(1.0), half = relative_residual(0.5);
  EXPECT_LT(full, 1e-2);
  EXPECT_LT(half, 0.7 * full);
}

TEST(CombinedRound, KeepingWeightsHoldTheDiagramWhenSitesTranslate) {
  // Sites on a plane translated by d within it: away from the border the keeping weights are
  // 2 d.x + const, and the cells of the moved sites with them are the old cells.
  const SurfaceMesh m = make(plane(24));
  SurfaceProjector proj(m);
  std::vector<SurfacePoint> pts;
  const int k = 16;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> jitter(-0.2, 0.2);
  for (int j = 0; j < k; ++j)
    for (int i = 0; i < k; ++i)
      pts.push_back(proj.project(Vec3((i + 0.5 + jitter(rng)) / k, (j + 0.5 + jitter(rng)) / k, 0)));
  const std::vector<Vec3> before = positions_of(pts);
  RpdOptions o;
  o.want_moment_derivative = true;
  RpdResult r;
  evaluate_rpd(m, before, {}, o, r);
  const Vec3 d(0.01 / k, -0.005 / k, 0);
  std::vector<SurfacePoint> after = pts;
  for (auto& p : after) p = proj.project(p.position + d);
  const std::vector<double> keep = diagram_keeping_weights(r, CouplingLaplacian(r), before, after);
  const std::vector<Vec3> moved = positions_of(after);
  RpdResult kept, plain;
  evaluate_rpd(m, moved, keep, o, kept);
  evaluate_rpd(m, moved, {}, o, plain);
  double err_kept = 0, err_plain = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    err_kept += std::abs(kept.mass[i] - r.mass[i]);
    err_plain += std::abs(plain.mass[i] - r.mass[i]);
  }
  EXPECT_GT(err_plain, 0);
  EXPECT_LT(err_kept, 0.05 * err_plain);
}

TEST(Projection, ClosestPointOnTriangleRegions) {
  double u, v;
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  closest_point_on_triangle(Vec3(0.2, 0.3, 5), a, b, c, u, v);
  EXPECT_NEAR(u, 0.2, 1e-15);
  EXPECT_NEAR(v, 0.3, 1e-15);
  closest_point_on_triangle(Vec3(-1, -1, 0), a, b, c, u, v);
  EXPECT_EQ(u, 0);
  EXPECT_EQ(v, 0);
  closest_point_on_triangle(Vec3(1, 1, 0), a, b, c, u, v);
  EXPECT_NEAR(u, 0.5, 1e-15);
  EXPECT_NEAR(v, 0.5, 1e-15);
  closest_point_on_triangle(Vec3(3, -1, 0), a, b, c, u, v);
  EXPECT_EQ(u, 1);
  EXPECT_EQ(v, 0);
}

// project_near gives the global closest point where S near the query is one patch (a sphere:
// queries up to about two edges from their sample, inside and outside, so that the search walks
// a few rings), and the tree's answer when local answers are not allowed (local_reach 0).
TEST(Projection, LocalSearchMatchesTheTreeOnASmoothSurface) {
  const SurfaceMesh m = capscatter_test::build(capscatter_test::icosphere(3));  // edges about 0.08
  const SurfaceProjector local(m, 0.5), tree_only(m);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> N(0.0, 1.0);
  int far_faces = 0;
  for (const Vec3& x : capscatter_test::random_surface_points(m, 500, 3)) {
    const SurfacePoint hint = tree_only.project(x);
    const Vec3 y = x + 0.12 * Vec3(N(rng), N(rng), N(rng));
    const Vec3 q = ((1 + 0.01 * N(rng)) / norm(y)) * y;
    const SurfacePoint a = local.project_near(q, hint), b = tree_only.project(q, hint);
    ASSERT_LE(norm(a.position - q), 0.5);  // answered by the local search
    EXPECT_NEAR(norm(a.position - q), norm(b.position - q), 1e-14);
    EXPECT_LT(norm(a.position - b.position), 1e-9);
    const SurfacePoint c = tree_only.project_near(q, hint);
    EXPECT_EQ(c.face, b.face);
    EXPECT_EQ(c.position.x, b.position.x);
    bool shares_vertex = false;
    for (int32_t u : m.faces[hint.face])
      for (int32_t v : m.faces[b.face]) shares_vertex |= u == v;
    far_faces += !shares_vertex;
  }
  EXPECT_GT(far_faces, 100);  // the answer is often beyond the hint's first ring
}

// Two parallel sheets 0.01 apart: a query 0.006 above the lower sheet (so 0.004 below the
// upper one) from a sample on the lower sheet stays on it when a local answer is allowed that
// far, and gets the global closest point (the upper sheet) when it is not.
TEST(Projection, LocalSearchStaysOnItsSheetWithinTheReach) {
  capscatter_test::Arrays a = capscatter_test::grid_square(8), b = capscatter_test::grid_square(8, 0.01);
  const int32_t offset = a.nv();
  a.V.insert(a.V.end(), b.V.begin(), b.V.end());
  for (int32_t v : b.F) a.F.push_back(v + offset);
  const SurfaceMesh m = capscatter_test::build(a);
  const SurfaceProjector wide(m, 0.1), narrow(m, 0.001);
  const SurfacePoint hint = wide.project(Vec3(0.43, 0.52, -0.001));
  ASSERT_EQ(hint.position.z, 0.0);
  const Vec3 q(0.47, 0.55, 0.006);
  EXPECT_NEAR(wide.project_near(q, hint).position.z, 0.0, 1e-15);
  EXPECT_NEAR(narrow.project_near(q, hint).position.z, 0.01, 1e-15);
  EXPECT_NEAR(wide.project(q).position.z, 0.01, 1e-15);
}
