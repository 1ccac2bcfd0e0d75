// sampler.cpp — Algorithm 1 of Zhang et al. 2016 with capacity groups and warm start.
//
// A run validates its request (validate), then SamplerRun goes through the phases, one method
// each: initialisation (cold: random per group and Lloyd steps, paper 4.1; warm: the previous
// layout), rounds (combined rounds, solver/combined_round.h; the paper's schedule; or a few
// masked rounds of a warm start), the randomness improvement (paper 4.4), the final weight
// solve, and the result with its statistics.
//
// Implementation notes
//  * Budget. One RPD evaluation is the unit of cost. Each round of Algorithm 1 (weights, then
//    positions) costs ONE evaluation (combined_round.h says how), and exact capacities come from
//    the damped Newton (weight_solver.h) at the end only. The rounds' trust region (bisector
//    moves <= trust/2 site distances) starts at 0.5, doubles after every round whose evaluation
//    has no empty cell, up to 1, and drops to a quarter after one with an empty cell, which
//    also sends W back to 0. The paper resets W to 0 and solves it fully in every round (kept
//    behind warm_start_weights = false for comparison).
//  * Rounds stop when the RMS Lloyd displacement drops below a fraction of the mean spacing (a
//    scale-free form of the paper's delta_x test) or after max_rounds. The CCVT the rounds
//    converge to is regular (mostly hexagonal patches), and the randomness improvement exists
//    to break that regularity, so with it the rounds stop early (2% of the spacing, at most 12
//    rounds) instead of spending evaluations on regularity that is then undone. Without it the
//    user asks for the CCVT itself: 0.25% of the spacing, at most 60 rounds.
//  * Initialization (paper 4.1): each group is drawn separately, density-proportionally. Counts
//    are apportioned to the connected components of the mesh by largest remainder on their
//    mass, so every component starts with the right number of cells up to one; the weight
//    solver then moves the remaining fraction of a cell across (see weight_solver.cpp).
//  * Randomness improvement (paper 4.4, randomness.h) perturbs the regular regions by a
//    Gaussian of 0.3 local spacings, rejecting moves closer than 0.7 local spacings to another
//    sample (this keeps delta_min), then Newton restores exact capacities without moving the
//    samples (a Lloyd step would recrystallize them).
//  * Separation (our addition, part of the randomness improvement). 3D power cells of a part
//    thinner than the spacing (legs, antlers, sheet-like features) take area from both sides,
//    and the early-stopped rounds leave a few close pairs elsewhere. Up to six passes move
//    every sample closer than 0.75 local spacings to another one to the best of a repulsion
//    push and 4 Gaussian tangent tries, if that is farther from everyone than where it is; the
//    final Newton absorbs the moves (no extra evaluation). Pairs across a sheet thinner than
//    the spacing can stay closer: there 3D distance is not surface distance.
//  * Warm start: see SamplerRun::warm_rounds. Randomness is not re-applied.
//  * Feature curves (paper 5, "Feature Preserving"; sampling/feature_constraint.h): corners are
//    pinned after the initialisation; every round projects the samples whose cells the curves
//    cross onto them right after its Lloyd move; before the final solve, two Lloyd steps of the
//    samples whose cells the curves cross, constrained to the curves (settle_features), put back
//    the samples the randomness improvement moved off or along them (and keep them the corner
//    clearance of feature_constraint.h away from the corners, and spread evenly along them:
//    FeatureConstraint::even_out; between the two, the separation moves the samples off the
//    curves away from those the first step put on them), and the final solve then makes
//    the capacities exact for those positions. When it stalls, up to kFeatureRepairs
//    Lloyd steps of all samples (constrained) and solves follow (repair_features says why),
//    repair k with the corner clearance grown by kRepairClearanceGrowth k (at most 1.33
//    spacings after 3, under the 1.6 a gap along a curve may reach).
//  * Determinism: all random draws happen sequentially from seeded streams; parallel parts
//    (RPD, projection, Lloyd) write per-site outputs only.
//  The measurements behind these choices are in bench/README.md ("Design measurements").
#include "sampling/sampler.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <numeric>
#include <thread>

#include "base/error.h"
#include "base/json.h"
#include "base/parallel.h"
#include "base/trace.h"
#include "base/union_find.h"
#include "diagram/power_triangulation.h"
#include "diagram/restricted_power_diagram.h"
#include "sampling/feature_constraint.h"
#include "sampling/randomness.h"
#include "solver/combined_round.h"
#include "solver/position_relaxation.h"
#include "solver/weight_solver.h"

