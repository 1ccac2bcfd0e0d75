// capi.cpp — C ABI: version, errors, meshes, restricted power diagram.
#include <cstring>
#include <string>
#include <vector>

#include "base/buffer.h"
#include "capi/capi_guard.h"
#include "capi/capi_handles.h"
#include "capi/capi_inputs.h"
#include "capscatter.h"
#include "diagram/restricted_power_diagram.h"

namespace capscatter {

namespace {
thread_local std::string g_last_error;
}

void set_last_error(const std::string& message) { g_last_error = message; }

}  // namespace capscatter

using namespace capscatter;

extern "C" {

const char* capscatter_version(void) { return "0.1.0"; }
int capscatter_abi_version(void) { return CAPSCATTER_ABI_VERSION; }
const char* capscatter_last_error(void) { return g_last_error.c_str(); }

int capscatter_mesh_create(const double* vertices, int32_t n_vertices, const int32_t* triangles,
                           int32_t n_triangles, const double* density, capscatter_mesh** out_mesh) {
  return guarded([&] {
    if (!out_mesh) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "out_mesh is NULL");
    *out_mesh = nullptr;
    auto* handle = new capscatter_mesh{make_surface_mesh(vertices, n_vertices, triangles, n_triangles, density)};
    *out_mesh = handle;
  });
}

void capscatter_mesh_free(capscatter_mesh* mesh) {
  delete mesh;
  release_cached_buffers();  // what RPD evaluations on it kept cached (buffer.h)
}

int capscatter_mesh_measure(const capscatter_mesh* mesh, double* total_area, double* total_mass) {
  return guarded([&] {
    const SurfaceMesh& m = mesh_of(mesh);
    if (total_area) *total_area = m.total_area;
    if (total_mass) *total_mass = m.total_mass;
  });
}

void capscatter_rpd_options_defaults(capscatter_rpd_options* options) {
  if (!options) return;
  std::memset(options, 0, sizeof(*options));
  options->struct_size = sizeof(capscatter_rpd_options);
  options->threads = 0;
}

int capscatter_rpd_evaluate(const capscatter_mesh* mesh, const double* sites, const double* weights,
                            int32_t n_sites, const capscatter_rpd_options* options, double* masses,
                            double* centroids, int32_t* valences, double* energy) {
  return guarded([&] {
    const SurfaceMesh& m = mesh_of(mesh);
    RpdOptions ro = read_rpd_options(options);
    ro.want_hessian = false;
    ro.want_energy = energy != nullptr;
    std::vector<Vec3> x;
    const RpdResult r = evaluate_sites(m, sites, weights, n_sites, ro, x);
    require_finite_output(r.mass.data(), n_sites, "mass of cell");
    for (int32_t i = 0; i < n_sites; ++i) {
      const Vec3 b = r.centroid(i, x[i]);
      require_finite_output(&b.x, 1, "barycenter x of cell");
      require_finite_output(&b.y, 1, "barycenter y of cell");
      require_finite_output(&b.z, 1, "barycenter z of cell");
    }
    for (int32_t i = 0; i < n_sites; ++i) {
      if (masses) masses[i] = r.mass[i];
      if (centroids) {
        const Vec3 b = r.centroid(i, x[i]);
        centroids[3 * i] = b.x, centroids[3 * i + 1] = b.y, centroids[3 * i + 2] = b.z;
      }
      if (valences) valences[i] = r.valence[i];
    }
    if (energy) {
      double e = 0;
      for (double ei : r.energy) e += ei;
      require_finite_output(&e, 1, "energy");
      *energy = e;
    }
  });
}

int capscatter_rpd_hessian(const capscatter_mesh* mesh, const double* sites, const double* weights,
                           int32_t n_sites, const capscatter_rpd_options* options, int64_t* n_pairs,
                           int32_t* pairs, double* values) {
  return guarded([&] {
    const SurfaceMesh& m = mesh_of(mesh);
    if (!n_pairs) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "n_pairs is NULL");
    RpdOptions ro = read_rpd_options(options);
    std::vector<Vec3> x;
    const RpdResult r = evaluate_sites(m, sites, weights, n_sites, ro, x);
    // The pairs i < j with c_ij > 0, row by row.
    require_finite_output(r.coupling.data(), static_cast<int64_t>(r.coupling.size()), "Hessian coupling");
    auto for_each_pair = [&r, n_sites](auto&& f) {
      for (int32_t i = 0; i < n_sites; ++i)
        for (int32_t s = r.adj_offset[i]; s < r.adj_offset[i + 1]; ++s)
          if (r.adj_index[s] > i && r.coupling[s] > 0) f(i, s);
    };
    int64_t count = 0;
    for_each_pair([&count](int32_t, int32_t) { ++count; });
    if (!pairs) {
      *n_pairs = count;
      return;
    }
    if (*n_pairs < count) {
      const int64_t held = *n_pairs;
      *n_pairs = count;  // so a caller that guessed too small learns the size without asking again
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "pairs/values arrays hold " + std::to_string(held) +
                                                  " entries, " + std::to_string(count) + " needed");
    }
    if (!values) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "values is NULL");
    int64_t k = 0;
    for_each_pair([&](int32_t i, int32_t s) {
      pairs[2 * k] = i;
      pairs[2 * k + 1] = r.adj_index[s];
      values[k] = r.coupling[s];
      ++k;
    });
    *n_pairs = count;
  });
}

}  // extern "C"
