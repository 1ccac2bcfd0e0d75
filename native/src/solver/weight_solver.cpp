// weight_solver.cpp — damped Newton on the concave F(W) (paper 4.2, Appendix B).
//
// Implementation notes
//  * Gauge. L has the constant vector of every connected component of the coupling graph in its
//    kernel (adding a constant to all weights of a component changes no cell while the component
//    touches no other one). The right-hand side is projected onto the range (its per-component
//    mean removed), a tiny diagonal shift keeps the Jacobi preconditioner finite for isolated
//    sites, and the system is solved by preconditioned conjugate gradients.
//  * Disconnected coupling graph. On a mesh made of several components far apart in 3D, the
//    cells of one mesh component never touch those of another, so Newton can only equalize the
//    errors inside each one; the total target of the sites of a component differs from the
//    component's mass by a fraction of a cell in general, and exact capacity then requires a cell
//    that reaches across the gap (a cell split into pieces). When the remaining error is mostly
//    such an aggregate imbalance, a "merge" step raises (or lowers) all weights of the worst
//    component by one offset s, found by growing s geometrically until its cells grab mass from
//    elsewhere and then bisecting until the mass moved across is between 1/4 and 3/2 of the
//    component's imbalance with no cell below the KMT threshold. A barely touching contact
//    would leave a near-singular L (tiny coupling) and Newton would crawl through hundreds of
//    damped steps; a contact of the right size gives ordinary couplings. The graph is then
//    connected there and Newton continues. Each merge joins two components, so there are at most
//    (number of components - 1) merges.
//  * Hidden sites (empty 3D power cell) and empty restricted cells only ever occur in rejected
//    line-search trials: the KMT test rejects any state whose smallest cell is below half of the
//    smallest target or current mass.
#include "solver/weight_solver.h"

#include "solver/conjugate_gradient.h"
#include "solver/smoothed_aggregation.h"

#include <Eigen/Sparse>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <cstdio>
#include <numeric>

#include "base/error.h"
#include "base/trace.h"
#include "base/union_find.h"