namespace capscatter {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

constexpr double kRoundTolerance = 5e-2;      // Newton tolerance of the paper-schedule solves
constexpr double kRecoveryTolerance = 0.2;    // damped solve after an empty cell at W = 0...
constexpr int kRecoveryIterations = 3;        // ...capped: the rounds finish the job
constexpr double kInitialTrust = 0.5;         // combined rounds: bisector moves <= trust/2 spacings...
constexpr double kMaxTrust = 1;               // ...doubled after every good round up to this
constexpr double kFinalToleranceFactor = 0.9;  // final solve target / requested tolerance
constexpr double kRoundMoveStop = 0.02;       // stop rounds: RMS move < this * spacing...
constexpr double kRoundMoveStopRegular = 0.0025;  // ...without the randomness improvement
constexpr int kAutoRounds = 12;               // automatic max_rounds...
constexpr int kAutoRoundsRegular = 60;        // ...without the randomness improvement
constexpr double kLocalProjectionReach = 0.1;  // local closest points within this * spacing (surface_projection.h)
constexpr double kWarmKeepLayout = 0.1;       // warm start: weights only below this max error
constexpr double kWarmMaxOffset = 1.0;        // warm start: spacings a sample may lie off the surface
constexpr double kWarmErrorThreshold = 1e-2;  // warm start: else relax cells off by more than this
constexpr int kWarmRounds = 3;
constexpr int kSettleSteps = 2;               // feature curves: Lloyd steps along them at the end
constexpr int kFeatureRepairs = 3;           // feature curves: Lloyd steps after a stalled final solve...
constexpr double kStallStep = 1e-4;           // ...stalled: a Newton step shorter than this accepted
constexpr double kRepairClearanceGrowth = 0.3;  // ...repair k keeps the corner clearance times 1 + 0.3 k

// Connected components of the massive triangles (sharing a vertex) with per-component mass CDF.
struct MeshComponents {
  int32_t count = 0;
  std::vector<double> mass;                  // [count]
  std::vector<std::vector<int32_t>> faces;   // [count] massive faces
  std::vector<std::vector<double>> cdf;      // [count] cumulative face mass
};

MeshComponents mesh_components(const SurfaceMesh& mesh) {
  UnionFind sets((int32_t)mesh.vertices.size());
  for (size_t f = 0; f < mesh.faces.size(); ++f)
    if (mesh.face_mass[f] > 0 && mesh.face_area[f] > 0) {
      sets.unite(mesh.faces[f][0], mesh.faces[f][1]);
      sets.unite(mesh.faces[f][0], mesh.faces[f][2]);
    }
  MeshComponents mc;
  std::vector<int32_t> label(mesh.vertices.size(), -1);
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    if (!(mesh.face_mass[f] > 0 && mesh.face_area[f] > 0)) continue;
    const int32_t r = sets.find(mesh.faces[f][0]);
    if (label[r] < 0) {
      label[r] = mc.count++;
      mc.mass.push_back(0);
      mc.faces.emplace_back();
      mc.cdf.emplace_back();
    }
    const int32_t c = label[r];
    mc.mass[c] += mesh.face_mass[f];
    mc.faces[c].push_back((int32_t)f);
    mc.cdf[c].push_back(mc.mass[c]);
  }
  return mc;
}

// Largest-remainder apportionment of `count` items proportionally to `share` (ties: lower index).
std::vector<int64_t> apportion(int64_t count, const std::vector<double>& share) {
  const double total = std::accumulate(share.begin(), share.end(), 0.0);
  if (!(std::isfinite(total) && total > 0))
    fail(CAPSCATTER_ERROR_INTERNAL, "apportionment over a total share of " + json_number(total));
  std::vector<int64_t> out(share.size());
  std::vector<std::pair<double, size_t>> rem;
  int64_t used = 0;
  for (size_t k = 0; k < share.size(); ++k) {
    const double exact = std::min<double>(count, count * share[k] / total);
    out[k] = (int64_t)std::floor(exact);
    used += out[k];
    rem.emplace_back(-(exact - out[k]), k);
  }
  std::sort(rem.begin(), rem.end());
  for (size_t r = 0; used < count; ++r, ++used) ++out[rem[r % rem.size()].second];
  return out;
}

// A random point of component c, with probability proportional to density (paper 4.1).
SurfacePoint random_point(const SurfaceMesh& mesh, const SurfaceProjector& proj,
                          const MeshComponents& mc, int32_t c, Rng& rng) {
  const auto& cdf = mc.cdf[c];
  for (;;) {
    const double x = rng.uniform() * cdf.back();
    size_t k = std::upper_bound(cdf.begin(), cdf.end(), x) - cdf.begin();
    if (k >= cdf.size()) k = cdf.size() - 1;
    const int32_t f = mc.faces[c][k];
    // Uniform in the triangle (square-root parametrization), then rejection on the linear
    // density so that the draw follows rho inside the triangle too.
    const double s = std::sqrt(rng.uniform()), r = rng.uniform();
    const double u = s * (1 - r), v = s * r;
    if (!mesh.uniform_density) {
      const auto& t = mesh.faces[f];
      const double rmax = std::max({mesh.density[t[0]], mesh.density[t[1]], mesh.density[t[2]]});
      if (rng.uniform() * rmax >= density_at(mesh, f, u, v)) continue;
    }
    return proj.at(f, u, v);
  }
}

// Warm start: every initial position on the surface, from its (face, u, v) when that
// reproduces it (no search: a touch-up re-run needs no search tree), else projected.
// A position farther than kWarmMaxOffset spacings from the surface is refused: the layout is
// another surface's, and the warm start would only relax the few cells it sees as changed.
void place_warm_samples(const SurfaceMesh& mesh, const SurfaceProjector& projector,
                        const SamplerInput& input, int threads, double spacing,
                        std::vector<SurfacePoint>& points) {
  const int32_t n = (int32_t)input.init_positions.size();
  points.resize(n);
  const double tolerance = 1e-9 * mesh.bbox_diagonal();
  const bool located = input.init_faces.size() == (size_t)n && input.init_uv.size() == 2 * (size_t)n;
  parallel_chunks(n, 1024, threads, [&](int64_t, int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i) {
      const Vec3& q = input.init_positions[i];
      if (located) {
        const int32_t f = input.init_faces[i];
        const double u = input.init_uv[2 * i], v = input.init_uv[2 * i + 1];
        if (f >= 0 && f < (int32_t)mesh.faces.size() && mesh.face_mass[f] > 0 && mesh.face_area[f] > 0 &&
            u >= 0 && v >= 0 && u + v <= 1) {
          const SurfacePoint p = projector.at(f, u, v);
          if (norm(p.position - q) <= tolerance) {
            points[i] = p;
            continue;
          }
        }
      }
      points[i] = projector.project(q);
    }
  });
  for (int32_t i = 0; i < n; ++i) {
    const double offset = norm(points[i].position - input.init_positions[i]) / spacing;
    if (offset > kWarmMaxOffset)
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
           "warm-start sample " + std::to_string(i) + " lies " + json_number(offset) +
               " spacings from the surface (more than " + json_number(kWarmMaxOffset) +
               "): a layout of another mesh or shape; start without it");
  }
}

double valence6_share(const RpdResult& rpd) {
  int32_t nonempty = 0, six = 0;
  for (int32_t i = 0; i < rpd.n; ++i)
    if (rpd.mass[i] > 0) { ++nonempty; six += rpd.valence[i] == 6; }
  return nonempty ? (double)six / nonempty : 0;
}

