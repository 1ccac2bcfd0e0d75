// sampler.cpp — Algorithm 1 of Zhang et al. 2016 with capacity groups and warm start.
//
// Implementation notes
//  * Budget. One RPD evaluation is the unit of cost. Each round of Algorithm 1 (weights, then
//    positions) is done with ONE evaluation ("combined round"), and exact capacities come from
//    the damped Newton (weight_solver.h) at the end only. At the evaluated state (X, W):
//     1. the Newton direction dw, scaled by a trust region: a power bisector moves by
//        (dw_i - dw_j) / (2 |x_i - x_j|), kept below trust/2 site distances (trust starts at 0.5,
//        doubles after every round whose evaluation has no empty cell, up to 1, and drops to a
//        quarter after one with an empty cell, which also sends W back to 0; a cap of 2 saved
//        one evaluation on bunny00 10K but cost resets on elk and camel);
//     2. the Lloyd move goes to the barycenters the cells WILL have after dw, to first order
//        (the RPD's couplings c_ij and their moments g_ij = d moment_i / d w_j): the paper's
//        round moves to the barycenters of the capacity-constrained cells, not of the current
//        ones;
//     3. the weights get dw plus the change that keeps the diagram in place while the sites
//        move (diagram_keeping_weights below).
//    Without 2 and 3, W carried over from round to round is an integrator: the smooth weight
//    field that drives sites from crowded to empty regions stays after they have moved and
//    drives them again, and the rounds oscillate (bunny00 10K: W up to 13 spacings^2, moves
//    growing to 0.25 spacings, a reset to W = 0 every few rounds; elk and camel never met the
//    stopping test in 12 rounds). With them, W stays within 0.3 spacings^2 and the rounds
//    converge: RPD evaluations per run bunny00 10K 19-26 -> 14, elk 1K 32-34 -> 16-18, camel
//    1K 30-39 -> 17-20, armadillo 3K 28-33 -> 15-17, fandisk 1K 21-22 -> 13-14 (seeds 1-3).
//    The paper resets W to 0 and solves it fully in every round (kept behind
//    warm_start_weights = 0 for comparison); the first round starts from W = 0 after the
//    initial Lloyd steps.
//  * Rounds stop when the RMS Lloyd displacement drops below a fraction of the mean spacing (a
//    scale-free form of the paper's delta_x test) or after max_rounds. Lloyd converges slowly,
//    and the CCVT it converges to is regular: mostly hexagonal patches (bunny00 10K: valence 6
//    78% after 60 rounds). With the randomness improvement the rounds stop early, at 2% of the
//    spacing and at most 12 rounds (bunny00 10K: 7 rounds, valence 6 about 56% before the
//    perturbation): the perturbation exists to break regularity, so converging it first would
//    only spend evaluations (4x the time) to undo them. Without
//    the randomness improvement the user asks for the CCVT itself: the rounds go on to 0.25%
//    of the spacing, at most 60 rounds.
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
//    and the early-stopped rounds leave a few close pairs elsewhere: delta_min was 0.40 on elk
//    and 0.52-0.55 on camel and armadillo while bunny00 had 0.69. Up to six passes move every
//    sample closer than 0.75 local spacings to another one to the best of a repulsion push
//    (away from its close neighbours) and 4 Gaussian tangent tries, if that is farther from
//    everyone than where it is: delta_min elk 0.67-0.69, camel 0.70-0.73, fandisk 0.74-0.75,
//    armadillo 0.72-0.75, bunny00 0.75 (seeds 1-3), no extra evaluation (the final Newton
//    absorbs the moves). Each pass costs about 2 ms at 1K samples (10 passes: elk 0.70, 5:
//    0.68). The closest pairs left are across thin sheets (elk antlers, 0.4 spacings thick),
//    where 3D distance is not surface distance.
//  * Warm start: the cells of the previous layout are evaluated with the previous weights and
//    the relative errors taken against their median (a change of the total mass rescales all
//    targets alike, which the weights absorb). If every cell is within 10% (a touch-up of the
//    density), the weights alone absorb the change: no sample moves and the final Newton
//    starts from that evaluation (3 evaluations instead of about 14 at 10K). Otherwise the
//    samples off by more than 1%, and their one-ring, get three combined rounds (as above, the
//    others masked) before the final Newton; the others stay exactly in place.
//    Randomness is not re-applied.
//  * Determinism: all random draws happen sequentially from seeded streams; parallel parts
//    (RPD, projection, Lloyd) write per-site outputs only.
#include "sampling/sampler.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <sstream>
#include <thread>

