// test_live.cpp — local updates after a local change: the RPD's clip cache and the warm start
// after a brush stroke on the density (the add-on's Live mode).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <string>

#include "diagram/power_triangulation.h"
#include "diagram/restricted_power_diagram.h"
#include "geometry/surface_mesh.h"
#include "sampling/sampler.h"
#include "test_meshes.h"

using namespace capscatter;
using namespace capscatter_test;

namespace {

// The unit square, n x n quads, displaced into a terrain (every site set is then truly 3D).
Arrays terrain(int n) {
  Arrays a = grid_square(n);
  for (int32_t v = 0; v < a.nv(); ++v) {
    const double x = a.V[3 * v], y = a.V[3 * v + 1];
    a.V[3 * v + 2] = 0.04 * std::sin(7 * x + 1) * std::cos(5 * y) + 0.01 * std::sin(23 * x * y);
  }
  return a;
}

template <class A, class B>
bool same_bytes(const A& a, const B& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0);
}

// Every output of two evaluations, bit for bit.
void expect_same_bits(const RpdResult& a, const RpdResult& b) {
  ASSERT_EQ(a.n, b.n);
  EXPECT_TRUE(same_bytes(a.adj_offset, b.adj_offset));
  EXPECT_TRUE(same_bytes(a.adj_index, b.adj_index));
  EXPECT_TRUE(same_bytes(a.mass, b.mass));
  EXPECT_TRUE(same_bytes(a.moment, b.moment));
  EXPECT_TRUE(same_bytes(a.energy, b.energy));
  EXPECT_TRUE(same_bytes(a.coupling, b.coupling));
  EXPECT_TRUE(same_bytes(a.coupling_moment, b.coupling_moment));
  EXPECT_TRUE(same_bytes(a.boundary_length, b.boundary_length));
  EXPECT_TRUE(same_bytes(a.valence, b.valence));
  EXPECT_TRUE(same_bytes(a.hidden, b.hidden));
}

// The indices of the sites within `radius` of (cx, cy) in the plane.
std::vector<size_t> sites_near(const std::vector<Vec3>& x, double cx, double cy, double radius) {
  std::vector<size_t> out;
  for (size_t i = 0; i < x.size(); ++i)
    if (std::hypot(x[i].x - cx, x[i].y - cy) < radius) out.push_back(i);
  return out;
}

}  // namespace

// A sequence of evaluations through one clip cache gives, after every change, the bits of an
// evaluation from scratch, for 1 and 2 threads; after a local change it keeps most chunks.
TEST(RpdClipCache, LocalChangesGiveTheBitsOfAFullPass) {
  const SurfaceMesh m = build(terrain(64));  // 8192 triangles: 16 chunks
  std::vector<Vec3> x = random_surface_points(m, 1500, 21);
  std::vector<double> w = random_weights(x.size(), 1e-5, 4);
  for (int threads : {1, 2}) {
    RpdClipCache clips;
    PowerTriangulationCache triangulations;
    RpdOptions o;
    o.threads = threads;
    o.want_moment_derivative = true;
    o.triangulation_cache = &triangulations;
    o.clip_cache = &clips;
    auto check = [&](const std::vector<Vec3>& sites, const std::vector<double>& weights, const RpdOptions& opt) {
      RpdResult cached, fresh;
      evaluate_rpd(m, sites, weights, opt, cached);
      RpdOptions plain = opt;
      plain.clip_cache = nullptr;
      plain.triangulation_cache = nullptr;
      evaluate_rpd(m, sites, weights, plain, fresh);
      expect_same_bits(cached, fresh);
    };
    std::vector<Vec3> xs = x;
    std::vector<double> ws = w;
    check(xs, ws, o);
    EXPECT_EQ(clips.chunks_kept, 0);
    const int64_t all = clips.chunks_clipped;
    // Nothing changed: every chunk kept.
    check(xs, ws, o);
    EXPECT_EQ(clips.chunks_clipped, all);
    EXPECT_EQ(clips.chunks_kept, all);
    // A few sites moved and re-weighted near one corner (new rows there, renumbered slots
    // everywhere after them), and weights changed near another.
    std::mt19937_64 rng(7);
    std::normal_distribution<double> N(0.0, 0.01);
    for (size_t i : sites_near(xs, 0.2, 0.25, 0.08)) {
      xs[i] = xs[i] + Vec3(N(rng), N(rng), 0.0);
      ws[i] += 2e-5;
    }
    for (size_t i : sites_near(xs, 0.8, 0.7, 0.05)) ws[i] -= 1e-5;
    int64_t clipped = clips.chunks_clipped, kept = clips.chunks_kept;
    check(xs, ws, o);
    EXPECT_GT(clips.chunks_kept - kept, all / 2) << "a local change keeps most chunks";
    EXPECT_GT(clips.chunks_clipped - clipped, 0);
    // A site removed from its place entirely (jumps across the surface).
    xs[11] = xs[1200];
    xs[11].x += 1e-3;
    check(xs, ws, o);
    // Every weight changed: every chunk clipped again.
    for (double& wi : ws) wi *= 1.01;
    clipped = clips.chunks_clipped;
    check(xs, ws, o);
    EXPECT_EQ(clips.chunks_clipped - clipped, all);
    // Other outputs asked for: clipped again, whatever changed.
    RpdOptions energy = o;
    energy.want_energy = true;
    clipped = clips.chunks_clipped;
    check(xs, ws, energy);
    EXPECT_EQ(clips.chunks_clipped - clipped, all);
    check(xs, ws, energy);
    // No weights (all zero) after weights: a change everywhere.
    check(xs, {}, o);
  }
}