// Runs f on a thread of its own and joins it when leaving scope, whatever happens meanwhile.
// An exception in f is dropped: its work is redone by whoever needs it (std::call_once).
class AsyncTask {
 public:
  // Without `async`, nothing runs here (whoever needs f's work does it).
  template <class F>
  AsyncTask(bool async, F f) {
    if (async)
      thread_ = std::thread([f] {
        try {
          f();
        } catch (...) {
        }
      });
  }
  ~AsyncTask() {
    if (thread_.joinable()) thread_.join();
  }
  AsyncTask(const AsyncTask&) = delete;
  AsyncTask& operator=(const AsyncTask&) = delete;

 private:
  std::thread thread_;
};

// What a run counts and times (SamplerResult::stats_json).
struct RunStats {
  int evaluations = 0;             // RPD evaluations...
  int init_evaluations = 0;        // ...of the initialisation
  int final_solve_evaluations = 0; // ...of the final weight solve
  int newton_iterations = 0, rounds = 0, component_merges = 0;
  int round_resets = 0;            // combined rounds that emptied a cell
  int32_t regular = 0, perturbed = 0, separated = 0, warm_relaxed = 0;
  int32_t feature_samples = 0, feature_corners = 0;
  double valence6_before_randomness = -1;
  double t_init = 0, t_weights = 0, t_positions = 0, t_random = 0, t_solve = 0, t_rpd_newton = 0;
};

// The validated request: sample count, per-group capacities and the automatic limits.
struct Plan {
  int32_t n = 0, groups = 0;
  std::vector<double> theta;  // [groups] relative capacities
  bool warm = false;
  int max_rounds = 0;
  double round_move_stop = 0;  // rounds stop below this RMS move / spacing
  FeatureGraph features;       // the feature curves (empty: none)
};

void validate_groups(const SurfaceMesh& mesh, const SamplerInput& input, Plan& plan) {
  const int32_t K = (int32_t)input.group_counts.size();
  if (K < 1) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "n_groups must be >= 1");
  int64_t n64 = 0;
  for (int32_t k = 0; k < K; ++k) {
    if (input.group_counts[k] < 1)
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "group " + std::to_string(k) + " has count " +
                                                  std::to_string(input.group_counts[k]) + " (must be >= 1)");
    n64 += input.group_counts[k];
  }
  plan.theta.assign(K, 1.0);
  if (!input.group_capacity.empty()) {
    if ((int32_t)input.group_capacity.size() != K)
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "group_capacity size differs from group_counts");
    for (int32_t k = 0; k < K; ++k) {
      const double t = input.group_capacity[k];
      if (!(std::isfinite(t) && t > 0))
        fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "group " + std::to_string(k) + " capacity " + json_number(t) +
                                                    " is not a positive finite number");
      plan.theta[k] = t;
    }
    // Relative capacities: only their ratios matter. Scaled by a power of two (exact: the same
    // targets to the bit) so that the largest is in [0.5, 1) and their sum cannot overflow;
    // beyond a ratio of 1/epsilon a small group's targets would vanish in the sums.
    const double top = *std::max_element(plan.theta.begin(), plan.theta.end());
    const double bottom = *std::min_element(plan.theta.begin(), plan.theta.end());
    if (bottom < top * std::numeric_limits<double>::epsilon())
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
           "group capacities " + json_number(top) + " and " + json_number(bottom) +
               " differ by more than 1/epsilon = 4.5e15 (only their ratio matters; beyond it the "
               "smaller targets vanish in the sums)");
    int exponent = 0;
    std::frexp(top, &exponent);
    for (double& t : plan.theta) t = std::ldexp(t, -exponent);
  }
  if (!(mesh.total_mass > 0)) fail(CAPSCATTER_ERROR_ZERO_MASS, "the density is zero everywhere");
  const int64_t limit = max_samples_for(mesh);
  if (n64 > limit)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
         std::to_string(n64) + " samples is more than this mesh can hold sensibly (limit: " +
             std::to_string(limit) + " = max(65536, 16 per triangle with positive density))");
  plan.groups = K;
  plan.n = (int32_t)n64;
}

void validate_options(const SamplerOptions& opt, Plan& plan) {
  if (!(opt.tolerance > 0) || !std::isfinite(opt.tolerance))
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "tolerance must be a positive number");
  if (opt.threads < 0) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "threads must be >= 0 (0 = all cores)");
  if (opt.max_rounds < -1 || opt.max_newton_iterations < 1 || opt.lloyd_init_steps < 0)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
         "iteration limits must be >= 0 (max_rounds -1 = automatic, max_newton_iterations >= 1)");
  plan.max_rounds = opt.max_rounds >= 0 ? opt.max_rounds : (opt.randomness ? kAutoRounds : kAutoRoundsRegular);
  plan.round_move_stop = opt.randomness ? kRoundMoveStop : kRoundMoveStopRegular;
}

void validate_warm_start(const SurfaceMesh& mesh, const SamplerInput& input, Plan& plan) {
  const int32_t n = plan.n, K = plan.groups;
  plan.warm = !input.init_positions.empty();
  if (!plan.warm && (!input.init_weights.empty() || !input.init_groups.empty()))
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "init_weights/init_groups given without init_positions");
  if (!plan.warm) return;
  if ((int32_t)input.init_positions.size() != n)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "warm start has " + std::to_string(input.init_positions.size()) +
                                                " positions but the groups ask for " + std::to_string(n));
  if (!input.init_weights.empty() && (int32_t)input.init_weights.size() != n)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "init_weights size differs from the sample count");
  check_sites(mesh, input.init_positions.data(), input.init_weights.empty() ? nullptr : input.init_weights.data(),
              n, "warm-start sample");
  if ((!input.init_faces.empty() && (int32_t)input.init_faces.size() != n) ||
      (!input.init_uv.empty() && (int32_t)input.init_uv.size() != 2 * n))
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "init_faces/init_barycentric size differs from the sample count");
  if (input.init_groups.empty()) return;
  if ((int32_t)input.init_groups.size() != n)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "init_groups size differs from the sample count");
  std::vector<int64_t> cnt(K, 0);
  for (int32_t g : input.init_groups) {
    if (g < 0 || g >= K)
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "warm-start group index " + std::to_string(g) +
                                                  " is out of range [0, " + std::to_string(K) + ")");
    ++cnt[g];
  }
  for (int32_t k = 0; k < K; ++k)
    if (cnt[k] != input.group_counts[k])
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
           "warm start has " + std::to_string(cnt[k]) + " samples in group " + std::to_string(k) +
               " but the group count is " + std::to_string(input.group_counts[k]));
}

