// test_golden.cpp — golden outputs: the sampler's and the diagram's output bytes on fixed meshes,
// seeds and thread counts, hashed against committed values.
//
// A refactoring must not change a single output bit; these tests say when one does. Each case
// hashes every output of a run (positions, triangles, barycentrics, normals, weights, targets,
// masses, groups, and the stats JSON without its timings) with FNV-1a over the raw bytes, and
// must give the committed hash for 1 and for 2 threads. The hashes belong to this platform's
// compiler and libm (Debian 12, GCC, x86-64); a deliberate change of the results (a new
// algorithm, another constant) updates them in the same commit, which says why.
#include <gtest/gtest.h>

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <regex>
#include <string>
#include <vector>

#include "diagram/power_triangulation.h"
#include "diagram/restricted_power_diagram.h"
#include "geometry/surface_mesh.h"
#include "sampling/sampler.h"
#include "solver/weight_solver.h"
#include "test_meshes.h"

using namespace capscatter;
using capscatter_test::Arrays;

namespace {

// FNV-1a, 64 bits, over the bytes of everything added.
class Hash {
 public:
  void bytes(const void* data, size_t size) {
    const unsigned char* p = static_cast<const unsigned char*>(data);
    for (size_t k = 0; k < size; ++k) h_ = (h_ ^ p[k]) * 0x100000001b3ull;
  }
  template <class T>
  void add(const T& x) { bytes(&x, sizeof x); }
  void add(const Vec3& p) { add(p.x); add(p.y); add(p.z); }
  template <class T>
  void add_all(const T& range) {
    const uint64_t count = static_cast<uint64_t>(range.size());
    add(count);
    for (const auto& x : range) add(x);
  }
  void add_string(const std::string& s) { add_all(s); }
  std::string hex() const {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016" PRIx64, h_);
    return buf;
  }

 private:
  uint64_t h_ = 0xcbf29ce484222325ull;
};

// The stats JSON without "time_seconds": {...} (wall-clock figures differ from run to run).
std::string stats_without_timings(const std::string& json) {
  static const std::regex timings("\"time_seconds\": \\{[^}]*\\}, ");
  const std::string out = std::regex_replace(json, timings, "");
  EXPECT_NE(out, json) << "the stats JSON has no time_seconds object";
  return out;
}

std::string hash_of(const SamplerResult& r) {
  Hash h;
  h.add(static_cast<uint64_t>(r.points.size()));
  for (const SurfacePoint& p : r.points) {
    h.add(p.position);
    h.add(p.face);
    h.add(p.u);
    h.add(p.v);
    h.add(p.normal);
  }
  h.add_all(r.weights);
  h.add_all(r.targets);
  h.add_all(r.masses);
  h.add_all(r.groups);
  h.add_string(stats_without_timings(r.stats_json));
  return h.hex();
}

std::string hash_of(const RpdResult& r) {
  Hash h;
  h.add(r.n);
  h.add_all(r.mass);
  h.add_all(r.moment);
  h.add_all(r.energy);
  h.add_all(r.hidden);
  h.add_all(r.adj_offset);
  h.add_all(r.adj_index);
  h.add_all(r.coupling);
  h.add_all(r.coupling_moment);
  h.add_all(r.boundary_length);
  h.add_all(r.valence);
  return h.hex();
}

// Two meshes side by side as one (several components).
Arrays disjoint_union(const Arrays& a, const Arrays& b, const capscatter::Vec3& shift, double scale) {
  Arrays ab = a;
  const int32_t off = a.nv();
  for (int32_t v = 0; v < b.nv(); ++v) {
    ab.V.push_back(scale * b.V[3 * v] + shift.x);
    ab.V.push_back(scale * b.V[3 * v + 1] + shift.y);
    ab.V.push_back(scale * b.V[3 * v + 2] + shift.z);
  }
  for (int32_t idx : b.F) ab.F.push_back(idx + off);
  return ab;
}

// A smooth positive density on the vertices of `a`, with a factor `edit` where z > z_edit.
std::vector<double> wavy_density(const Arrays& a, double edit = 1.0, double z_edit = 2.0) {
  std::vector<double> rho(a.nv());
  for (int32_t v = 0; v < a.nv(); ++v) {
    const double x = a.V[3 * v], y = a.V[3 * v + 1], z = a.V[3 * v + 2];
    rho[v] = (1.2 + std::sin(3 * x) * std::cos(2 * y)) * (z > z_edit ? edit : 1.0);
  }
  return rho;
}

SamplerResult sample(const SurfaceMesh& mesh, const SamplerInput& input, SamplerOptions options,
                     int threads) {
  options.threads = threads;
  return run_sampler(mesh, input, options);
}

// Runs `run(threads)` for 1 and 2 threads; both must hash to `expected`.
template <class Run>
void expect_golden(const char* expected, Run run) {
  for (int threads : {1, 2}) EXPECT_EQ(run(threads), expected) << "threads " << threads;
}

SamplerInput counts(std::vector<int32_t> c, std::vector<double> capacity = {}) {
  SamplerInput in;
  in.group_counts = std::move(c);
  in.group_capacity = std::move(capacity);
  return in;
}

// The warm-start input of a previous result (positions, weights, groups; triangles if `located`).
SamplerInput warm_input(const SamplerInput& cold, const SamplerResult& r, bool located) {
  SamplerInput in = cold;
  for (const SurfacePoint& p : r.points) {
    in.init_positions.push_back(p.position);
    if (located) {
      in.init_faces.push_back(p.face);
      in.init_uv.insert(in.init_uv.end(), {p.u, p.v});
    }
  }
  in.init_weights = r.weights;
  in.init_groups = r.groups;
  return in;
}

SamplerOptions seeded(uint64_t seed) {
  SamplerOptions o;
  o.seed = seed;
  return o;
}

}  // namespace

