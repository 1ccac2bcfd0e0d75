// test_tiles.cpp — the tiled-scatter pieces: exact box clipping, held sites in the weight
// solver, window solves that reproduce the global diagram, and their C ABI.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "base/error.h"
#include "base/union_find.h"
#include "capscatter.h"
#include "diagram/restricted_power_diagram.h"
#include "geometry/box_clip.h"
#include "sampling/sampler.h"
#include "sampling/window_solve.h"
#include "solver/weight_solver.h"
#include "test_meshes.h"

using namespace capscatter;
using namespace capscatter_test;

namespace {

const double kInf = std::numeric_limits<double>::infinity();

// A 20 x 20 height field over [0, 1]^2 (z = 0.1 sin(3x) cos(2y)) with density 1 + 2x.
struct Terrain {
  Arrays a = grid_square(20);
  std::vector<double> rho;
  Terrain() {
    for (int v = 0; v < a.nv(); ++v) {
      double* p = &a.V[3 * v];
      p[2] = 0.1 * std::sin(3 * p[0]) * std::cos(2 * p[1]);
      rho.push_back(1 + 2 * p[0]);
    }
  }
  SurfaceMesh mesh() const { return build(a, &rho); }
};

SurfaceMesh from_clip(const ClippedMesh& c) {
  return make_surface_mesh(c.vertices.data(), (int32_t)c.density.size(), c.triangles.data(),
                           (int32_t)(c.triangles.size() / 3), c.density.data());
}

int32_t vertex_components(const ClippedMesh& c) {
  UnionFind sets((int32_t)c.density.size());
  for (size_t t = 0; t < c.triangles.size(); t += 3) {
    sets.unite(c.triangles[t], c.triangles[t + 1]);
    sets.unite(c.triangles[t], c.triangles[t + 2]);
  }
  int32_t roots = 0;
  for (int32_t v = 0; v < (int32_t)c.density.size(); ++v) roots += sets.find(v) == v;
  return roots;
}

// A converged sampler result on the terrain (n samples, two groups 1 : 3).
SamplerResult solved(const SurfaceMesh& m, int n) {
  SamplerInput in;
  in.group_counts = {n / 2, n - n / 2};
  in.group_capacity = {1.0, 3.0};
  SamplerOptions opt;
  opt.seed = 5;
  opt.tolerance = 1e-6;
  return run_sampler(m, in, opt);
}

bool in_box(const Vec3& p, const XyBox& b) { return p.x >= b[0] && p.x <= b[1] && p.y >= b[2] && p.y <= b[3]; }

}  // namespace

TEST(BoxClip, PiecesCarryExactlyTheirMass) {
  const Terrain t;
  const SurfaceMesh m = t.mesh();
  // Cuts through triangles, along grid lines and at the border: the four quadrants add up.
  for (double cx : {0.37, 0.5, 0.0}) {
    const double cy = 0.61;
    double sum = 0;
    for (const XyBox& b : {XyBox{-kInf, cx, -kInf, cy}, XyBox{cx, kInf, -kInf, cy}, XyBox{-kInf, cx, cy, kInf},
                           XyBox{cx, kInf, cy, kInf}})
      sum += box_mass(m, b);
    EXPECT_NEAR(sum, m.total_mass, 1e-13 * m.total_mass) << cx;
  }
  EXPECT_EQ(box_mass(m, {-kInf, kInf, -kInf, kInf}), m.total_mass);
  EXPECT_EQ(box_mass(m, {2, 3, 2, 3}), 0.0);
  // Over a strip x in [a, b] the flat-projected mass of density 1 + 2x is known; the surface is
  // not flat, so compare against the clipped mesh's own total instead, bit for bit.
  const XyBox strip{0.137, 0.4621, 0.05, 0.93};
  const ClippedMesh c = clip_to_box(m, strip);
  const SurfaceMesh cm = from_clip(c);
  EXPECT_EQ(cm.total_mass, box_mass(m, strip));
  EXPECT_EQ(c.parent.size(), c.triangles.size() / 3);
  for (size_t v = 0; v < c.density.size(); ++v) {
    const double x = c.vertices[3 * v], y = c.vertices[3 * v + 1];
    EXPECT_GE(x, strip[0] - 1e-15);
    EXPECT_LE(x, strip[1] + 1e-15);
    EXPECT_GE(y, strip[2] - 1e-15);
    EXPECT_LE(y, strip[3] + 1e-15);
    EXPECT_NEAR(c.density[v], 1 + 2 * x, 1e-14);  // linear density interpolated exactly
  }
  // Neighbouring pieces share their new vertices: one connected surface.
  EXPECT_EQ(vertex_components(c), 1);
}