// Every check of the request, in the order the errors are reported.
Plan validate(const SurfaceMesh& mesh, const SamplerInput& input, const SamplerOptions& opt) {
  Plan plan;
  validate_groups(mesh, input, plan);
  validate_options(opt, plan);
  validate_warm_start(mesh, input, plan);
  plan.features = make_feature_graph(mesh, input.feature_edges);
  return plan;
}

// One run of the sampler: its state (samples, weights, the last evaluation) and one method per
// phase. run() calls them in order: initialise (cold or warm), rounds, randomness, final solve,
// result. Every RPD evaluation goes through evaluate(), which counts it, reports progress and
// may cancel.
class SamplerRun {
 public:
  SamplerRun(const SurfaceMesh& mesh, const SamplerInput& input, const SamplerOptions& opt, const Plan& plan)
      : mesh_(mesh), input_(input), opt_(opt), plan_(plan), n_(plan.n),
        expected_evaluations_(8 + opt.lloyd_init_steps + 3 * plan.max_rounds),
        spacing_(std::sqrt(2.0 * mesh.total_area / (std::sqrt(3.0) * plan.n))),
        projector_(mesh, kLocalProjectionReach * spacing_), points_(n_), groups_(n_), weights_(n_, 0.0),
        fix_rng_(derive_seed(opt.seed, 0x5eedull)) {
    ropt_.threads = opt.threads;
    // Newton steps keep the sites: their evaluations reuse the triangulation when it is still
    // regular (power_triangulation.h); it never changes a result.
    ropt_.triangulation_cache = &triangulation_cache_;
    // A warm start changes the diagram locally (see warm_rounds); a cold run everywhere.
    if (plan.warm) ropt_.clip_cache = &clip_cache_;
    ropt_.want_moment_derivative = true;  // combined rounds predict barycenters
    ropt_.step_done = [this] { report(); };
    if (!plan.features.empty()) features_ = std::make_unique<FeatureConstraint>(projector_, plan.features);
  }

  SamplerResult run() {
    const auto t0 = Clock::now();
    if (plan_.warm) initialise_warm();
    else initialise_cold();
    set_targets();
    if (features_) features_->pin_corners(points_, local_spacings());
    stats_.t_init += since(t0);
    stats_.init_evaluations = stats_.evaluations;
    if (plan_.warm) warm_rounds();
    else if (!opt_.warm_start_weights) paper_rounds();
    else if (plan_.max_rounds > 0) combined_rounds();
    if (opt_.randomness && !plan_.warm) randomness();
    if (features_) settle_features();
    final_solve();
    SamplerResult res = result(since(t_start_));
    if (opt_.progress && opt_.progress("done", 1.0))
      fail(CAPSCATTER_ERROR_CANCELLED, "cancelled by the progress callback");
    return res;
  }

 private:
  // Before every RPD evaluation (also those of the weight solver): count, trace, report.
  void checkpoint() {
    ++stats_.evaluations;
    if (trace_enabled())
      std::fprintf(stderr, "[capscatter] sampler: evaluation %d (%s)\n", stats_.evaluations, phase_);
    report();
  }
  // Progress under the current phase; the callback may cancel. Also called between the steps of
  // an evaluation and after each move of the samples, so that no stretch of work between two
  // reports is longer than one step (at 100K samples an evaluation alone takes most of a second).
  void report() {
    if (opt_.progress &&
        opt_.progress(phase_, std::min(0.99, (double)stats_.evaluations / expected_evaluations_)))
      fail(CAPSCATTER_ERROR_CANCELLED, "cancelled by the progress callback");
  }

  // rpd_ = the evaluation of `points` with `weights` (empty: 0).
  void evaluate(const std::vector<SurfacePoint>& points, const std::vector<double>& weights,
                const RpdOptions& options) {
    checkpoint();
    evaluate_rpd(mesh_, positions_of(points), weights, options, rpd_);
  }
  // rpd_ = the evaluation of the current samples and weights.
  void evaluate(const RpdOptions& options) { evaluate(points_, weights_, options); }
  void evaluate() { evaluate(ropt_); }
  bool has_empty_cell() const { return rpd_.smallest_mass() <= 0; }

  // Paper 4.1: each group drawn by density over the mesh components (largest remainder on their
  // mass), then Lloyd steps of that group alone with weights 0, so each group is spread by itself.
  void initialise_cold() {
    // The first Lloyd steps move far from random starts, beyond the local search's reach
    // (surface_projection.h), so they need the AABB tree; it is built on a thread of its own
    // while the first evaluation's CGAL insertion leaves a core idle. The tree does not depend
    // on when it is built. (Not when the caller asked for one thread.)
    AsyncTask tree_build(opt_.threads != 1, [this] { projector_.build_search(); });
    const MeshComponents mc = mesh_components(mesh_);
    RpdOptions lloyd_options = ropt_;
    lloyd_options.want_hessian = false;
    int32_t i = 0;
    for (int32_t k = 0; k < plan_.groups; ++k) {
      Rng rng(derive_seed(opt_.seed, (uint64_t)k));
      const std::vector<int64_t> per = apportion(input_.group_counts[k], mc.mass);
      const int32_t first = i;
      for (int32_t c = 0; c < mc.count; ++c)
        for (int64_t j = 0; j < per[c]; ++j) {
          points_[i] = random_point(mesh_, projector_, mc, c, rng);
          groups_[i++] = k;
        }
      std::vector<SurfacePoint> group(points_.begin() + first, points_.begin() + i);
      for (int s = 0; s < opt_.lloyd_init_steps; ++s) {
        evaluate(group, {}, lloyd_options);
        lloyd_step(projector_, rpd_, opt_.threads, group);
        report();
      }
      std::copy(group.begin(), group.end(), points_.begin() + first);
    }
    rpd_ = RpdResult();
  }