// Live painting: a located warm start after a local brush stroke on the density re-clips only
// around the stroke in its rounds, keeps the samples away from it exactly, and still ends with
// every cell of an independent evaluation within the tolerance, none empty, with the same bytes
// for 1 and 2 threads.
TEST(RpdClipCache, WarmStartAfterAStrokeIsLocalAndExact) {
  const Arrays a = terrain(48);
  const SurfaceMesh before = build(a);
  SamplerInput cold;
  cold.group_counts = {1200};
  SamplerOptions o;
  o.seed = 5;
  const SamplerResult base = run_sampler(before, cold, o);
  // The dab: density x (1 - 0.5 (1 - (r/R)^2)^2) within R = 0.1 of (0.3, 0.6).
  std::vector<double> rho(a.nv());
  for (int32_t v = 0; v < a.nv(); ++v) {
    const double r = std::hypot(a.V[3 * v] - 0.3, a.V[3 * v + 1] - 0.6) / 0.1;
    rho[v] = r < 1 ? 1 - 0.5 * (1 - r * r) * (1 - r * r) : 1.0;
  }
  const SurfaceMesh after = build(a, &rho);
  SamplerInput warm = cold;
  for (const SurfacePoint& p : base.points) {
    warm.init_positions.push_back(p.position);
    warm.init_faces.push_back(p.face);
    warm.init_uv.insert(warm.init_uv.end(), {p.u, p.v});
  }
  warm.init_weights = base.weights;
  warm.init_groups = base.groups;
  SamplerResult r[2];
  for (int threads : {1, 2}) {
    SamplerOptions ot = o;
    ot.threads = threads;
    r[threads - 1] = run_sampler(after, warm, ot);
  }
  const SamplerResult& res = r[0];
  ASSERT_EQ(res.points.size(), base.points.size());
  for (size_t i = 0; i < res.points.size(); ++i) {
    ASSERT_TRUE(same_bytes(std::vector<Vec3>{res.points[i].position}, std::vector<Vec3>{r[1].points[i].position}));
    const double d = std::hypot(base.points[i].position.x - 0.3, base.points[i].position.y - 0.6);
    if (d > 0.25) EXPECT_TRUE(same_bytes(std::vector<Vec3>{res.points[i].position},
                                         std::vector<Vec3>{base.points[i].position})) << i;
  }
  EXPECT_TRUE(same_bytes(res.weights, r[1].weights));
  EXPECT_TRUE(same_bytes(res.masses, r[1].masses));
  EXPECT_EQ(res.stats_json.substr(0, res.stats_json.find("time_seconds")),
            r[1].stats_json.substr(0, r[1].stats_json.find("time_seconds")));
  // Independent evaluation of the result.
  std::vector<Vec3> x;
  for (const SurfacePoint& p : res.points) x.push_back(p.position);
  RpdResult check;
  evaluate_rpd(after, x, res.weights, RpdOptions(), check);
  for (size_t i = 0; i < x.size(); ++i) {
    ASSERT_GT(check.mass[i], 0) << i;
    EXPECT_LE(std::abs(check.mass[i] - res.targets[i]) / res.targets[i], o.tolerance) << i;
  }
  auto stat = [&](const std::string& key) {
    const size_t at = res.stats_json.find("\"" + key + "\": ");
    EXPECT_NE(at, std::string::npos) << key;
    return at == std::string::npos ? -1.0 : std::stod(res.stats_json.substr(at + key.size() + 4));
  };
  EXPECT_GT(stat("warm_relaxed_samples"), 0) << "the stroke is large enough to move samples";
  EXPECT_GT(stat("chunks_kept"), 0) << "the rounds re-clip only around the stroke";
}