namespace capscatter {

void capacity_errors(const RpdResult& rpd, const std::vector<double>& targets, double* max_rel,
                     double* rms_rel, const std::vector<uint8_t>* held) {
  double mx = 0, sum2 = 0;
  int32_t free_count = rpd.n;
  for (int32_t i = 0; i < rpd.n; ++i) {
    if (held && (*held)[i]) {
      --free_count;
      continue;
    }
    const double e = std::abs(rpd.mass[i] - targets[i]) / targets[i];
    mx = std::max(mx, e);
    sum2 += e * e;
  }
  if (max_rel) *max_rel = mx;
  if (rms_rel) *rms_rel = free_count ? std::sqrt(sum2 / free_count) : 0;
}

namespace {

// A damped Newton step from a state off by e leaves no less than about this times e^2, so a
// linear solve more exact than that only costs iterations (the figures behind it are in
// bench/README.md, "Weight solver").
constexpr double kNewtonContraction = 0.1;

// Laplacians of at least this many sites are solved with the multigrid preconditioner
// (solver/smoothed_aggregation.h): below it Jacobi's iterations are few and its setup costs more
// than it saves.
constexpr int32_t kMultigridMinRows = 1000;
// A multigrid iteration costs several of Jacobi's (smoothing, residuals and transfers on every
// level), so CG reports after fewer of them.
constexpr int kMultigridReportIterations = 10;

// At most this many pairs of sites are kept at a jump of the masses in one solve (kink_pair),
// those whose jump would cut the Newton step below kKinkStep (a jump farther away the line
// search steps short of, as of any other nonlinearity).
constexpr size_t kMaxKinks = 64;
constexpr double kKinkStep = 1e-3;

// Connected components of the coupling graph (edges with c_ij > 0); returns the count.
// Held sites (optional) join nothing.
int32_t coupling_components(const RpdResult& rpd, const std::vector<uint8_t>* held, std::vector<int32_t>& comp) {
  const int32_t n = rpd.n;
  UnionFind sets(n);
  for (int32_t i = 0; i < n; ++i) {
    if (held && (*held)[i]) continue;
    for (int32_t s = rpd.adj_offset[i]; s < rpd.adj_offset[i + 1]; ++s)
      if (rpd.coupling[s] > 0 && !(held && (*held)[rpd.adj_index[s]])) sets.unite(i, rpd.adj_index[s]);
  }
  comp.assign(n, -1);
  int32_t count = 0;
  std::vector<int32_t> label(n, -1);
  for (int32_t i = 0; i < n; ++i) {
    const int32_t r = sets.find(i);
    if (label[r] < 0) label[r] = count++;
    comp[i] = label[r];
  }
  return count;
}

bool is_held(const std::vector<uint8_t>* held, int32_t i) { return held && (*held)[i]; }

// t_i - m_i, 0 for held sites.
double gradient_at(const RpdResult& rpd, const std::vector<double>& targets, const std::vector<uint8_t>* held,
                   int32_t i) {
  return is_held(held, i) ? 0.0 : targets[i] - rpd.mass[i];
}

double gradient_norm(const RpdResult& rpd, const std::vector<double>& targets, const std::vector<uint8_t>* held) {
  double s = 0;
  for (int32_t i = 0; i < rpd.n; ++i) s += gradient_at(rpd, targets, held, i) * gradient_at(rpd, targets, held, i);
  return std::sqrt(s);
}

// The smallest mass of a free cell.
double smallest_free_mass(const RpdResult& rpd, const std::vector<uint8_t>* held) {
  if (!held) return rpd.smallest_mass();
  double m = std::numeric_limits<double>::infinity();
  for (int32_t i = 0; i < rpd.n; ++i)
    if (!(*held)[i]) m = std::min(m, rpd.mass[i]);
  return m;
}

// Norm of the gradient with its mean removed on every component that is not grounded (the part
// Newton can reduce).
double projected_norm(const RpdResult& rpd, const std::vector<double>& targets, const std::vector<uint8_t>* held,
                      const CouplingLaplacian& laplacian) {
  const std::vector<int32_t>& comp = laplacian.components();
  const int32_t ncomp = laplacian.component_count();
  std::vector<double> mean(ncomp, 0.0);
  std::vector<int32_t> cnt(ncomp, 0);
  for (int32_t i = 0; i < rpd.n; ++i) { mean[comp[i]] += gradient_at(rpd, targets, held, i); ++cnt[comp[i]]; }
  for (int32_t c = 0; c < ncomp; ++c) mean[c] = laplacian.grounded(c) ? 0.0 : mean[c] / cnt[c];
  double s = 0;
  for (int32_t i = 0; i < rpd.n; ++i) {
    const double g = gradient_at(rpd, targets, held, i) - mean[comp[i]];
    s += g * g;
  }
  return std::sqrt(s);
}

// L: -c_ij off the diagonal, sum_j c_ij on it, plus a shift of 1e-12 of the largest diagonal
// that keeps the Jacobi preconditioner finite for isolated sites (see the notes on the gauge).
// Held sites (optional): their rows and columns are dmax times the identity (the scale of the
// other rows, for the preconditioned CG), a free site's couplings to them only on its diagonal.
Eigen::SparseMatrix<double> assemble_laplacian(const RpdResult& rpd, const std::vector<uint8_t>* held) {
  const int32_t n = rpd.n;
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(rpd.adj_index.size() + n);
  std::vector<double> diag(n, 0.0);
  for (int32_t i = 0; i < n; ++i) {
    if (is_held(held, i)) continue;
    for (int32_t s = rpd.adj_offset[i]; s < rpd.adj_offset[i + 1]; ++s) {
      const double c = rpd.coupling[s];
      if (c > 0) {
        if (!is_held(held, rpd.adj_index[s])) trip.emplace_back(i, rpd.adj_index[s], -c);
        diag[i] += c;
      }
    }
  }
  const double dmax = *std::max_element(diag.begin(), diag.end());
  const double shift = 1e-12 * (dmax > 0 ? dmax : 1.0);
  for (int32_t i = 0; i < n; ++i)
    if (is_held(held, i)) diag[i] = dmax > 0 ? dmax : 1.0;
  for (int32_t i = 0; i < n; ++i) trip.emplace_back(i, i, diag[i] + shift);
  Eigen::SparseMatrix<double> L(n, n);
  L.setFromTriplets(trip.begin(), trip.end());
  return L;
}

// L x = rhs (rhs already projected onto the range of L), solved by CG to a relative residual
// `forcing` (for Newton steps, inexact Newton: a loose solve far from the solution, a tight one
// near it, keeps the fast local convergence at a fraction of the CG iterations), preconditioned
// by `multigrid` when given, else by Jacobi.
void cg_solve(const Eigen::SparseMatrix<double>& L, const SmoothedAggregation* multigrid, const Eigen::VectorXd& rhs,
              Eigen::VectorXd& x, double forcing, int max_iterations, const std::function<void()>& step_done) {
  const int n = static_cast<int>(L.rows());
  TraceTimer timer;
  const int limit = max_iterations > 0 ? max_iterations : std::max(200, 4 * (int)std::sqrt((double)n) * 10);
  CgStats cg;
  if (multigrid) {
    const Preconditioner cycle = [multigrid](const Eigen::VectorXd& r, Eigen::VectorXd& z) { multigrid->apply(r, z); };
    cg = conjugate_gradient(L, rhs, x, forcing, limit, cycle, kMultigridReportIterations, step_done);
  } else {
    cg = conjugate_gradient(L, rhs, x, forcing, limit, step_done);
  }
  if (trace_enabled()) {
    char label[96];
    std::snprintf(label, sizeof label, "cg%s: %d iterations to %.2g", multigrid ? " (multigrid)" : "", cg.iterations,
                  forcing);
    timer.lap(label);
  }
}

}  // namespace

struct CouplingLaplacian::Impl {
  std::function<void()> step_done;
  std::vector<int32_t> comp, count;
  std::vector<uint8_t> grounded;  // [components]
  Eigen::SparseMatrix<double> L;
  std::shared_ptr<const SmoothedAggregation> multigrid;  // from kMultigridMinRows sites on
};

CouplingLaplacian::CouplingLaplacian(const RpdResult& rpd, const std::vector<uint8_t>* held,
                                     std::function<void()> step_done,
                                     std::shared_ptr<const SmoothedAggregation> preconditioner)
    : impl_(new Impl) {
  impl_->step_done = std::move(step_done);
  const int32_t ncomp = coupling_components(rpd, held, impl_->comp);
  impl_->count.assign(ncomp, 0);
  for (int32_t c : impl_->comp) ++impl_->count[c];
  impl_->grounded.assign(ncomp, 0);
  if (held)
    for (int32_t i = 0; i < rpd.n; ++i) {
      if ((*held)[i]) impl_->grounded[impl_->comp[i]] = 1;
      else
        for (int32_t s = rpd.adj_offset[i]; s < rpd.adj_offset[i + 1]; ++s)
          if (rpd.coupling[s] > 0 && (*held)[rpd.adj_index[s]]) impl_->grounded[impl_->comp[i]] = 1;
    }
  impl_->L = assemble_laplacian(rpd, held);
  if (preconditioner && preconditioner->rows(0) == rpd.n) {
    impl_->multigrid = std::move(preconditioner);
  } else if (rpd.n >= kMultigridMinRows) {
    TraceTimer timer;
    impl_->multigrid = std::make_shared<const SmoothedAggregation>(impl_->L, impl_->step_done);
    if (trace_enabled()) {
      char label[64];
      std::snprintf(label, sizeof label, "multigrid: %d levels", impl_->multigrid->levels());
      timer.lap(label);
    }
  }
}

bool CouplingLaplacian::grounded(int32_t component) const { return impl_->grounded[component] != 0; }

CouplingLaplacian::~CouplingLaplacian() = default;

std::shared_ptr<const SmoothedAggregation> CouplingLaplacian::multigrid() const { return impl_->multigrid; }

const std::vector<int32_t>& CouplingLaplacian::components() const { return impl_->comp; }

int32_t CouplingLaplacian::component_count() const { return static_cast<int32_t>(impl_->count.size()); }

std::vector<double> CouplingLaplacian::project(const std::vector<double>& rhs) const {
  const int32_t n = static_cast<int32_t>(impl_->comp.size());
  std::vector<double> mean(impl_->count.size(), 0.0), b(n);
  for (int32_t i = 0; i < n; ++i) mean[impl_->comp[i]] += rhs[i];
  for (int32_t i = 0; i < n; ++i)
    b[i] = impl_->grounded[impl_->comp[i]] ? rhs[i] : rhs[i] - mean[impl_->comp[i]] / impl_->count[impl_->comp[i]];
  return b;
}

void CouplingLaplacian::solve(const std::vector<double>& rhs, std::vector<double>& x, double tolerance,
                              int max_iterations) const {
  const std::vector<double> projected = project(rhs);
  const int32_t n = static_cast<int32_t>(projected.size());
  Eigen::VectorXd b = Eigen::Map<const Eigen::VectorXd>(projected.data(), n), y(n);
  cg_solve(impl_->L, impl_->multigrid.get(), b, y, tolerance, max_iterations, impl_->step_done);
  x.assign(y.data(), y.data() + n);
}

void newton_direction(const RpdResult& rpd, const std::vector<double>& targets,
                      const CouplingLaplacian& laplacian, double tolerance, int max_iterations,
                      std::vector<double>& dw, const std::vector<uint8_t>* held) {
  std::vector<double> rhs(rpd.n);
  for (int32_t i = 0; i < rpd.n; ++i) rhs[i] = gradient_at(rpd, targets, held, i);
  laplacian.solve(rhs, dw, tolerance, max_iterations);
  if (held)
    for (int32_t i = 0; i < rpd.n; ++i)
      if ((*held)[i]) dw[i] = 0;
}

std::vector<double> glued_direction(const RpdResult& rpd, const std::vector<double>& gradient,
                                    const std::vector<uint8_t>* held, const std::vector<SitePair>& glued,
                                    double tolerance, int max_iterations,
                                    const std::function<void()>& step_done) {
  const int32_t n = rpd.n;
  UnionFind sets(n);
  for (const SitePair& p : glued) sets.unite(p[0], p[1]);
  std::vector<int32_t> unknown(n), label(n, -1);
  int32_t m = 0;
  for (int32_t i = 0; i < n; ++i) {
    const int32_t r = sets.find(i);
    if (label[r] < 0) label[r] = m++;
    unknown[i] = label[r];
  }
  std::vector<std::vector<int32_t>> members(m);
  for (int32_t i = 0; i < n; ++i) members[unknown[i]].push_back(i);
  RpdResult reduced;  // the coupling graph of the unknowns, all CouplingLaplacian reads
  reduced.n = m;
  reduced.adj_offset.assign(m + 1, 0);
  std::vector<uint8_t> reduced_held(held ? m : 0, 0);
  std::vector<double> rhs(m, 0.0);
  for (int32_t u = 0; u < m; ++u) {
    for (int32_t i : members[u]) {
      rhs[u] += gradient[i];
      if (held && (*held)[i]) reduced_held[u] = 1;
      for (int32_t s = rpd.adj_offset[i]; s < rpd.adj_offset[i + 1]; ++s)
        if (unknown[rpd.adj_index[s]] != u) {
          reduced.adj_index.push_back(unknown[rpd.adj_index[s]]);
          reduced.coupling.push_back(rpd.coupling[s]);
        }
    }
    reduced.adj_offset[u + 1] = (int32_t)reduced.adj_index.size();
  }
  const CouplingLaplacian laplacian(reduced, held ? &reduced_held : nullptr, step_done);
  std::vector<double> x, dw(n);
  laplacian.solve(rhs, x, tolerance, max_iterations);
  for (int32_t i = 0; i < n; ++i) dw[i] = x[unknown[i]];
  return dw;
}

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The solver's evaluations (the sites stay, the weights change): checkpoint, count, time.
struct TrialEvaluator {
  const SurfaceMesh& mesh;
  const std::vector<Vec3>& sites;
  RpdOptions options;
  const Checkpoint& checkpoint;
  WeightSolverStats& stats;