  // The previous layout: positions (placed on the surface), groups (default: in order of the
  // group counts) and weights when given.
  void initialise_warm() {
    place_warm_samples(mesh_, projector_, input_, opt_.threads, spacing_, points_);
    if (!input_.init_groups.empty()) groups_ = input_.init_groups;
    else
      for (int32_t k = 0, i = 0; k < plan_.groups; ++k)
        for (int32_t j = 0; j < input_.group_counts[k]; ++j) groups_[i++] = k;
    if (!input_.init_weights.empty()) weights_ = input_.init_weights;
  }

  // t_i = theta_g(i) M / sum_j theta_g(j) (paper 3.3).
  void set_targets() {
    double theta_sum = 0;
    for (int32_t i = 0; i < n_; ++i) theta_sum += plan_.theta[groups_[i]];
    targets_.resize(n_);
    for (int32_t i = 0; i < n_; ++i) targets_[i] = plan_.theta[groups_[i]] * mesh_.total_mass / theta_sum;
  }

  // Damped Newton on the weights to `tolerance`, recovering from empty starting cells: first
  // the weights are forgotten (with W = 0 every site on S owns a neighbourhood of itself), then
  // the sites that still own nothing (duplicates) are moved apart. `for_rounds`: the combined
  // rounds go on from the result, which then carries coupling moments. `keep_kinks` (the final
  // solve and its repairs, with feature curves): the samples on the curves are the solver's
  // kink sites (WeightSolverOptions::kink_sites); the rounds' capped solves go on without.
  WeightSolverStats newton(double tolerance, int max_iterations = -1, bool for_rounds = false,
                           double min_step = 0, bool keep_kinks = false) {
    phase_ = "weights";
    const auto tw = Clock::now();
    WeightSolverOptions wo;
    wo.tolerance = tolerance;
    wo.max_iterations = max_iterations > 0 ? std::min(max_iterations, opt_.max_newton_iterations)
                                           : opt_.max_newton_iterations;
    wo.threads = opt_.threads;
    wo.triangulation_cache = &triangulation_cache_;
    wo.clip_cache = ropt_.clip_cache;
    wo.want_moment_derivative = for_rounds;
    wo.step_done = ropt_.step_done;
    wo.min_step = min_step;
    std::vector<uint8_t> on_curves;  // the sites on edges and corners of S (WeightSolverOptions::kink_sites)
    if (features_ && keep_kinks) {
      for (int32_t i = 0; i < n_; ++i) on_curves.push_back(features_->on_curve(i));
      wo.kink_sites = &on_curves;
    }
    const Checkpoint checkpoint = [this] { this->checkpoint(); };
    WeightSolverStats st;
    for (int attempt = 0;; ++attempt) {
      st = solve_weights(mesh_, positions_of(points_), targets_, wo, checkpoint, weights_, rpd_);
      stats_.newton_iterations += st.iterations;
      stats_.t_solve += st.solve_seconds;
      stats_.t_rpd_newton += st.rpd_seconds;
      stats_.component_merges += st.component_merges;
      if (st.converged || st.iterations > 0 || attempt >= 8) break;
      if (!has_empty_cell()) break;  // stalled, not empty
      if (std::any_of(weights_.begin(), weights_.end(), [](double w) { return w != 0; })) {
        std::fill(weights_.begin(), weights_.end(), 0.0);
      } else {
        for (int32_t i = 0; i < n_; ++i)
          if (!(rpd_.mass[i] > 0)) {
            // Three draws in a fixed order (z, y, x): the arguments of a call have none, and
            // compilers differ (GCC evaluates them right to left, clang left to right).
            const double dz = fix_rng_.normal(), dy = fix_rng_.normal(), dx = fix_rng_.normal();
            const Vec3 d(dx, dy, dz);
            points_[i] = projector_.project(points_[i].position + (0.3 * spacing_) * d);
          }
      }
      rpd_ = RpdResult();
    }
    stats_.t_weights += since(tw);
    return st;
  }

  // The randomness improvement perturbs the regular regions seen by the last round's diagram.
  void note_regularity() {
    regular_flags_ = detect_regular_regions(rpd_, &stats_.regular);
    stats_.valence6_before_randomness = valence6_share(rpd_);
  }

  // The paper's schedule: W reset to 0 and a full weight optimization in every round, then a
  // Lloyd step.
  void paper_rounds() {
    for (stats_.rounds = 0; stats_.rounds < plan_.max_rounds;) {
      std::fill(weights_.begin(), weights_.end(), 0.0);
      newton(std::max(opt_.tolerance, kRoundTolerance));
      note_regularity();
      phase_ = "positions";
      const auto tp = Clock::now();
      const PositionConstraint constrain = feature_move(0).constrain;
      const LloydStepStats s = lloyd_step(projector_, rpd_, opt_.threads, points_);
      if (constrain) constrain(points_);
      rpd_ = RpdResult();  // sites moved: the diagram must be recomputed
      stats_.t_positions += since(tp);
      report();
      ++stats_.rounds;
      if (s.rms_move < plan_.round_move_stop * spacing_) break;
    }
  }