TEST(BoxClip, RejectsBadBoxes) {
  const SurfaceMesh m = Terrain().mesh();
  EXPECT_THROW(box_mass(m, {0.5, 0.2, 0, 1}), Error);
  EXPECT_THROW(clip_to_box(m, {0, 1, std::nan(""), 1}), Error);
}

// At 300 samples (Jacobi-preconditioned solves) and at 2500 (the multigrid's, on a Laplacian
// with held rows).
class HeldSites : public ::testing::TestWithParam<int32_t> {};
INSTANTIATE_TEST_SUITE_P(Sizes, HeldSites, ::testing::Values(300, 2500));

TEST_P(HeldSites, FreeCellsSolvedAroundHeldWeights) {
  const SurfaceMesh m = Terrain().mesh();
  const SamplerResult r = solved(m, GetParam());
  const std::vector<Vec3> x = positions_of(r.points);
  const int32_t n = (int32_t)x.size();
  // Disturb the weights of the samples in the middle; hold the others.
  std::vector<uint8_t> held(n);
  std::vector<double> w = r.weights;
  const std::vector<double> noise = random_weights(n, 0.3 * 1.0 / n, 9);
  int32_t free_count = 0;
  for (int32_t i = 0; i < n; ++i) {
    held[i] = !in_box(x[i], {0.3, 0.7, 0.3, 0.7});
    if (!held[i]) { w[i] += noise[i]; ++free_count; }
  }
  ASSERT_GT(free_count, 30);
  WeightSolverOptions wo;
  wo.tolerance = 1e-8;
  wo.held = &held;
  RpdResult rpd;
  const WeightSolverStats st = solve_weights(m, x, r.targets, wo, nullptr, w, rpd);
  ASSERT_TRUE(st.converged) << st.max_rel_error;
  for (int32_t i = 0; i < n; ++i) {
    if (held[i]) EXPECT_EQ(w[i], r.weights[i]);
    else EXPECT_NEAR(rpd.mass[i], r.targets[i], 1e-8 * r.targets[i]);
  }
  // A free set whose targets exceed what it owns takes the difference from the held cells.
  std::vector<double> more = r.targets;
  for (int32_t i = 0; i < n; ++i) if (!held[i]) more[i] *= 1.01;
  std::vector<double> w2 = r.weights;
  RpdResult rpd2;
  ASSERT_TRUE(solve_weights(m, x, more, wo, nullptr, w2, rpd2).converged);
  for (int32_t i = 0; i < n; ++i) if (!held[i]) EXPECT_NEAR(rpd2.mass[i], more[i], 1e-8 * more[i]);
}