  void operator()(const std::vector<double>& w, RpdResult& out) {
    if (checkpoint) checkpoint();
    const auto t0 = std::chrono::steady_clock::now();
    evaluate_rpd(mesh, sites, w, options, out);
    stats.rpd_seconds += seconds_since(t0);
    ++stats.evaluations;
  }
};

// The gradient t - m over the coupling components: its part inside them (what Newton reduces,
// squared norm within2) and their aggregate imbalances (what only a merge step reduces).
struct GradientSplit {
  std::vector<double> gradient;          // [n] t - m
  std::vector<double> gsum, tsum, msum;  // per component: sums of t - m, t, m
  double within2 = 0, aggregate2 = 0;
  double worst_aggregate = 0;            // largest |sum (t - m)| / sum t...
  int32_t worst = -1;                    // ...and its component
};

GradientSplit split_gradient(const RpdResult& rpd, const std::vector<double>& targets,
                             const CouplingLaplacian& laplacian, const std::vector<uint8_t>* held) {
  const int32_t n = rpd.n, ncomp = laplacian.component_count();
  const std::vector<int32_t>& comp = laplacian.components();
  GradientSplit g;
  g.gradient.resize(n);
  g.gsum.assign(ncomp, 0.0);
  g.tsum.assign(ncomp, 0.0);
  g.msum.assign(ncomp, 0.0);
  std::vector<int32_t> cnt(ncomp, 0);
  for (int32_t i = 0; i < n; ++i) {
    g.gradient[i] = gradient_at(rpd, targets, held, i);
    if (is_held(held, i)) continue;
    g.gsum[comp[i]] += targets[i] - rpd.mass[i];
    g.tsum[comp[i]] += targets[i];
    g.msum[comp[i]] += rpd.mass[i];
    ++cnt[comp[i]];
  }
  for (double r : laplacian.project(g.gradient)) g.within2 += r * r;
  for (int32_t c = 0; c < ncomp; ++c) {
    if (laplacian.grounded(c)) continue;  // its imbalance is Newton's (and held sites have none)
    g.aggregate2 += g.gsum[c] * g.gsum[c] / cnt[c];
    const double rel = std::abs(g.gsum[c]) / g.tsum[c];
    if (rel > g.worst_aggregate) {
      g.worst_aggregate = rel;
      g.worst = c;
    }
  }
  return g;
}

// Merge step (see the notes): all weights of component g.worst offset by one s, grown
// geometrically until its cells take mass from elsewhere, then bisected until the mass moved
// is between 1/4 and 3/2 of its imbalance with no cell below `threshold`. On success
// (wtrial, trial) is the new state.
bool merge_step(const std::vector<double>& weights, const std::vector<int32_t>& comp, const GradientSplit& g,
                double area_per_site, double min_target, double threshold, const std::vector<uint8_t>* held,
                TrialEvaluator& evaluate, std::vector<double>& wtrial, RpdResult& trial) {
  const int32_t n = static_cast<int32_t>(weights.size()), worst = g.worst;
  const double sign = g.gsum[worst] > 0 ? 1.0 : -1.0;
  double s = area_per_site, lo = 0, hi = -1;
  for (int k = 0; k < 200; ++k) {
    if (hi > 0) s = 0.5 * (lo + hi);
    for (int32_t i = 0; i < n; ++i) wtrial[i] = weights[i] + (comp[i] == worst ? sign * s : 0.0);
    evaluate(wtrial, trial);
    double m = 0;
    for (int32_t i = 0; i < n; ++i) if (comp[i] == worst) m += trial.mass[i];
    const bool crossed = std::abs(m - g.msum[worst]) > 1e-10 * std::max(g.msum[worst], min_target);
    // Mass moved into the component (positive in the wanted direction), against its need.
    const double moved = sign * (m - g.msum[worst]), need = std::abs(g.gsum[worst]);
    const bool keeps_cells = smallest_free_mass(trial, held) >= threshold;
    if (crossed && keeps_cells && moved >= 0.25 * need && moved <= 1.5 * need) return true;
    if (crossed && (!keeps_cells || moved > 1.5 * need)) hi = s; else lo = s;
    if (hi < 0) s *= 4;
    if (hi > 0 && hi - lo <= 1e-15 * hi) break;
  }
  return false;
}

// Whether the trial step alpha dw puts a free cell i below the KMT threshold while, along it, a
// free neighbour j of i (in `rpd`) reaches w_j - w_i = |x_j - x_i|^2 within kKinkStep of the full
// step dw (the first to reach it, as (i, j) in `pair`). Reason: beyond that value the power of j
// is below that of i on the whole plane through x_i normal to x_j - x_i, so a face of i's cell
// lying in that plane (x_i on an edge or corner of S, x_j straight out of that face: a sample on
// a feature curve leaving the face at a right angle) changes owner at once. The masses jump
// there, and a direction that raises w_j - w_i past it empties the cell at any step beyond that
// point: the line search only creeps towards it.
bool kink_pair(const RpdResult& rpd, const RpdResult& trial, const std::vector<Vec3>& sites,
               const std::vector<double>& weights, const std::vector<double>& dw, double alpha, double threshold,
               const std::vector<uint8_t>* held, const std::vector<uint8_t>& kink_sites, SitePair& pair) {
  int32_t i = -1;
  for (int32_t k = 0; k < rpd.n; ++k)
    if (!is_held(held, k) && (i < 0 || trial.mass[k] < trial.mass[i])) i = k;
  if (i < 0 || !kink_sites[i] || !(trial.mass[i] < threshold)) return false;
  double first = kKinkStep;
  bool found = false;
  for (int32_t s = rpd.adj_offset[i]; s < rpd.adj_offset[i + 1]; ++s) {
    const int32_t j = rpd.adj_index[s];
    const double d2 = norm2(sites[j] - sites[i]), gap = d2 - (weights[j] - weights[i]), rate = dw[j] - dw[i];
    if (is_held(held, j) || !(gap > 0) || !(alpha * rate >= gap)) continue;
    if (gap / rate <= first) first = gap / rate, pair = {i, j}, found = true;
  }
  return found;
}

// Damped Newton step (KMT, see weight_solver.h): L dw = t - m by CG, then halving from twice
// the last accepted step until the trial keeps every cell above `threshold` and decreases the
// gradient enough, or until the step is below min_step. On success (wtrial, trial) is the new
// state and last_alpha its step. kinks (in/out): the pairs found at a jump of the masses (kink_pair) so far in the solve; the
// direction keeps the weight difference of those it would raise (glued_direction), and a trial
// that meets a new one adds it and is tried again along the new direction.
bool newton_step(const RpdResult& rpd, const std::vector<double>& targets, const std::vector<double>& weights,
                 const CouplingLaplacian& laplacian, const GradientSplit& g, double tolerance, double threshold,
                 const std::vector<uint8_t>* held, TrialEvaluator& evaluate, double& last_alpha,
                 double min_step, const std::vector<uint8_t>* kink_sites, std::vector<SitePair>& kinks,
                 std::vector<double>& wtrial, RpdResult& trial) {
  const int32_t n = rpd.n, ncomp = laplacian.component_count();
  WeightSolverStats& stats = evaluate.stats;
  const auto t0 = std::chrono::steady_clock::now();
  // Forcing term: the inexact solve adds about forcing * e to the next error, so
  // forcing = next / (20 e) (capped at 1e-2) keeps it to 5% of the error the step can reach,
  // next = max(tolerance, kNewtonContraction e^2): any step whose Newton model reaches the
  // tolerance actually reaches it (a rule that assumes the next error is e^2 can leave a step
  // just short of it and cost an evaluation), and a step from far away, which cannot reach it,
  // is not solved to a residual far below what it will leave.
  const double e = std::max(stats.max_rel_error, 1e-300);
  const double next = std::max(tolerance, kNewtonContraction * e * e);
  const double forcing = std::min(1e-2, std::max(1e-10, 0.05 * next / e));
  std::vector<double> dw;
  laplacian.solve(g.gradient, dw, forcing, -1);
  std::vector<SitePair> glued;
  for (const SitePair& p : kinks)
    if (dw[p[1]] > dw[p[0]]) glued.push_back(p);
  if (!glued.empty()) dw = glued_direction(rpd, g.gradient, held, glued, forcing, -1, evaluate.options.step_done);
  stats.solve_seconds += seconds_since(t0);
  if (evaluate.options.step_done) evaluate.options.step_done();
  const double pnorm = std::sqrt(g.within2), gnorm = gradient_norm(rpd, targets, held);
  // Start from twice the last accepted step: on strongly nonlinear states (thin parts of a
  // mesh) the full step keeps failing, and each rejected trial costs one evaluation.
  double alpha = std::min(1.0, 2 * last_alpha);
  for (int k = 0; k < 40 && alpha >= min_step; ++k, alpha *= 0.5) {
    for (int32_t i = 0; i < n; ++i) wtrial[i] = weights[i] + alpha * dw[i];
    evaluate(wtrial, trial);
    if (trace_enabled())
      std::fprintf(stderr, "[capscatter] newton: error %.3g, step %.3g, smallest cell / threshold %.3g\n",
                   stats.max_rel_error, alpha, smallest_free_mass(trial, held) / threshold);
    SitePair kink;
    if (kink_sites && kink_pair(rpd, trial, evaluate.sites, weights, dw, alpha, threshold, held, *kink_sites, kink) &&
        std::find(glued.begin(), glued.end(), kink) == glued.end()) {
      const bool known = std::find(kinks.begin(), kinks.end(), kink) != kinks.end();
      if (!known && kinks.size() >= kMaxKinks) continue;
      if (!known) kinks.push_back(kink);
      glued.push_back(kink);
      const auto ts = std::chrono::steady_clock::now();
      dw = glued_direction(rpd, g.gradient, held, glued, forcing, -1, evaluate.options.step_done);
      stats.solve_seconds += seconds_since(ts);
      alpha *= 2;  // the same step length again, along the new direction
      continue;
    }
    if (smallest_free_mass(trial, held) < threshold) continue;
    // KMT decrease test, on the part of the gradient Newton acts on (equal to the full gradient
    // when the coupling graph is connected).
    const double tnorm = ncomp > 1 ? projected_norm(trial, targets, held, laplacian)
                                   : gradient_norm(trial, targets, held);
    if (trace_enabled())
      std::fprintf(stderr, "[capscatter] newton: gradient ratio %.3g (accepted if <= %.3g)\n",
                   tnorm / (ncomp > 1 ? pnorm : gnorm), 1 - 0.5 * alpha);
    if (tnorm <= (1 - 0.5 * alpha) * (ncomp > 1 ? pnorm : gnorm)) {
      last_alpha = alpha;
      return true;
    }
  }
  return false;
}

}  // namespace