  // One round at the evaluated state (solver/combined_round.h); the rpd_ is then stale. A warm
  // start's rounds (with a mask) keep the other samples' weights too, so that their cells stay
  // as they are and the next evaluation re-clips only around the masked ones (RpdClipCache).
  LloydStepStats combined_round_at(double trust, const std::vector<uint8_t>* mask) {
    phase_ = "positions";
    const auto tp = Clock::now();
    const LloydStepStats step =
        combined_round(projector_, rpd_, targets_, trust, opt_.threads, mask, plan_.warm, points_, weights_,
                       feature_move(0).constrain, ropt_.step_done, mask ? nullptr : &round_multigrid_);
    rpd_ = RpdResult();  // sites moved: the diagram must be recomputed
    stats_.t_positions += since(tp);
    ++stats_.rounds;
    report();
    return step;
  }

  // Combined rounds (one evaluation each) with a trust region: doubled after a round whose
  // evaluation has no empty cell, a quarter after one with an empty cell, which also restarts
  // from W = 0, where every site on S owns a neighbourhood of itself (dropping only the Newton
  // part of the step did not save such rounds).
  void combined_rounds() {
    double trust = kInitialTrust;
    phase_ = "weights";
    const auto t1 = Clock::now();
    evaluate();
    stats_.t_weights += since(t1);
    if (has_empty_cell()) {  // duplicate sites: the damped solve separates them
      rpd_ = RpdResult();
      newton(kRecoveryTolerance, kRecoveryIterations, true);
    }
    for (;;) {
      note_regularity();
      const LloydStepStats step = combined_round_at(trust, nullptr);
      if (trace_enabled())
        std::fprintf(stderr, "[capscatter] sampler: round %d, trust %.3g, rms move %.4f spacings\n",
                     stats_.rounds, trust, step.rms_move / spacing_);
      if (step.rms_move < plan_.round_move_stop * spacing_ || stats_.rounds >= plan_.max_rounds) break;
      const auto te = Clock::now();
      evaluate();
      if (!has_empty_cell()) {
        trust = std::min(2 * trust, kMaxTrust);
      } else {
        trust *= 0.25;
        ++stats_.round_resets;
        std::fill(weights_.begin(), weights_.end(), 0.0);
        round_multigrid_.reset();  // the couplings of W = 0 are another Laplacian
        evaluate();
        if (has_empty_cell()) {
          rpd_ = RpdResult();
          stats_.t_weights += since(te);
          newton(kRecoveryTolerance, kRecoveryIterations, true);  // separates duplicates
          continue;
        }
      }
      stats_.t_weights += since(te);
    }
  }

  // Warm start: the previous layout evaluated with the previous weights, its errors measured
  // against their median (a change of the total mass rescales every target alike, which the
  // weights absorb without any move). A small edit (every cell within kWarmKeepLayout) is left
  // to the weights alone: no sample moves and the final solve starts from this evaluation.
  // Otherwise the samples off by more than kWarmErrorThreshold, and their one-ring, get
  // kWarmRounds combined rounds, the others staying exactly in place with their weights; the
  // final solve then corrects every weight at once. Every evaluation of a warm start goes through
  // the clip cache, which re-clips only the triangles around the cells that changed.
  void warm_rounds() {
    phase_ = "weights";
    {
      // The rounds' Lloyd moves may need the AABB tree (cells the edit grew have barycenters
      // beyond the local search's reach); built on a thread of its own while the first
      // evaluation's CGAL insertion leaves a core idle, as in initialise_cold.
      AsyncTask tree_build(opt_.threads != 1, [this] { projector_.build_search(); });
      evaluate();  // with coupling moments: the first round goes on from it
    }
    if (has_empty_cell()) {
      rpd_ = RpdResult();  // newton() recovers from the empty cells
      return;
    }
    const std::vector<uint8_t> ring = samples_to_relax();
    stats_.warm_relaxed = (int32_t)std::count(ring.begin(), ring.end(), 1);
    // A touch-up (nothing to relax) goes straight to the final solve, whose every evaluation
    // changes the whole diagram: without the clip cache's records.
    if (stats_.warm_relaxed == 0) ropt_.clip_cache = nullptr;
    for (int r = 0; stats_.warm_relaxed > 0 && r < kWarmRounds && r < plan_.max_rounds; ++r) {
      if (rpd_.n != n_ || rpd_.coupling_moment.empty()) {
        evaluate();
        if (has_empty_cell()) {
          rpd_ = RpdResult();
          break;
        }
      }
      combined_round_at(kInitialTrust, &ring);
    }
  }

  // Warm start: the flags [n] of the samples to relax (see warm_rounds) at the evaluated state.
  std::vector<uint8_t> samples_to_relax() const {
    std::vector<double> err(n_);
    for (int32_t i = 0; i < n_; ++i) err[i] = rpd_.mass[i] / targets_[i] - 1;
    std::vector<double> sorted = err;
    std::nth_element(sorted.begin(), sorted.begin() + n_ / 2, sorted.end());
    const double median = sorted[n_ / 2];
    double start_error = 0;
    for (int32_t i = 0; i < n_; ++i) start_error = std::max(start_error, std::abs(err[i] - median));
    std::vector<uint8_t> mask(n_, 0);
    if (start_error > kWarmKeepLayout)
      for (int32_t i = 0; i < n_; ++i)
        if (std::abs(err[i] - median) > kWarmErrorThreshold) mask[i] = 1;
    std::vector<uint8_t> ring = mask;
    for (int32_t i = 0; i < n_; ++i)
      if (mask[i])
        for (int32_t s = rpd_.adj_offset[i]; s < rpd_.adj_offset[i + 1]; ++s)
          if (rpd_.boundary_length[s] > 0) ring[rpd_.adj_index[s]] = 1;
    return ring;
  }