#include "base/error.h"
#include "base/parallel.h"
#include "base/trace.h"
#include "diagram/power_triangulation.h"
#include "diagram/restricted_power_diagram.h"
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
constexpr double kNoiseSigma = 0.3;           // randomness: Gaussian sigma / local spacing
constexpr double kNoiseSeparation = 0.7;      // randomness: min distance / local spacing
constexpr double kSeparationTarget = 0.75;    // separation: wanted nearest distance / local spacing
constexpr int kSeparationPasses = 6;
constexpr double kLocalProjectionReach = 0.1;  // local closest points within this * spacing (surface_projection.h)
constexpr double kWarmKeepLayout = 0.1;       // warm start: weights only below this max error
constexpr double kWarmErrorThreshold = 1e-2;  // warm start: else relax cells off by more than this
constexpr int kWarmRounds = 3;

// Connected components of the massive triangles (sharing a vertex) with per-component mass CDF.
struct MeshComponents {
  int32_t count = 0;
  std::vector<double> mass;                  // [count]
  std::vector<std::vector<int32_t>> faces;   // [count] massive faces
  std::vector<std::vector<double>> cdf;      // [count] cumulative face mass
};

MeshComponents mesh_components(const SurfaceMesh& mesh) {
  const int32_t nv = (int32_t)mesh.vertices.size();
  std::vector<int32_t> parent(nv);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int32_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  auto unite = [&](int32_t a, int32_t b) {
    a = find(a); b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  };
  for (size_t f = 0; f < mesh.faces.size(); ++f)
    if (mesh.face_mass[f] > 0 && mesh.face_area[f] > 0) {
      unite(mesh.faces[f][0], mesh.faces[f][1]);
      unite(mesh.faces[f][0], mesh.faces[f][2]);
    }
  MeshComponents mc;
  std::vector<int32_t> label(nv, -1);
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    if (!(mesh.face_mass[f] > 0 && mesh.face_area[f] > 0)) continue;
    const int32_t r = find(mesh.faces[f][0]);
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
  std::vector<int64_t> out(share.size());
  std::vector<std::pair<double, size_t>> rem;
  int64_t used = 0;
  for (size_t k = 0; k < share.size(); ++k) {
    const double exact = count * share[k] / total;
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
// reproduces it (no search: a touch-up re-run builds no search tree at all), else projected.
void place_warm_samples(const SurfaceMesh& mesh, const SurfaceProjector& projector,
                        const SamplerInput& input, int threads, std::vector<SurfacePoint>& points) {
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

std::string fmt(double x) {
  if (!std::isfinite(x)) return "null";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", x);
  return buf;
}

}  // namespace

// Rule: at most 16 samples per triangle that carries mass, but always at least 65536, so a
// coarse mesh (a single quad ground plane) can still receive a dense scatter; beyond this the
// request is almost surely a typo and would only exhaust memory.
int64_t max_samples_for(const SurfaceMesh& mesh) {
  int64_t massive = 0;
  for (size_t f = 0; f < mesh.faces.size(); ++f) massive += mesh.face_mass[f] > 0 && mesh.face_area[f] > 0;
  return std::max<int64_t>(65536, 16 * massive);
}

SamplerResult run_sampler(const SurfaceMesh& mesh, const SamplerInput& input,
                          const SamplerOptions& opt) {
  const auto t_start = Clock::now();
  // ---- validation -------------------------------------------------------------------------
  const int32_t K = (int32_t)input.group_counts.size();
  if (K < 1) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "n_groups must be >= 1");
  int64_t n64 = 0;
  for (int32_t k = 0; k < K; ++k) {
    if (input.group_counts[k] < 1)
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "group " + std::to_string(k) + " has count " +
                                                  std::to_string(input.group_counts[k]) + " (must be >= 1)");
    n64 += input.group_counts[k];
  }
  std::vector<double> theta(K, 1.0);
  if (!input.group_capacity.empty()) {
    if ((int32_t)input.group_capacity.size() != K)
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "group_capacity size differs from group_counts");
    for (int32_t k = 0; k < K; ++k) {
      const double t = input.group_capacity[k];
      if (!(std::isfinite(t) && t > 0))
        fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "group " + std::to_string(k) + " capacity " + fmt(t) +
                                                    " is not a positive finite number");
      theta[k] = t;
    }
  }
  if (!(mesh.total_mass > 0)) fail(CAPSCATTER_ERROR_ZERO_MASS, "the density is zero everywhere");
  const int64_t limit = max_samples_for(mesh);
  if (n64 > limit)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
         std::to_string(n64) + " samples is more than this mesh can hold sensibly (limit: " +
             std::to_string(limit) + " = max(65536, 16 per triangle with positive density))");
  if (!(opt.tolerance > 0) || !std::isfinite(opt.tolerance))
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "tolerance must be a positive number");
  if (opt.threads < 0) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "threads must be >= 0 (0 = all cores)");
  if (opt.max_rounds < -1 || opt.max_newton_iterations < 1 || opt.lloyd_init_steps < 0)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
         "iteration limits must be >= 0 (max_rounds -1 = automatic, max_newton_iterations >= 1)");
  const int max_rounds =
      opt.max_rounds >= 0 ? opt.max_rounds : (opt.randomness ? kAutoRounds : kAutoRoundsRegular);
  const double round_move_stop = opt.randomness ? kRoundMoveStop : kRoundMoveStopRegular;
  const int32_t n = (int32_t)n64;
  const bool warm = !input.init_positions.empty();
  if (!warm && (!input.init_weights.empty() || !input.init_groups.empty()))
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "init_weights/init_groups given without init_positions");
  if (warm) {
    if ((int32_t)input.init_positions.size() != n)
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "warm start has " + std::to_string(input.init_positions.size()) +
                                                  " positions but the groups ask for " + std::to_string(n));
    for (const Vec3& p : input.init_positions)
      if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)))
        fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "warm-start position is not finite");
    if (!input.init_weights.empty()) {
      if ((int32_t)input.init_weights.size() != n)
        fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "init_weights size differs from the sample count");
      for (double w : input.init_weights)
        if (!std::isfinite(w)) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "warm-start weight is not finite");
    }
    if ((!input.init_faces.empty() && (int32_t)input.init_faces.size() != n) ||
        (!input.init_uv.empty() && (int32_t)input.init_uv.size() != 2 * n))
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "init_faces/init_barycentric size differs from the sample count");
    if (!input.init_groups.empty()) {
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
  }

  // ---- bookkeeping ------------------------------------------------------------------------
  int evaluations = 0, newton_iterations = 0, rounds = 0, merges = 0;
  int round_resets = 0;  // combined rounds that emptied a cell (see notes)
  double t_init = 0, t_weights = 0, t_positions = 0, t_random = 0, t_solve = 0, t_rpd_newton = 0;
  const int expected_evals = 8 + opt.lloyd_init_steps + 3 * max_rounds;
  const char* current_phase = "init";
  const Checkpoint checkpoint = [&](const char* phase) {
    (void)phase;
    ++evaluations;
    if (trace_enabled()) std::fprintf(stderr, "[capscatter] sampler: evaluation %d (%s)\n", evaluations, current_phase);
    if (opt.progress && opt.progress(current_phase, std::min(0.99, (double)evaluations / expected_evals)))
      fail(CAPSCATTER_ERROR_CANCELLED, "cancelled by the progress callback");
  };
  const double spacing = std::sqrt(2.0 * mesh.total_area / (std::sqrt(3.0) * n));

  SurfaceProjector projector(mesh, kLocalProjectionReach * spacing);
  std::vector<SurfacePoint> points(n);
  std::vector<int32_t> groups(n);
  std::vector<double> weights(n, 0.0);
  RpdResult rpd;
  // Newton steps keep the sites: their evaluations reuse the triangulation when it is still
  // regular (power_triangulation.h); it never changes a result.
  PowerTriangulationCache triangulation_cache;
  RpdOptions ropt;
  ropt.threads = opt.threads;
  ropt.triangulation_cache = &triangulation_cache;
  ropt.want_moment_derivative = true;  // combined rounds predict barycenters

  // ---- initialization (paper 4.1) ---------------------------------------------------------
  auto t0 = Clock::now();
  if (warm) {
    place_warm_samples(mesh, projector, input, opt.threads, points);
    if (!input.init_groups.empty()) groups = input.init_groups;
    else for (int32_t k = 0, i = 0; k < K; ++k) for (int32_t j = 0; j < input.group_counts[k]; ++j) groups[i++] = k;
    if (!input.init_weights.empty()) weights = input.init_weights;
  } else {
    // The first Lloyd steps move far from random starts, beyond the local search's reach
    // (surface_projection.h), so they need the AABB tree; build it on a thread of its own
    // meanwhile: the first evaluation's CGAL insertion leaves a core idle (bunny00: about 50 ms
    // of tree build hidden). The tree does not depend on when it is built. (Not
    // when the caller asked for one thread.)
    AsyncTask tree_build(opt.threads != 1, [&projector] { projector.build_search(); });
    const MeshComponents mc = mesh_components(mesh);
    int32_t i = 0;
    for (int32_t k = 0; k < K; ++k) {
      Rng rng(derive_seed(opt.seed, (uint64_t)k));
      const std::vector<int64_t> per = apportion(input.group_counts[k], mc.mass);
      const int32_t first = i;
      for (int32_t c = 0; c < mc.count; ++c)
        for (int64_t j = 0; j < per[c]; ++j) {
          points[i] = random_point(mesh, projector, mc, c, rng);
          groups[i++] = k;
        }
      // Lloyd steps of this group alone (weights 0), so each group is well spread by itself.
      std::vector<SurfacePoint> gp(points.begin() + first, points.begin() + i);
      RpdOptions lo = ropt;
      lo.want_hessian = false;
      for (int s = 0; s < opt.lloyd_init_steps; ++s) {
        checkpoint("rpd");
        evaluate_rpd(mesh, positions_of(gp), {}, lo, rpd);
        lloyd_step(projector, rpd, opt.threads, gp);
      }
      std::copy(gp.begin(), gp.end(), points.begin() + first);
    }
    rpd = RpdResult();
  }
  double theta_sum = 0;
  for (int32_t i = 0; i < n; ++i) theta_sum += theta[groups[i]];
  std::vector<double> targets(n);
  for (int32_t i = 0; i < n; ++i) targets[i] = theta[groups[i]] * mesh.total_mass / theta_sum;
  t_init += since(t0);
  const int init_evals = evaluations;

  // ---- weight optimization with recovery from empty starting cells ----------------------------
  Rng fix_rng(derive_seed(opt.seed, 0x5eedull));
  // `for_rounds`: the combined rounds go on from the result, which then carries coupling moments.
  auto newton = [&](double tol, int max_iterations = -1, bool for_rounds = false) {
    current_phase = "weights";
    const auto tw = Clock::now();
    WeightSolverOptions wo;
    wo.tolerance = tol;
    wo.max_iterations = max_iterations > 0 ? std::min(max_iterations, opt.max_newton_iterations)
                                           : opt.max_newton_iterations;
    wo.threads = opt.threads;
    wo.triangulation_cache = &triangulation_cache;
    wo.want_moment_derivative = for_rounds;
    WeightSolverStats st;
    for (int attempt = 0;; ++attempt) {
      st = solve_weights(mesh, positions_of(points), targets, wo, checkpoint, weights, rpd);
      newton_iterations += st.iterations;
      t_solve += st.solve_seconds;
      t_rpd_newton += st.rpd_seconds;
      merges += st.component_merges;
      if (st.converged || st.iterations > 0 || attempt >= 8) break;
      if (rpd.smallest_mass() > 0) break;  // stalled, not empty
      // An empty cell at the start: first forget the weights (with W = 0 every site on S owns
      // a neighbourhood of itself), then separate the sites that still have none (duplicates).
      if (std::any_of(weights.begin(), weights.end(), [](double w) { return w != 0; })) {
        std::fill(weights.begin(), weights.end(), 0.0);
      } else {
        for (int32_t i = 0; i < n; ++i)
          if (!(rpd.mass[i] > 0)) {
            const Vec3 d(fix_rng.normal(), fix_rng.normal(), fix_rng.normal());
            points[i] = projector.project(points[i].position + (0.3 * spacing) * d);
          }
      }
      rpd = RpdResult();
    }
    t_weights += since(tw);
    return st;
  };
  auto lloyd = [&](const std::vector<uint8_t>* mask) {
    current_phase = "positions";
    const auto tp = Clock::now();
    const LloydStepStats s = lloyd_step(projector, rpd, opt.threads, points, mask);
    rpd = RpdResult();  // sites moved: the diagram must be recomputed
    t_positions += since(tp);
    return s;
  };

  // ---- interleaved optimization (Algorithm 1, lines 5-11) --------------------------------------
  int32_t warm_relaxed = 0;
  std::vector<uint8_t> regular_flags;  // randomness: regular regions seen by the last round
  int32_t regular = 0;
  double v6_before = -1;
  auto note_regularity = [&] {
    regular_flags = detect_regular_regions(rpd, &regular);
    v6_before = valence6_share(rpd);
  };
  if (!warm) {
    if (!opt.warm_start_weights) {
      // The paper's schedule: W reset to 0 and a full weight optimization in every round.
      for (rounds = 0; rounds < max_rounds;) {
        std::fill(weights.begin(), weights.end(), 0.0);
        newton(std::max(opt.tolerance, kRoundTolerance));
        note_regularity();
        const LloydStepStats s = lloyd(nullptr);
        ++rounds;
        if (s.rms_move < round_move_stop * spacing) break;
      }
    } else if (max_rounds > 0) {
      // Combined rounds (see the notes): one evaluation per round gives the Newton direction
      // and the predicted barycenters; the next evaluation checks the new state.
      double trust = kInitialTrust;
      current_phase = "weights";
      const auto t1 = Clock::now();
      checkpoint("rpd");
      evaluate_rpd(mesh, positions_of(points), weights, ropt, rpd);
      t_weights += since(t1);
      if (rpd.smallest_mass() <= 0) {  // duplicate sites: the damped solve separates them
        rpd = RpdResult();
        newton(kRecoveryTolerance, kRecoveryIterations, true);
      }
      for (rounds = 0; rounds < max_rounds;) {
        note_regularity();
        current_phase = "positions";
        const auto tp = Clock::now();
        const LloydStepStats step = combined_round(projector, rpd, targets, trust, opt.threads, nullptr, points, weights);
        rpd = RpdResult();  // sites moved: the diagram must be recomputed
        t_positions += since(tp);
        ++rounds;
        if (trace_enabled())
          std::fprintf(stderr, "[capscatter] sampler: round %d, trust %.3g, rms move %.4f spacings\n", rounds,
                       trust, step.rms_move / spacing);
        if (step.rms_move < round_move_stop * spacing || rounds >= max_rounds) break;
        const auto te = Clock::now();
        checkpoint("rpd");
        evaluate_rpd(mesh, positions_of(points), weights, ropt, rpd);
        if (rpd.smallest_mass() > 0) {
          trust = std::min(2 * trust, kMaxTrust);
        } else {
          // The step emptied a cell. Dropping only the Newton part never saved one (elk, camel:
          // measured), so start again from W = 0, where every site on S owns a neighbourhood of
          // itself, with a smaller trust region.
          trust *= 0.25;
          ++round_resets;
          std::fill(weights.begin(), weights.end(), 0.0);
          checkpoint("rpd");
          evaluate_rpd(mesh, positions_of(points), weights, ropt, rpd);
          if (rpd.smallest_mass() <= 0) {
            rpd = RpdResult();
            t_weights += since(te);
            newton(kRecoveryTolerance, kRecoveryIterations, true);  // separates duplicates
            continue;
          }
        }
        t_weights += since(te);
      }
    }
  } else {
    current_phase = "weights";
    checkpoint("rpd");
    RpdOptions first = ropt;
    first.want_moment_derivative = false;  // a touch-up goes straight to the final Newton
    evaluate_rpd(mesh, positions_of(points), weights, first, rpd);
    if (rpd.smallest_mass() > 0) {
      // A small edit (every cell within kWarmKeepLayout of its new target) is absorbed by the
      // weights alone: the layout stays exactly in place and the final Newton starts from this
      // very evaluation. A larger edit relaxes the affected samples (error above
      // kWarmErrorThreshold, and their one-ring) with kWarmRounds combined rounds.
      // Errors are measured against their median: a change of the total mass rescales every
      // target alike, which the weights absorb without any move.
      std::vector<double> err(n);
      for (int32_t i = 0; i < n; ++i) err[i] = rpd.mass[i] / targets[i] - 1;
      std::vector<double> sorted = err;
      std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.end());
      const double median = sorted[n / 2];
      double start_error = 0;
      for (int32_t i = 0; i < n; ++i) start_error = std::max(start_error, std::abs(err[i] - median));
      std::vector<uint8_t> mask(n, 0);
      if (start_error > kWarmKeepLayout)
        for (int32_t i = 0; i < n; ++i)
          if (std::abs(err[i] - median) > kWarmErrorThreshold) mask[i] = 1;
      std::vector<uint8_t> ring = mask;
      for (int32_t i = 0; i < n; ++i)
        if (mask[i])
          for (int32_t s = rpd.adj_offset[i]; s < rpd.adj_offset[i + 1]; ++s)
            if (rpd.boundary_length[s] > 0) ring[rpd.adj_index[s]] = 1;
      warm_relaxed = (int32_t)std::count(ring.begin(), ring.end(), 1);
      for (int r = 0; warm_relaxed > 0 && r < kWarmRounds && r < max_rounds; ++r) {
        if (rpd.n != n || rpd.coupling_moment.empty()) {
          checkpoint("rpd");
          evaluate_rpd(mesh, positions_of(points), weights, ropt, rpd);
          if (rpd.smallest_mass() <= 0) { rpd = RpdResult(); break; }
        }
        current_phase = "positions";
        const auto tp = Clock::now();
        combined_round(projector, rpd, targets, kInitialTrust, opt.threads, &ring, points, weights);
        rpd = RpdResult();  // sites moved: the diagram must be recomputed
        t_positions += since(tp);
        ++rounds;
      }
    } else {
      rpd = RpdResult();  // newton() recovers from the empty cells
    }
  }
  // ---- randomness improvement (paper 4.4) ------------------------------------------------------
  // Regular regions are detected on the last round's diagram (the final Lloyd move is small) and
  // perturbed before the final weight solve, which then serves both (Algorithm 1, lines 11-12).
  int32_t perturbed = 0, separated = 0;
  if (opt.randomness && !warm) {
    current_phase = "randomness";
    const auto tr = Clock::now();
    if (regular_flags.empty()) {  // no round ran: look at the current diagram
      if (rpd.n != n) { checkpoint("rpd"); evaluate_rpd(mesh, positions_of(points), weights, ropt, rpd); }
      note_regularity();
    }
    std::vector<double> sigma(n), sep(n), target(n);
    for (int32_t i = 0; i < n; ++i) {
      // Local spacing of a hexagonal packing of cells of area t_i / rho(x_i).
      double area = targets[i] * mesh.total_area / mesh.total_mass;
      if (!mesh.uniform_density) {
        const double rho = density_at(mesh, points[i].face, points[i].u, points[i].v);
        if (rho > 0) area = targets[i] / rho;
      }
      const double local = std::sqrt(2.0 * area / std::sqrt(3.0));
      sigma[i] = kNoiseSigma * local;
      sep[i] = kNoiseSeparation * local;
      target[i] = kSeparationTarget * local;
    }
    Rng rng(derive_seed(opt.seed, 0xa11ce5ull));
    perturbed = perturb_samples(projector, regular_flags, sigma, sep, rng, points).moved;
    // Then the samples too close to another one (see the notes): a few passes, each sample
    // taking the farthest of its tries.
    Rng separation_rng(derive_seed(opt.seed, 0x5e9a7a7eull));
    separated = separate_close_samples(projector, sigma, target, kSeparationPasses, separation_rng, points).moved;
    if (perturbed > 0 || separated > 0) rpd = RpdResult();  // sites moved
    t_random += since(tr);
  }
  const int evals_before_final = evaluations;
  // 0.9 of the requested tolerance: an independent evaluation of the same diagram differs in
  // rounding (about 1e-12 relative; tests/python compares against rpd_reference.py), and a
  // result sitting at 0.9999 tolerance must not fail it. (At 0.5 the second Newton step of a
  // touch-up re-run, which lands at 4-6e-5, sometimes needed a third.)
  const WeightSolverStats fin = newton(kFinalToleranceFactor * opt.tolerance);
  const int final_evals = evaluations - evals_before_final;
  if (!fin.converged)
    fail(CAPSCATTER_ERROR_NOT_CONVERGED, "weight optimization stopped at max relative capacity error " +
                                             fmt(fin.max_rel_error) + " (tolerance " + fmt(opt.tolerance) + ")");
  if (v6_before < 0) v6_before = valence6_share(rpd);

  // ---- outputs ------------------------------------------------------------------------------
  SamplerResult res;
  res.points = points;
  res.weights = weights;
  res.targets = targets;
  res.masses.assign(rpd.mass.begin(), rpd.mass.end());
  res.groups = groups;
  double max_err = 0, rms_err = 0;
  capacity_errors(rpd, targets, &max_err, &rms_err);
  int32_t hist[16] = {0}, empty = 0, hidden = 0;
  for (int32_t i = 0; i < n; ++i) {
    if (rpd.mass[i] > 0) ++hist[std::min(15, rpd.valence[i])];
    else ++empty;
    hidden += rpd.hidden[i] != 0;
  }
  std::ostringstream js;
  js << "{\"n\": " << n << ", \"groups\": " << K << ", \"warm_start\": " << (warm ? "true" : "false")
     << ", \"rounds\": " << rounds << ", \"newton_iterations\": " << newton_iterations
     << ", \"rpd_evaluations\": " << evaluations << ", \"final_solve_evaluations\": " << final_evals << ", \"triangulations_built\": " << triangulation_cache.builds
     << ", \"triangulations_reused\": " << triangulation_cache.reuses
     << ", \"triangulations_repaired\": " << triangulation_cache.repairs
     << ", \"component_merges\": " << merges
     << ", \"round_resets\": " << round_resets << ", \"init_evaluations\": " << init_evals
     << ", \"time_seconds\": {\"init\": " << fmt(t_init) << ", \"weights\": " << fmt(t_weights)
     << ", \"weights_rpd\": " << fmt(t_rpd_newton)
     << ", \"weights_linear_solve\": " << fmt(t_solve) << ", \"positions\": " << fmt(t_positions) << ", \"randomness\": " << fmt(t_random)
     << ", \"total\": " << fmt(since(t_start)) << "}"
     << ", \"max_rel_capacity_error\": " << fmt(max_err) << ", \"rms_rel_capacity_error\": " << fmt(rms_err)
     << ", \"empty_cells\": " << empty << ", \"hidden_sites\": " << hidden << ", \"valence_histogram\": [";
  for (int v = 0; v < 16; ++v) js << (v ? ", " : "") << hist[v];
  js << "], \"valence6_share_before_randomness\": " << fmt(v6_before)
     << ", \"valence6_share\": " << fmt(valence6_share(rpd)) << ", \"regular_samples\": " << regular
     << ", \"perturbed_samples\": " << perturbed << ", \"separated_moves\": " << separated << ", \"warm_relaxed_samples\": " << warm_relaxed << "}";
  res.stats_json = js.str();
  if (opt.progress && opt.progress("done", 1.0))
    fail(CAPSCATTER_ERROR_CANCELLED, "cancelled by the progress callback");
  return res;
}

}  // namespace capscatter