TEST(WindowSolve, WindowCellsAreTheGlobalCells) {
  const SurfaceMesh m = Terrain().mesh();
  const SamplerResult r = solved(m, 400);
  const std::vector<Vec3> x0 = positions_of(r.points);
  const int32_t n = (int32_t)x0.size();
  const XyBox core{0.3, 0.6, 0.35, 0.7}, halo{0.05, 0.85, 0.1, 0.95};  // halo: > 2 spacings
  const SurfaceMesh window = from_clip(clip_to_box(m, halo));
  // Window sites: the free ones (in the core, moved a little and with their weights off) and
  // the held ones (in the halo), in the order of the global samples.
  std::vector<int32_t> ids;
  std::vector<Vec3> x;
  std::vector<double> w, t;
  std::vector<uint8_t> held;
  const std::vector<double> jitter = random_weights(3 * n, 0.01, 4);
  for (int32_t i = 0; i < n; ++i) {
    if (!in_box(x0[i], halo)) continue;
    const bool free = in_box(x0[i], core);
    ids.push_back(i);
    x.push_back(free ? x0[i] + Vec3(jitter[3 * i], jitter[3 * i + 1], 0) : x0[i]);
    w.push_back(free ? 0.0 : r.weights[i]);
    t.push_back(r.targets[i]);
    held.push_back(!free);
  }
  WindowOptions wo;
  wo.tolerance = 1e-6;
  wo.lloyd_rounds = 2;
  const WindowResult wr = solve_window(window, x, w, t, held, wo);
  EXPECT_LE(wr.max_rel_error, 0.9e-6);
  // Put the window's result back into the global layout and evaluate the whole surface.
  std::vector<Vec3> xg = x0;
  std::vector<double> wg = r.weights;
  for (size_t k = 0; k < ids.size(); ++k) {
    if (held[k]) {
      EXPECT_EQ(wr.weights[k], w[k]);
      EXPECT_EQ(wr.positions[k].x, x[k].x);
    }
    xg[ids[k]] = wr.positions[k];
    wg[ids[k]] = wr.weights[k];
  }
  RpdOptions ro;
  RpdResult global;
  evaluate_rpd(m, xg, wg, ro, global);
  int32_t checked = 0;
  for (size_t k = 0; k < ids.size(); ++k) {
    if (held[k]) continue;
    EXPECT_NEAR(global.mass[ids[k]], wr.masses[k], 1e-10 * t[k]);
    EXPECT_NEAR(global.mass[ids[k]], t[k], 1e-6 * t[k]);
    ++checked;
  }
  EXPECT_GT(checked, 40);
}

// A window over the middle of a regular (no randomness) result: its free samples in hexagonal
// patches, its held ones around them.
struct RegularWindow {
  SurfaceMesh mesh;
  SurfaceMesh window;
  std::vector<Vec3> x;
  std::vector<double> w, t;
  std::vector<uint8_t> held;
  RegularWindow() : mesh(Terrain().mesh()) {
    SamplerInput in;
    in.group_counts = {500};
    SamplerOptions opt;
    opt.seed = 2;
    opt.randomness = false;
    const SamplerResult r = run_sampler(mesh, in, opt);
    const XyBox core{0.3, 0.7, 0.3, 0.7}, halo{0.15, 0.85, 0.15, 0.85};
    window = from_clip(clip_to_box(mesh, halo));
    const std::vector<Vec3> x0 = positions_of(r.points);
    for (size_t i = 0; i < x0.size(); ++i) {
      if (!in_box(x0[i], halo)) continue;
      x.push_back(x0[i]);
      w.push_back(r.weights[i]);
      t.push_back(r.targets[i]);
      held.push_back(!in_box(x0[i], core));
    }
  }
  WindowResult solve(bool randomness, uint64_t seed) const {
    WindowOptions wo;
    wo.lloyd_rounds = 2;
    wo.randomness = randomness;
    wo.seed = seed;
    return solve_window(window, x, w, t, held, wo);
  }
};

