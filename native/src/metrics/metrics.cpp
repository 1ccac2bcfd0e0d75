// metrics.cpp — see metrics.h for the definitions. Sums run sequentially in site order, so the
// numbers are bit-identical whatever the thread count (the RPD and the neighbour search are
// deterministic too).
#include "metrics/metrics.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "base/error.h"
#include "geometry/nearest_neighbours.h"

namespace capscatter {

namespace {

void check_finite(const std::vector<double>& v, const char* what) {
  for (size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
           std::string(what) + "[" + std::to_string(i) + "] is not finite");
}

}  // namespace

Metrics metrics_from_rpd(const SurfaceMesh& mesh, const std::vector<Vec3>& sites,
                         const std::vector<double>& targets, const RpdResult& rpd, int threads) {
  const int64_t n = static_cast<int64_t>(sites.size());
  if (n < 1) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "metrics need at least one site");
  if (!targets.empty() && static_cast<int64_t>(targets.size()) != n)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "targets size differs from the number of sites");
  if (static_cast<int64_t>(rpd.mass.size()) != n || static_cast<int64_t>(rpd.valence.size()) != n)
    fail(CAPSCATTER_ERROR_INTERNAL, "RPD result does not match the sites");
  for (size_t i = 0; i < targets.size(); ++i)
    if (!std::isfinite(targets[i]) || !(targets[i] > 0))
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
           "target capacity " + std::to_string(i) + " is not a positive number");

  Metrics m;
  m.n = static_cast<int32_t>(n);
  m.mass.assign(rpd.mass.begin(), rpd.mass.end());
  m.target = targets.empty() ? std::vector<double>(n, mesh.total_mass / static_cast<double>(n)) : targets;
  m.rel_error.resize(n);
  m.valence.resize(n);
  double sum_rel2 = 0, sum_abs2 = 0;
  for (int64_t i = 0; i < n; ++i) {
    const double d = m.mass[i] - m.target[i];
    const double e = d / m.target[i];
    m.rel_error[i] = e;
    m.max_rel_capacity_error = std::max(m.max_rel_capacity_error, std::fabs(e));
    sum_rel2 += e * e;
    sum_abs2 += d * d;
    if (m.mass[i] > 0) {
      m.valence[i] = rpd.valence[i];
      ++m.valence_histogram[std::min<int32_t>(rpd.valence[i], 15)];
    } else {
      m.valence[i] = 0;
      ++m.empty_cells;
    }
  }
  m.rms_rel_capacity_error = std::sqrt(sum_rel2 / static_cast<double>(n));
  m.capacity_variance = std::sqrt(sum_abs2 / static_cast<double>(n)) / mesh.total_mass;

  m.hex_spacing = std::sqrt(2.0 * mesh.total_area / (std::sqrt(3.0) * static_cast<double>(n)));
  m.nn_distance = nearest_neighbour_distances(sites, threads);
  if (n >= 2) {
    double dmin = m.nn_distance[0], dsum = 0;
    for (double d : m.nn_distance) {
      dmin = std::min(dmin, d);
      dsum += d;
    }
    m.delta_min = dmin / m.hex_spacing;
    m.delta_avg = dsum / static_cast<double>(n) / m.hex_spacing;
  }
  return m;
}

Metrics evaluate_metrics(const SurfaceMesh& mesh, const std::vector<Vec3>& sites,
                         const std::vector<double>& weights, const std::vector<double>& targets,
                         int threads) {
  if (sites.empty()) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "metrics need at least one site");
  if (!weights.empty() && weights.size() != sites.size())
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "weights size differs from the number of sites");
  for (size_t i = 0; i < sites.size(); ++i)
    if (!std::isfinite(sites[i].x) || !std::isfinite(sites[i].y) || !std::isfinite(sites[i].z))
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "site " + std::to_string(i) + " is not finite");
  check_finite(weights, "weights");
  RpdOptions options;
  options.threads = threads;
  options.want_hessian = false;
  options.want_energy = false;
  RpdResult rpd;
  evaluate_rpd(mesh, sites, weights, options, rpd);
  return metrics_from_rpd(mesh, sites, targets, rpd, threads);
}

}  // namespace capscatter