  // With feature curves, at the evaluated state (rpd_ current): the samples whose cells the
  // curves cross (flags, FeatureConstraint::crossed_cells) and the move that puts them onto the
  // curves, corner_clearance local spacings from the corners (FeatureConstraint::constrain), and
  // the pinned ones onto their corners (applied after a Lloyd move, to the moved samples).
  // Without: no flags and no move.
  struct FeatureMove {
    std::shared_ptr<const std::vector<uint8_t>> flags;
    PositionConstraint constrain;
  };
  FeatureMove feature_move(double corner_clearance) {
    if (!features_) return {};
    auto spacing = std::make_shared<std::vector<double>>(local_spacings());
    auto flags = std::make_shared<std::vector<uint8_t>>(features_->crossed_cells(rpd_, points_, weights_, *spacing));
    FeatureConstraint* features = features_.get();
    auto clearance = std::make_shared<std::vector<double>>(*spacing);
    for (double& c : *clearance) c *= corner_clearance;
    const bool even = corner_clearance > 0;
    return {flags, [features, flags, spacing, clearance, even](std::vector<SurfacePoint>& points) {
              features->constrain(*flags, *clearance, points);
              if (even) features->even_out(*spacing, *clearance, points);
            }};
  }

  // Feature curves: kSettleSteps evaluations of the layout the rounds and the randomness
  // improvement left, each followed by a Lloyd step of the samples whose cells the curves cross,
  // constrained to the curves (paper 5), for the final solve. The other samples keep their
  // randomness; the curves' samples get back the even spacing along them that the randomness
  // improvement and the samples it brought onto the curves disturbed.
  void settle_features() {
    phase_ = "features";
    for (int step = 0; step < kSettleSteps; ++step) {
      evaluate();
      const FeatureMove move = feature_move(kCornerClearance);
      lloyd_step(projector_, rpd_, opt_.threads, points_, move.flags.get());
      move.constrain(points_);
      rpd_ = RpdResult();  // sites moved
      if (step + 1 < kSettleSteps) separate_from_curves();
    }
    count_feature_samples();
  }

  // Between the settle steps: the separation of the randomness improvement (no perturbation)
  // for the samples off the curves, those on them held. Reason: the constrained step moves the
  // curves' samples along them (FeatureConstraint::even_out) without looking at the samples
  // beside the curve, and leaves pairs across it closer than the separation keeps elsewhere; a
  // sample the separation brings within kFeatureReach of a curve goes onto it in the next step.
  void separate_from_curves() {
    if (!opt_.randomness || plan_.warm) return;
    std::vector<uint8_t> held(n_);
    for (int32_t i = 0; i < n_; ++i) held[i] = features_->on_curve(i);
    const RandomnessStats rs = improve_randomness(projector_, std::vector<uint8_t>(n_, 0), local_spacings(),
                                                  derive_seed(opt_.seed, 0xfea7ull), points_, ropt_.step_done, &held);
    stats_.separated += rs.separated;
  }

  // Feature curves: after a final solve that stalled (rpd_ its last state), one Lloyd step of
  // every sample in that diagram, the curves' constraint applied, and the solve again. Reason:
  // a sample on a curve and a neighbour straight across from it (their difference along the
  // normal of a face one of them lies on) have, on that face, power distances that differ by a
  // constant: when the weights reach it, the whole face piece changes cells at once and no
  // weights give the masses in between; the stall leaves such a pair at that point. Moving the
  // samples to their cells' centroids changes the pairs and their weights. A curve's sample
  // beside a corner's, along a curve that leaves one of the corner's faces along its normal, is
  // such a pair wherever it sits on that curve: the Lloyd step would put it back at the same
  // clearance, so each repair grows the clearance, moving the jump (at the squared distance of
  // the pair, in weight difference) further from the weights the masses need.
  WeightSolverStats repair_features() {
    ++repairs_;
    if (trace_enabled()) std::fprintf(stderr, "[capscatter] sampler: final solve stalled, feature repair\n");
    phase_ = "features";
    const PositionConstraint constrain =
        feature_move(kCornerClearance * (1 + kRepairClearanceGrowth * repairs_)).constrain;
    lloyd_step(projector_, rpd_, opt_.threads, points_);
    constrain(points_);
    rpd_ = RpdResult();  // sites moved
    const WeightSolverStats st =
        newton(kFinalToleranceFactor * opt_.tolerance, -1, false, stall_step(), /*keep_kinks=*/true);
    count_feature_samples();
    return st;
  }
  // The Newton step below which a feature run's final solve counts as stalled (the last
  // repair goes on to max_newton_iterations); 0 without features.
  double stall_step() const { return features_ && repairs_ < kFeatureRepairs ? kStallStep : 0; }

  void count_feature_samples() {
    stats_.feature_samples = 0;
    for (int32_t i = 0; i < n_; ++i) stats_.feature_samples += features_->on_curve(i);
    stats_.feature_corners = features_->corner_count();
  }

  // Local spacing [n] of each sample (randomness.h).
  std::vector<double> local_spacings() const { return capscatter::local_spacings(mesh_, targets_, points_); }

  // Paper 4.4 and the separation (see the notes): regular regions, detected on the last round's
  // diagram (the final Lloyd move is small), are perturbed before the final weight solve,
  // which then serves both (Algorithm 1, lines 11-12).
  void randomness() {
    phase_ = "randomness";
    const auto tr = Clock::now();
    if (regular_flags_.empty()) {  // no round ran: look at the current diagram
      if (rpd_.n != n_) evaluate();
      note_regularity();
    }
    // Samples on feature curves keep the curve's own spacing (the final settle_features would
    // put them back on the curve, but not back in order along it).
    if (features_)
      for (int32_t i = 0; i < n_; ++i)
        if (features_->on_curve(i)) regular_flags_[i] = 0;
    const RandomnessStats rs =
        improve_randomness(projector_, regular_flags_, local_spacings(), opt_.seed, points_, ropt_.step_done);
    stats_.perturbed = rs.perturbed;
    stats_.separated = rs.separated;
    if (stats_.perturbed > 0 || stats_.separated > 0) rpd_ = RpdResult();  // sites moved
    stats_.t_random += since(tr);
  }

