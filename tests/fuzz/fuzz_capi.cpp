// fuzz_capi.cpp — libFuzzer target for the C ABI: a small mesh, sites, weights and options
// built from the input (raw doubles reach NaN, inf and extremes; indices may be out of range),
// through mesh creation, RPD evaluation, the Hessian, the metrics and a short sampler run.
// Every call must return a status; on success every number handed out must be finite.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "capscatter.h"

namespace {

void require(bool ok) {
  if (!ok) __builtin_trap();
}

double any_double(FuzzedDataProvider& in, double scale) {
  switch (in.ConsumeIntegralInRange<int>(0, 3)) {
    case 0: return in.ConsumeFloatingPoint<double>();  // the whole range, NaN and inf included
    case 1: return in.ConsumeFloatingPointInRange<double>(-scale, scale);
    case 2: return static_cast<double>(in.ConsumeIntegralInRange<int>(-2, 2)) * scale;
    default: return in.ConsumeFloatingPointInRange<double>(0.0, scale);
  }
}

void all_finite(const std::vector<double>& v) {
  for (double x : v) require(std::isfinite(x));
}

void exercise(capscatter_mesh* mesh, FuzzedDataProvider& in, double scale) {
  const int32_t n = in.ConsumeIntegralInRange<int32_t>(0, 8);
  std::vector<double> sites(3 * static_cast<size_t>(n)), weights(n);
  for (double& x : sites) x = any_double(in, scale);
  for (double& w : weights) w = any_double(in, scale * scale * 0.1);
  const bool weighted = in.ConsumeBool();
  capscatter_rpd_options opt;
  capscatter_rpd_options_defaults(&opt);
  opt.threads = in.ConsumeIntegralInRange<int32_t>(-1, 2);
  if (in.ConsumeIntegralInRange<int>(0, 15) == 0) opt.struct_size = in.ConsumeIntegral<uint32_t>();

  std::vector<double> mass(n, 7.0), centroid(3 * static_cast<size_t>(n), 7.0);
  std::vector<int32_t> valence(n, 7);
  double energy = 7.0;
  if (capscatter_rpd_evaluate(mesh, sites.data(), weighted ? weights.data() : nullptr, n, &opt, mass.data(),
                              centroid.data(), valence.data(), &energy) == CAPSCATTER_OK) {
    all_finite(mass);
    all_finite(centroid);
    require(std::isfinite(energy));
    int64_t pairs = 0;
    if (capscatter_rpd_hessian(mesh, sites.data(), weighted ? weights.data() : nullptr, n, &opt, &pairs, nullptr,
                               nullptr) == CAPSCATTER_OK) {
      require(pairs >= 0);
      std::vector<int32_t> ij(2 * static_cast<size_t>(pairs) + 2);
      std::vector<double> values(static_cast<size_t>(pairs) + 1);
      if (capscatter_rpd_hessian(mesh, sites.data(), weighted ? weights.data() : nullptr, n, &opt, &pairs, ij.data(),
                                 values.data()) == CAPSCATTER_OK) {
        values.resize(static_cast<size_t>(pairs));
        all_finite(values);
      }
    }
  }
  std::vector<double> targets(n);
  for (double& t : targets) t = any_double(in, scale * scale);
  capscatter_metrics metrics;
  metrics.struct_size = sizeof metrics;
  if (capscatter_metrics_evaluate(mesh, sites.data(), weighted ? weights.data() : nullptr,
                                  in.ConsumeBool() ? targets.data() : nullptr, n, &opt, &metrics) == CAPSCATTER_OK)
    for (double x : {metrics.max_rel_capacity_error, metrics.rms_rel_capacity_error, metrics.capacity_variance,
                     metrics.delta_min, metrics.delta_avg})
      require(std::isfinite(x));

  // A short sampler run: a few samples, one or two groups, few rounds.
  const int32_t groups = in.ConsumeIntegralInRange<int32_t>(0, 2);
  std::vector<int32_t> counts(2);
  std::vector<double> capacity(2);
  for (int k = 0; k < 2; ++k) {
    counts[k] = in.ConsumeIntegralInRange<int32_t>(-1, 4);
    capacity[k] = any_double(in, 4.0);
  }
  capscatter_sampler_options so;
  capscatter_sampler_options_defaults(&so);
  so.threads = 1;
  so.seed = in.ConsumeIntegral<uint64_t>();
  so.max_rounds = in.ConsumeIntegralInRange<int32_t>(-1, 2);
  so.max_newton_iterations = in.ConsumeIntegralInRange<int32_t>(0, 20);
  so.lloyd_init_steps = in.ConsumeIntegralInRange<int32_t>(0, 2);
  so.tolerance = in.ConsumeBool() ? 1e-2 : any_double(in, 1.0);
  so.randomness = in.ConsumeBool();
  // Warm start: the caller's arrays hold one entry per requested sample (at most 8 here).
  const bool warm = in.ConsumeBool() && n > 0;
  std::vector<double> init(3 * 8), init_w(8);
  for (size_t k = 0; warm && k < init.size(); ++k) init[k] = sites[k % sites.size()];
  for (size_t k = 0; warm && k < init_w.size(); ++k) init_w[k] = weights[k % weights.size()];
  capscatter_result* result = nullptr;
  if (capscatter_sample(mesh, groups, counts.data(), in.ConsumeBool() ? capacity.data() : nullptr,
                        warm ? init.data() : nullptr, warm && weighted ? init_w.data() : nullptr, nullptr, &so,
                        &result) == CAPSCATTER_OK) {
    const int32_t count = capscatter_result_count(result);
    std::vector<double> pos(3 * static_cast<size_t>(count)), w(count), m(count);
    require(capscatter_result_samples(result, pos.data(), nullptr, w.data(), nullptr, m.data(), nullptr, nullptr,
                                      nullptr) == CAPSCATTER_OK);
    all_finite(pos);
    all_finite(w);
    all_finite(m);
  } else {
    require(result == nullptr);
  }
  capscatter_result_free(result);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider in(data, size);
  const int32_t nv = in.ConsumeIntegralInRange<int32_t>(0, 10);
  const int32_t nt = in.ConsumeIntegralInRange<int32_t>(0, 12);
  const double scale = std::ldexp(1.0, in.ConsumeIntegralInRange<int>(-300, 300));
  std::vector<double> vertices(3 * static_cast<size_t>(nv)), density(nv);
  for (double& x : vertices) x = any_double(in, scale);
  std::vector<int32_t> triangles(3 * static_cast<size_t>(nt));
  for (int32_t& v : triangles) v = in.ConsumeIntegralInRange<int32_t>(-1, nv);
  for (double& r : density) r = any_double(in, 1.0);
  const bool dense = in.ConsumeBool();
  capscatter_mesh* mesh = nullptr;
  const int status = capscatter_mesh_create(vertices.data(), nv, triangles.data(), nt,
                                            dense ? density.data() : nullptr, &mesh);
  require((status == CAPSCATTER_OK) == (mesh != nullptr));
  if (mesh) {
    double area = 0, total = 0;
    require(capscatter_mesh_measure(mesh, &area, &total) == CAPSCATTER_OK);
    require(std::isfinite(area) && area > 0 && std::isfinite(total) && total > 0);
    exercise(mesh, in, scale);
  }
  capscatter_mesh_free(mesh);
  return 0;
}