// A few sites moved (and re-weighted) in the cached triangulation give the rows of a rebuild;
// so does a site moved onto another one's place (then rebuilt), and many moved sites. A moved
// triangulation is never repaired by flips (whether they succeed depends on its layout).
TEST(PowerTriangulationCache, MovingAFewSitesGivesTheRowsOfARebuild) {
  const SurfaceMesh m = build(terrain(32));
  std::vector<Vec3> x = random_surface_points(m, 2000, 8);
  std::vector<double> w = random_weights(x.size(), 1e-5, 9);
  PowerTriangulationCache cache;
  auto expect_rebuild_rows = [&](const std::vector<Vec3>& sites, const std::vector<double>& weights) {
    const PowerTriangulation& cached = build_power_triangulation(sites, weights, 0, cache);
    PowerTriangulationCache fresh_cache;
    const PowerTriangulation& fresh = build_power_triangulation(sites, weights, 0, fresh_cache);
    EXPECT_TRUE(same_bytes(cached.adj_offset, fresh.adj_offset));
    EXPECT_TRUE(same_bytes(cached.adj_index, fresh.adj_index));
    EXPECT_TRUE(same_bytes(cached.hidden, fresh.hidden));
    EXPECT_TRUE(same_bytes(cached.morton_order, fresh.morton_order));
    EXPECT_TRUE(same_bytes(cached.morton_key, fresh.morton_key));
  };
  expect_rebuild_rows(x, w);
  EXPECT_EQ(cache.builds, 1);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> N(0.0, 0.01);
  for (size_t i : sites_near(x, 0.5, 0.5, 0.06)) {
    x[i] = x[i] + Vec3(N(rng), N(rng), 0.0);
    w[i] += 3e-6;
  }
  for (size_t i : sites_near(x, 0.1, 0.9, 0.04)) w[i] -= 2e-6;  // weights only
  expect_rebuild_rows(x, w);
  EXPECT_EQ(cache.builds, 1);
  EXPECT_EQ(cache.moves, 1);
  // Again, now from a triangulation that passed the full certificate: only the cells around the
  // moved sites are tested and only their vertices' rows rebuilt.
  for (size_t i : sites_near(x, 0.52, 0.47, 0.05)) x[i] = x[i] + Vec3(N(rng), N(rng), 0.0);
  for (size_t i : sites_near(x, 0.8, 0.2, 0.03)) w[i] += 1e-6;
  expect_rebuild_rows(x, w);
  EXPECT_EQ(cache.builds, 1);
  EXPECT_EQ(cache.moves, 2);
  // New weights that leave a few facets non-regular: a triangulation CGAL built is repaired by
  // flips, one with moved sites (laid out by memory addresses) is rebuilt instead.
  std::vector<double> w2 = w;
  for (size_t i = 0; i < x.size(); ++i) w2[i] += 4e-6 * double((i * 7919) % 13) / 13.0;
  {
    PowerTriangulationCache built;
    build_power_triangulation(x, w, 0, built);
    build_power_triangulation(x, w2, 0, built);
    ASSERT_EQ(built.repairs, 1) << "the weights must leave a few facets to flip";
  }
  expect_rebuild_rows(x, w2);
  EXPECT_EQ(cache.builds, 2);
  EXPECT_EQ(cache.repairs, 0);
  x[5] = x[6];  // onto another site: one of them is hidden, never moved in
  expect_rebuild_rows(x, w);
  EXPECT_EQ(cache.builds, 3);
  x[5].x += 1e-3;
  expect_rebuild_rows(x, w);  // (the last build had a hidden site: rebuilt again)
  EXPECT_EQ(cache.builds, 4);
  for (size_t i = 0; i < x.size(); i += 3) x[i].y += 1e-4;  // a third of them
  expect_rebuild_rows(x, w);
  EXPECT_EQ(cache.builds, 5);
  EXPECT_EQ(cache.moves, 2);
}