TEST(Golden, SphereUniform) {
  const SurfaceMesh mesh = capscatter_test::build(capscatter_test::icosphere(3));
  expect_golden("57eb4d82982396d2", [&](int t) { return hash_of(sample(mesh, counts({200}), seeded(7), t)); });
}

TEST(Golden, PlaneWithDensityAndCapacityGroups) {
  const Arrays a = capscatter_test::grid_square(16);
  const std::vector<double> rho = wavy_density(a);
  const SurfaceMesh mesh = capscatter_test::build(a, &rho);
  SamplerOptions o = seeded(3);
  o.tolerance = 1e-7;
  expect_golden("6e454fbb0499b94c",
                [&](int t) { return hash_of(sample(mesh, counts({30, 90, 60}, {4, 1, 2}), o, t)); });
}

TEST(Golden, RegularRoundsWithoutRandomness) {
  const SurfaceMesh mesh = capscatter_test::build(capscatter_test::icosphere(2));
  SamplerOptions o = seeded(11);
  o.randomness = false;
  o.max_rounds = 8;
  expect_golden("ac391cfa30e883f1", [&](int t) { return hash_of(sample(mesh, counts({80}), o, t)); });
}

TEST(Golden, PaperScheduleResetsWeights) {
  const SurfaceMesh mesh = capscatter_test::build(capscatter_test::icosphere(2));
  SamplerOptions o = seeded(5);
  o.warm_start_weights = false;
  o.max_rounds = 4;
  expect_golden("b3ec859494a9b42d", [&](int t) { return hash_of(sample(mesh, counts({60, 20}, {1, 3}), o, t)); });
}

TEST(Golden, TwoComponents) {
  const Arrays a = capscatter_test::icosphere(2);
  const SurfaceMesh mesh = capscatter_test::build(disjoint_union(a, a, {4, 0, 0}, 0.6));
  expect_golden("416589b3269b4867", [&](int t) { return hash_of(sample(mesh, counts({101}), seeded(2), t)); });
}

