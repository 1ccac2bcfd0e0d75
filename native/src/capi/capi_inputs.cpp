// capi_inputs.cpp — see capi_inputs.h.
#include "capi/capi_inputs.h"

#include <cmath>
#include <string>

#include "base/error.h"
#include "capi/capi_guard.h"

namespace capscatter {

std::vector<Vec3> read_points(const double* xyz, int64_t n) {
  std::vector<Vec3> x(n);
  for (int64_t i = 0; i < n; ++i) x[i] = Vec3(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
  return x;
}

void read_sites(const SurfaceMesh& mesh, const double* sites, const double* weights, int32_t n,
                std::vector<Vec3>& x, std::vector<double>& w) {
  if (n < 1) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "n_sites must be >= 1 (got " + std::to_string(n) + ")");
  if (!sites) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "sites is NULL");
  x = read_points(sites, n);
  if (weights) w.assign(weights, weights + n);
  else w.clear();
  check_sites(mesh, x.data(), weights, n, "site");
}

RpdResult evaluate_sites(const SurfaceMesh& mesh, const double* sites, const double* weights, int32_t n,
                         const RpdOptions& ro, std::vector<Vec3>& x) {
  std::vector<double> w;
  read_sites(mesh, sites, weights, n, x, w);
  RpdResult r;
  evaluate_rpd(mesh, x, w, ro, r);
  return r;
}

void require_finite_output(const double* v, int64_t count, const char* what) {
  for (int64_t i = 0; i < count; ++i)
    if (!std::isfinite(v[i]))
      fail(CAPSCATTER_ERROR_INTERNAL, std::string(what) + " " + std::to_string(i) + " is not finite");
}

RpdOptions read_rpd_options(const capscatter_rpd_options* given) {
  const capscatter_rpd_options o = read_options(given, capscatter_rpd_options_defaults);
  if (o.threads < 0) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "threads must be >= 0 (0 = all cores)");
  RpdOptions r;
  r.threads = o.threads;
  return r;
}

}  // namespace capscatter