TEST(WindowSolve, RandomnessMovesOnlyFreeSamplesAndRepeatsWithItsSeed) {
  const RegularWindow rw;
  const WindowResult plain = rw.solve(false, 0), a = rw.solve(true, 1), again = rw.solve(true, 1), b = rw.solve(true, 2);
  int32_t moved = 0, differs = 0;
  for (size_t k = 0; k < rw.x.size(); ++k) {
    if (rw.held[k]) {
      EXPECT_EQ(a.positions[k].x, rw.x[k].x);
      EXPECT_EQ(a.positions[k].y, rw.x[k].y);
      EXPECT_EQ(a.weights[k], rw.w[k]);
      continue;
    }
    moved += norm(a.positions[k] - plain.positions[k]) > 1e-3;
    differs += norm(a.positions[k] - b.positions[k]) > 1e-3;
    EXPECT_EQ(a.positions[k].x, again.positions[k].x);
    EXPECT_EQ(a.weights[k], again.weights[k]);
  }
  EXPECT_GT(moved, 10);   // the regular patches were perturbed
  EXPECT_GT(differs, 10);  // by the seed's own numbers
  EXPECT_LE(a.max_rel_error, 0.9e-4);
  EXPECT_LE(b.max_rel_error, 0.9e-4);
}

TEST(WindowSolve, ARoundSolveThatStopsShortGoesOnToItsMove) {
  // A free sample moved next to another (as where two tiles met) and one Newton iteration per
  // solve: the round's loose solve stops short of 5%, with no empty cell, and goes on to the
  // Lloyd move, so the error is the final solve's.
  const RegularWindow rw;
  std::vector<Vec3> x = rw.x;
  std::vector<size_t> free;
  for (size_t k = 0; k < x.size(); ++k)
    if (!rw.held[k]) free.push_back(k);
  ASSERT_GE(free.size(), 2u);
  x[free[1]] = x[free[0]] + Vec3(1e-6, 0, 0);
  WindowOptions wo;
  wo.lloyd_rounds = 1;
  wo.max_newton_iterations = 1;
  try {
    solve_window(rw.window, x, rw.w, rw.t, rw.held, wo);
    FAIL() << "one Newton iteration cannot reach the final tolerance";
  } catch (const Error& e) {
    EXPECT_EQ(e.status(), CAPSCATTER_ERROR_NOT_CONVERGED);
    EXPECT_EQ(std::string(e.what()).find("tolerance 0.05"), std::string::npos) << e.what();
  }
}

TEST(WindowSolve, AFreeCellHiddenByAHeavyHeldSiteIsRecovered) {
  // One held site next to the free core gets a weight that hides its nearest free neighbour,
  // also when every free weight is the mean held weight; with the largest held weight every
  // free cell starts non-empty, and the solve converges.
  const RegularWindow rw;
  std::vector<double> w = rw.w;
  size_t h = 0;
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < rw.x.size(); ++i)
    for (size_t j = 0; j < rw.x.size(); ++j)
      if (rw.held[i] && !rw.held[j] && norm(rw.x[i] - rw.x[j]) < best) {
        best = norm(rw.x[i] - rw.x[j]);
        h = i;
      }
  w[h] += 9.0 * best * best;
  auto empty_free_cells = [&](const std::vector<double>& weights) {
    RpdResult rpd;
    evaluate_rpd(rw.window, rw.x, weights, RpdOptions(), rpd);
    int32_t empty = 0;
    for (size_t i = 0; i < rw.x.size(); ++i) empty += !rw.held[i] && !(rpd.mass[i] > 0);
    return empty;
  };
  ASSERT_GT(empty_free_cells(w), 0);
  std::vector<double> mean = w;
  double sum = 0;
  int32_t count = 0;
  for (size_t i = 0; i < w.size(); ++i)
    if (rw.held[i]) { sum += w[i]; ++count; }
  for (size_t i = 0; i < w.size(); ++i)
    if (!rw.held[i]) mean[i] = sum / count;
  ASSERT_GT(empty_free_cells(mean), 0) << "the mean held weight would have recovered it";
  WindowOptions wo;
  wo.lloyd_rounds = 1;
  const WindowResult r = solve_window(rw.window, rw.x, w, rw.t, rw.held, wo);
  EXPECT_LE(r.max_rel_error, 0.9e-4);
  for (size_t i = 0; i < rw.x.size(); ++i)
    if (!rw.held[i]) EXPECT_GT(r.masses[i], 0.0);
}