// Warm starts from a fixed cold run: unchanged, a small density edit (weights only), a large
// one (combined rounds on the affected samples), and located samples (face, u, v).
TEST(Golden, WarmStarts) {
  const Arrays a = capscatter_test::icosphere(3);
  const std::vector<double> rho = wavy_density(a), small_edit = wavy_density(a, 1.05, 0.6),
                            large_edit = wavy_density(a, 2.0, 0.3);
  const SurfaceMesh mesh = capscatter_test::build(a, &rho), mesh_small = capscatter_test::build(a, &small_edit),
                    mesh_large = capscatter_test::build(a, &large_edit);
  const SamplerInput cold = counts({150, 50}, {1, 2});
  const SamplerResult base = sample(mesh, cold, seeded(9), 1);
  EXPECT_EQ(hash_of(base), "2d1ccd512bf15e38");
  expect_golden("a7f96d9e1c5b007c",
                [&](int t) { return hash_of(sample(mesh, warm_input(cold, base, false), seeded(9), t)); });
  expect_golden("b22f574c3ad028b7",
                [&](int t) { return hash_of(sample(mesh_small, warm_input(cold, base, false), seeded(9), t)); });
  expect_golden("ce7206b92cbb2543",
                [&](int t) { return hash_of(sample(mesh_large, warm_input(cold, base, true), seeded(9), t)); });
  // Two samples at the same place: the weight solver's recovery separates them.
  SamplerInput duplicate = warm_input(cold, base, false);
  duplicate.init_positions[5] = duplicate.init_positions[6];
  expect_golden("5d0a5847a437df69", [&](int t) { return hash_of(sample(mesh, duplicate, seeded(9), t)); });
}

// No round at all: the randomness improvement looks at a diagram of its own.
TEST(Golden, NoRounds) {
  const SurfaceMesh mesh = capscatter_test::build(capscatter_test::icosphere(2));
  SamplerOptions o = seeded(4);
  o.max_rounds = 0;
  expect_golden("298e8b664488f40c", [&](int t) { return hash_of(sample(mesh, counts({70}), o, t)); });
}

// Two parallel sheets closer than the spacing: 3D power cells reach across.
TEST(Golden, ThinSheets) {
  const capscatter_test::Arrays a = capscatter_test::grid_square(12);
  const SurfaceMesh mesh = capscatter_test::build(disjoint_union(a, a, {0, 0, 0.02}, 1.0));
  expect_golden("911c5abe91f160ab", [&](int t) { return hash_of(sample(mesh, counts({300}), seeded(6), t)); });
}

// One diagram with every output asked for (masses, moments, energies, couplings and their
// moments), random weights, a density and two components.
TEST(Golden, RestrictedPowerDiagram) {
  const Arrays a = capscatter_test::icosphere(3);
  const Arrays ab = disjoint_union(a, a, {2.5, 0, 0}, 0.5);
  const std::vector<double> rho = wavy_density(ab);
  const SurfaceMesh mesh = capscatter_test::build(ab, &rho);
  const std::vector<Vec3> sites = capscatter_test::random_surface_points(mesh, 300, 21);
  const std::vector<double> weights = capscatter_test::random_weights(sites.size(), 0.01, 22);
  expect_golden("058adb81f9032f79", [&](int t) {
    RpdOptions o;
    o.threads = t;
    o.want_energy = true;
    o.want_moment_derivative = true;
    RpdResult r;
    evaluate_rpd(mesh, sites, weights, o, r);
    return hash_of(r);
  });
}

// The weight solver alone, on two components (merge steps) with the triangulation cache.
TEST(Golden, WeightSolver) {
  const Arrays a = capscatter_test::icosphere(3);
  const Arrays b = disjoint_union(Arrays(), a, {4, 0, 0}, 0.6);
  const SurfaceMesh mesh = capscatter_test::build(disjoint_union(a, a, {4, 0, 0}, 0.6));
  // 150 sites, 40 of them on the small sphere, whose share of the mass is 0.36 / 1.36 = 39.7 sites.
  std::vector<Vec3> sites = capscatter_test::random_surface_points(capscatter_test::build(a), 110, 31);
  for (const Vec3& p : capscatter_test::random_surface_points(capscatter_test::build(b), 40, 32)) sites.push_back(p);
  std::vector<double> targets(sites.size(), mesh.total_mass / sites.size());
  expect_golden("ba6300d7f0b4d35e", [&](int t) {
    PowerTriangulationCache cache;
    WeightSolverOptions o;
    o.tolerance = 1e-9;
    o.threads = t;
    o.triangulation_cache = &cache;
    std::vector<double> weights;
    RpdResult rpd;
    const WeightSolverStats st = solve_weights(mesh, sites, targets, o, nullptr, weights, rpd);
    EXPECT_TRUE(st.converged);
    EXPECT_GT(st.component_merges, 0);
    Hash h;
    h.add_all(weights);
    h.add(st.iterations);
    h.add(st.evaluations);
    h.add(st.component_merges);
    h.add(st.max_rel_error);
    h.add_string(hash_of(rpd));
    return h.hex();
  });
}
