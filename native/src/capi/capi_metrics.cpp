// capi_metrics.cpp — C ABI of the quality metrics (capscatter_metrics_evaluate).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "capi/capi_guard.h"
#include "capi/capi_handles.h"
#include "capi/capi_inputs.h"
#include "capscatter.h"
#include "metrics/metrics.h"

using namespace capscatter;

extern "C" {

int capscatter_metrics_evaluate(const capscatter_mesh* mesh, const double* sites,
                                const double* weights, const double* targets, int32_t n_sites,
                                const capscatter_rpd_options* options,
                                capscatter_metrics* out_metrics) {
  return guarded([&] {
    const SurfaceMesh& m = mesh_of(mesh);
    if (!out_metrics) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "out_metrics is NULL");
    const uint32_t size = out_metrics->struct_size;
    if (size < sizeof(uint32_t) || size > sizeof(capscatter_metrics))
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
           "out_metrics->struct_size is " + std::to_string(size) +
               "; set it to sizeof(capscatter_metrics)");
    const RpdOptions ro = read_rpd_options(options);
    std::vector<Vec3> x;
    std::vector<double> w, t;
    read_sites(m, sites, weights, n_sites, x, w);
    if (targets) t.assign(targets, targets + n_sites);
    const Metrics r = evaluate_metrics(m, x, w, t, ro.threads);
    for (const double v : {r.max_rel_capacity_error, r.rms_rel_capacity_error, r.capacity_variance,
                           r.delta_min, r.delta_avg})
      if (!std::isfinite(v))
        fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
             "the metrics are not finite for these targets (a target far beyond the total mass "
             "of the mesh?)");

    capscatter_metrics full;
    std::memset(&full, 0, sizeof(full));
    full.struct_size = size;
    full.n = r.n;
    full.empty_cells = r.empty_cells;
    full.max_rel_capacity_error = r.max_rel_capacity_error;
    full.rms_rel_capacity_error = r.rms_rel_capacity_error;
    full.capacity_variance = r.capacity_variance;
    full.delta_min = r.delta_min;
    full.delta_avg = r.delta_avg;
    for (int k = 0; k < 16; ++k) full.valence_histogram[k] = r.valence_histogram[k];
    // An older caller's smaller struct gets the fields it knows (all or nothing: only now).
    std::memcpy(out_metrics, &full, size);
  });
}

}  // extern "C"