TEST(WindowSolve, CApiChecksAndWritesNothingOnError) {
  const Terrain t;
  capscatter_mesh* m = nullptr;
  ASSERT_EQ(capscatter_mesh_create(t.a.V.data(), t.a.nv(), t.a.F.data(), t.a.nt(), t.rho.data(), &m), CAPSCATTER_OK);
  const double bad[4] = {0.6, 0.2, 0, 1}, none[4] = {3, 4, 3, 4}, good[4] = {0.2, 0.6, -kInf, kInf};
  capscatter_mesh* c = reinterpret_cast<capscatter_mesh*>(0x1);
  EXPECT_EQ(capscatter_mesh_clip_box(m, bad, &c), CAPSCATTER_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(c, nullptr);
  EXPECT_EQ(capscatter_mesh_clip_box(m, none, &c), CAPSCATTER_ERROR_INVALID_MESH);
  EXPECT_NE(std::string(capscatter_last_error()).find("box"), std::string::npos);
  ASSERT_EQ(capscatter_mesh_clip_box(m, good, &c), CAPSCATTER_OK);
  double mass = -1, clipped_mass = -2;
  ASSERT_EQ(capscatter_mesh_box_mass(m, good, &mass), CAPSCATTER_OK);
  ASSERT_EQ(capscatter_mesh_measure(c, nullptr, &clipped_mass), CAPSCATTER_OK);
  EXPECT_EQ(mass, clipped_mass);
  // locate: a point just above a vertex comes down onto it.
  const double* vtx = &t.a.V[3 * 137];
  const double q[3] = {vtx[0], vtx[1], vtx[2] + 1e-4};
  double pos[3] = {0, 0, 0}, nrm[3] = {0, 0, 0}, uv[2] = {-1, -1};
  int32_t face = -1;
  ASSERT_EQ(capscatter_mesh_locate(m, q, 1, 0, pos, nrm, &face, uv), CAPSCATTER_OK);
  EXPECT_GE(face, 0);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(pos[k], vtx[k], 2e-4);
  EXPECT_GT(nrm[2], 0.9);
  // window_solve: bad held flag, no free sample, bad options; outputs untouched.
  const double sites[6] = {0.3, 0.5, 0.0, 0.5, 0.5, 0.0}, weights[2] = {0, 0}, targets[2] = {0.5 * mass, 0.5 * mass};
  const uint8_t held_bad[2] = {0, 2}, held_all[2] = {1, 1}, held_none[2] = {0, 0};
  double out_w[2] = {7, 7}, err = 7;
  EXPECT_EQ(capscatter_window_solve(c, sites, weights, targets, held_bad, 2, nullptr, nullptr, out_w, nullptr, &err),
            CAPSCATTER_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(capscatter_window_solve(c, sites, weights, targets, held_all, 2, nullptr, nullptr, out_w, nullptr, &err),
            CAPSCATTER_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(capscatter_last_error()).find("no free sample"), std::string::npos);
  capscatter_window_options o;
  capscatter_window_options_defaults(&o);
  o.tolerance = 1.5;
  EXPECT_EQ(capscatter_window_solve(c, sites, weights, targets, held_none, 2, &o, nullptr, out_w, nullptr, &err),
            CAPSCATTER_ERROR_INVALID_ARGUMENT);
  capscatter_window_options_defaults(&o);
  o.randomness = 2;
  EXPECT_EQ(capscatter_window_solve(c, sites, weights, targets, held_none, 2, &o, nullptr, out_w, nullptr, &err),
            CAPSCATTER_ERROR_INVALID_ARGUMENT);
  capscatter_window_options_defaults(&o);
  o.seed = 2147483648ull;
  EXPECT_EQ(capscatter_window_solve(c, sites, weights, targets, held_none, 2, &o, nullptr, out_w, nullptr, &err),
            CAPSCATTER_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(capscatter_last_error()).find("seed"), std::string::npos);
  EXPECT_EQ(out_w[0], 7);
  EXPECT_EQ(err, 7);
  // Two free samples sharing the window's mass: solved, both cells at half of it.
  capscatter_window_options_defaults(&o);
  o.tolerance = 1e-9;
  double out_m[2] = {0, 0};
  ASSERT_EQ(capscatter_window_solve(c, sites, weights, targets, held_none, 2, &o, nullptr, out_w, out_m, &err),
            CAPSCATTER_OK) << capscatter_last_error();
  EXPECT_NEAR(out_m[0], 0.5 * mass, 1e-9 * mass);
  EXPECT_LE(err, 1e-9);
  capscatter_mesh_free(c);
  capscatter_mesh_free(m);
}

// Every point of the surface lies within its owner's reach of it, and within its owner's box
// reach when it lies over the box; the C ABI refuses a box reach without a box.
TEST(RpdReach, BoundsEveryPointOfACellAndOfItsPartOverABox) {
  const Terrain t;
  const SurfaceMesh m = t.mesh();
  const std::vector<Vec3> x = positions_of(solved(m, 120).points);
  const std::vector<double> w = random_weights(x.size(), 0.2 / 120, 3);
  const std::array<double, 4> box{0.25, 0.7, -kInf, 0.4};
  RpdOptions ro;
  ro.want_hessian = false;
  ro.reach_box = &box;
  RpdResult r;
  evaluate_rpd(m, x, w, ro, r);
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int over_box = 0;
  for (int k = 0; k < 4000; ++k) {
    const auto& f = m.faces[k % m.faces.size()];
    double a = unit(rng), b = unit(rng);
    if (a + b > 1) a = 1 - a, b = 1 - b;
    const Vec3 p = m.vertices[f[0]] + a * (m.vertices[f[1]] - m.vertices[f[0]]) + b * (m.vertices[f[2]] - m.vertices[f[0]]);
    int32_t owner = 0;
    double best = norm2(p - x[0]) - w[0];
    for (int32_t i = 1; i < (int32_t)x.size(); ++i) {
      const double pw = norm2(p - x[i]) - w[i];
      if (pw < best) best = pw, owner = i;
    }
    const double d = norm(p - x[owner]);
    EXPECT_LE(d, r.reach[owner] * (1 + 1e-12));
    if (p.x >= box[0] && p.x <= box[1] && p.y <= box[3]) {
      ++over_box;
      EXPECT_LE(d, r.box_reach[owner] * (1 + 1e-12));
    }
  }
  EXPECT_GT(over_box, 500);
  for (size_t i = 0; i < r.reach.size(); ++i) EXPECT_LE(r.box_reach[i], r.reach[i] * (1 + 1e-12));
  // With a clip cache, a box is refused; so is a box reach without a box in the C ABI.
  RpdClipCache cache;
  ro.clip_cache = &cache;
  EXPECT_THROW(evaluate_rpd(m, x, w, ro, r), Error);
  capscatter_mesh* cm = nullptr;
  ASSERT_EQ(capscatter_mesh_create(t.a.V.data(), t.a.nv(), t.a.F.data(), t.a.nt(), t.rho.data(), &cm), CAPSCATTER_OK);
  double reach[2] = {7, 7}, box_reach[2] = {7, 7};
  const double sites[6] = {0.3, 0.5, 0.0, 0.6, 0.5, 0.0};
  EXPECT_EQ(capscatter_rpd_reach(cm, sites, nullptr, 2, nullptr, nullptr, reach, box_reach),
            CAPSCATTER_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(reach[0], 7);
  ASSERT_EQ(capscatter_rpd_reach(cm, sites, nullptr, 2, nullptr, box.data(), reach, box_reach), CAPSCATTER_OK);
  EXPECT_GT(reach[0], 0.3);
  EXPECT_LE(box_reach[0], reach[0]);
  capscatter_mesh_free(cm);
}