  // Exact capacities, at kFinalToleranceFactor of the requested tolerance: an independent
  // evaluation of the same diagram differs in rounding (about 1e-12 relative), and a result
  // sitting at 0.9999 tolerance must not fail it.
  void final_solve() {
    const int before = stats_.evaluations;
    // With feature curves a stall has a remedy (repair_features): it is given up on early.
    WeightSolverStats fin =
        newton(kFinalToleranceFactor * opt_.tolerance, -1, false, stall_step(), /*keep_kinks=*/true);
    while (features_ && !fin.converged && repairs_ < kFeatureRepairs && rpd_.n == n_ && !has_empty_cell())
      fin = repair_features();
    stats_.final_solve_evaluations = stats_.evaluations - before;
    if (!fin.converged)
      fail(CAPSCATTER_ERROR_NOT_CONVERGED, "weight optimization stopped at max relative capacity error " +
                                               json_number(fin.max_rel_error) + " (tolerance " + json_number(opt_.tolerance) + ")");
    if (stats_.valence6_before_randomness < 0) stats_.valence6_before_randomness = valence6_share(rpd_);
  }

  SamplerResult result(double total_seconds) const {
    SamplerResult res;
    res.points = points_;
    res.weights = weights_;
    res.targets = targets_;
    res.masses.assign(rpd_.mass.begin(), rpd_.mass.end());
    res.groups = groups_;
    res.stats_json = stats_json(total_seconds);
    return res;
  }

  std::string stats_json(double total_seconds) const {
    double max_err = 0, rms_err = 0;
    capacity_errors(rpd_, targets_, &max_err, &rms_err);
    int32_t hist[16] = {0}, empty = 0, hidden = 0;
    for (int32_t i = 0; i < n_; ++i) {
      if (rpd_.mass[i] > 0) ++hist[std::min(15, rpd_.valence[i])];
      else ++empty;
      hidden += rpd_.hidden[i] != 0;
    }
    JsonObject times;
    times.number("init", stats_.t_init)
        .number("weights", stats_.t_weights)
        .number("weights_rpd", stats_.t_rpd_newton)
        .number("weights_linear_solve", stats_.t_solve)
        .number("positions", stats_.t_positions)
        .number("randomness", stats_.t_random)
        .number("total", total_seconds);
    JsonObject js;
    js.integer("n", n_)
        .integer("groups", plan_.groups)
        .boolean("warm_start", plan_.warm)
        .integer("rounds", stats_.rounds)
        .integer("newton_iterations", stats_.newton_iterations)
        .integer("rpd_evaluations", stats_.evaluations)
        .integer("final_solve_evaluations", stats_.final_solve_evaluations)
        .integer("triangulations_built", triangulation_cache_.builds)
        .integer("triangulations_reused", triangulation_cache_.reuses)
        .integer("triangulations_repaired", triangulation_cache_.repairs)
        .integer("component_merges", stats_.component_merges)
        .integer("round_resets", stats_.round_resets)
        .integer("init_evaluations", stats_.init_evaluations)
        .object("time_seconds", times)
        .number("max_rel_capacity_error", max_err)
        .number("rms_rel_capacity_error", rms_err)
        .integer("empty_cells", empty)
        .integer("hidden_sites", hidden)
        .integers("valence_histogram", hist, 16)
        .number("valence6_share_before_randomness", stats_.valence6_before_randomness)
        .number("valence6_share", valence6_share(rpd_))
        .integer("regular_samples", stats_.regular)
        .integer("perturbed_samples", stats_.perturbed)
        .integer("separated_moves", stats_.separated)
        .integer("warm_relaxed_samples", stats_.warm_relaxed);
    if (features_)
      js.integer("feature_samples", stats_.feature_samples)
          .integer("feature_corners", stats_.feature_corners)
          .integer("feature_repairs", repairs_);
    if (plan_.warm)
      js.integer("triangulations_moved", triangulation_cache_.moves)
          .integer("chunks_clipped", clip_cache_.chunks_clipped)
          .integer("chunks_kept", clip_cache_.chunks_kept);
    return js.str();
  }

  const SurfaceMesh& mesh_;
  const SamplerInput& input_;
  const SamplerOptions& opt_;
  const Plan& plan_;
  const int32_t n_;
  const int expected_evaluations_;  // for the progress fraction
  const double spacing_;            // hexagonal spacing of n samples on the area
  const Clock::time_point t_start_ = Clock::now();
  const char* phase_ = "init";      // reported with every evaluation
  SurfaceProjector projector_;
  std::vector<SurfacePoint> points_;
  std::vector<int32_t> groups_;
  std::vector<double> weights_;
  std::vector<double> targets_;
  PowerTriangulationCache triangulation_cache_;
  RpdClipCache clip_cache_;              // used by warm starts (ropt_.clip_cache)
  RpdOptions ropt_;
  RpdResult rpd_;                        // the last evaluation (n == 0: none, or stale)
  // The rounds' linear solves share one multigrid preconditioner (combined_round.h): the
  // samples move little from round to round, and a preconditioner only has to be close.
  std::shared_ptr<const SmoothedAggregation> round_multigrid_;
  std::vector<uint8_t> regular_flags_;   // regular regions seen by the last round
  Rng fix_rng_;                          // moves duplicate sites apart (newton)
  std::unique_ptr<FeatureConstraint> features_;  // feature curves (null: none)
  RunStats stats_;
  int repairs_ = 0;  // repair_features calls
};

}  // namespace

// Rule: at most 16 samples per triangle that carries mass, but always at least 65536, so a
// coarse mesh (a single quad ground plane) can still receive a dense scatter; beyond this the
// request is almost surely a typo and would only exhaust memory.
int64_t max_samples_for(const SurfaceMesh& mesh) {
  int64_t massive = 0;
  for (size_t f = 0; f < mesh.faces.size(); ++f) massive += mesh.face_mass[f] > 0 && mesh.face_area[f] > 0;
  return std::max<int64_t>(65536, 16 * massive);
}

SamplerResult run_sampler(const SurfaceMesh& mesh, const SamplerInput& input, const SamplerOptions& opt) {
  const Plan plan = validate(mesh, input, opt);
  return SamplerRun(mesh, input, opt, plan).run();
}

}  // namespace capscatter