WeightSolverStats solve_weights(const SurfaceMesh& mesh, const std::vector<Vec3>& sites,
                                const std::vector<double>& targets, const WeightSolverOptions& options,
                                const Checkpoint& checkpoint, std::vector<double>& weights,
                                RpdResult& rpd) {
  const int32_t n = (int32_t)sites.size();
  WeightSolverStats stats;
  RpdOptions ropt;
  ropt.threads = options.threads;
  ropt.want_hessian = true;
  ropt.triangulation_cache = options.triangulation_cache;
  ropt.clip_cache = options.clip_cache;
  ropt.want_moment_derivative = options.want_moment_derivative;
  ropt.step_done = options.step_done;
  TrialEvaluator evaluate{mesh, sites, ropt, checkpoint, stats};
  if (weights.size() != (size_t)n) weights.assign(n, 0.0);
  if (rpd.n != n || rpd.mass.size() != (size_t)n) evaluate(weights, rpd);
  const std::vector<uint8_t>* held = options.held;
  if (smallest_free_mass(rpd, held) <= 0) {
    capacity_errors(rpd, targets, &stats.max_rel_error, nullptr, held);
    return stats;  // not converged: an empty cell at the start (see header)
  }
  double min_target = std::numeric_limits<double>::infinity();
  for (int32_t i = 0; i < n; ++i)
    if (!is_held(held, i)) min_target = std::min(min_target, targets[i]);
  const double area_per_site = mesh.total_area / std::max(1, n);
  RpdResult trial;
  double last_alpha = 1;
  std::vector<SitePair> kinks;
  std::vector<double> wtrial(n);
  std::shared_ptr<const SmoothedAggregation> multigrid;  // built at the first step (CouplingLaplacian)
  for (;;) {
    capacity_errors(rpd, targets, &stats.max_rel_error, nullptr, held);
    if (stats.max_rel_error <= options.tolerance) { stats.converged = true; return stats; }
    if (stats.iterations >= options.max_iterations) return stats;
    const CouplingLaplacian laplacian(rpd, held, options.step_done, multigrid);
    multigrid = laplacian.multigrid();
    const GradientSplit g = split_gradient(rpd, targets, laplacian, held);
    const double threshold = 0.5 * std::min(min_target, smallest_free_mass(rpd, held));
    bool accepted;
    if (laplacian.component_count() > 1 && g.within2 < g.aggregate2 &&
        g.worst_aggregate > 0.1 * options.tolerance) {
      accepted = merge_step(weights, laplacian.components(), g, area_per_site, min_target, threshold, held,
                            evaluate, wtrial, trial);
      if (accepted) ++stats.component_merges;
    } else {
      accepted = newton_step(rpd, targets, weights, laplacian, g, options.tolerance, threshold, held, evaluate,
                             last_alpha, options.min_step, options.kink_sites, kinks, wtrial, trial);
    }
    if (!accepted) return stats;
    std::swap(rpd, trial);
    weights.swap(wtrial);
    ++stats.iterations;
  }
}

}  // namespace capscatter
