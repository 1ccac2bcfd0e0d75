// capi_sampler.cpp — C ABI of the sampler (capscatter_sample, capscatter_result_*).
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "base/buffer.h"
#include "capi/capi_guard.h"
#include "capi/capi_handles.h"
#include "capi/capi_inputs.h"
#include "capscatter.h"
#include "sampling/sampler.h"

struct capscatter_result {
  capscatter::SamplerResult result;
};

using namespace capscatter;

namespace {

// The sampler options' domains, as capscatter.h states them. The add-on's parameter table
// (addon/capacity_scatter/parameters.py) states the same ones; tests/addon/test_native_domains.py
// checks at every bound that the two agree.
void check_sampler_options(const capscatter_sampler_options& o) {
  if (o.threads < 0 || o.threads > 1024)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "threads must be in [0, 1024] (0 = all cores), not " + std::to_string(o.threads));
  if (o.seed > (uint64_t)INT32_MAX)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "seed must be in [0, 2147483647], not " + std::to_string(o.seed));
  if (!(o.tolerance > 0 && o.tolerance < 1)) {
    char text[32];
    std::snprintf(text, sizeof text, "%.17g", o.tolerance);
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, std::string("tolerance must be in (0, 1), not ") + text);
  }
  if (o.max_rounds < -1 || o.max_rounds > 10000)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
         "max_rounds must be -1 (automatic) or in [0, 10000], not " + std::to_string(o.max_rounds));
}

// The feature edge pairs [2 n] (validated against the mesh by the sampler).
std::vector<MeshEdge> read_feature_edges(const int32_t* pairs, int32_t n) {
  if (n < 0) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "n_feature_edges must be >= 0, not " + std::to_string(n));
  if (n > 0 && !pairs)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "feature_edges is NULL but n_feature_edges is " + std::to_string(n));
  std::vector<MeshEdge> edges(n);
  for (int32_t k = 0; k < n; ++k) edges[k] = {pairs[2 * k], pairs[2 * k + 1]};
  return edges;
}

}  // namespace

extern "C" {

void capscatter_sampler_options_defaults(capscatter_sampler_options* o) {
  if (!o) return;
  std::memset(o, 0, sizeof *o);
  const SamplerOptions d;
  o->struct_size = sizeof *o;
  o->threads = d.threads;
  o->seed = d.seed;
  o->tolerance = d.tolerance;
  o->max_rounds = d.max_rounds;
  o->max_newton_iterations = d.max_newton_iterations;
  o->lloyd_init_steps = d.lloyd_init_steps;
  o->randomness = d.randomness ? 1 : 0;
  o->warm_start_weights = d.warm_start_weights ? 1 : 0;
  o->progress = nullptr;
  o->progress_user_data = nullptr;
}

int capscatter_sample(const capscatter_mesh* mesh, int32_t n_groups, const int32_t* group_counts,
                      const double* group_capacity, const double* init_positions,
                      const double* init_weights, const int32_t* init_groups,
                      const capscatter_sampler_options* options, capscatter_result** out_result) {
  return capscatter_sample_located(mesh, n_groups, group_counts, group_capacity, init_positions,
                                   init_weights, init_groups, nullptr, nullptr, options, out_result);
}

int capscatter_sample_located(const capscatter_mesh* mesh, int32_t n_groups, const int32_t* group_counts,
                              const double* group_capacity, const double* init_positions,
                              const double* init_weights, const int32_t* init_groups,
                              const int32_t* init_faces, const double* init_barycentric,
                              const capscatter_sampler_options* options, capscatter_result** out_result) {
  return capscatter_sample_features(mesh, n_groups, group_counts, group_capacity, init_positions, init_weights,
                                    init_groups, init_faces, init_barycentric, nullptr, 0, options, out_result);
}

int capscatter_sample_features(const capscatter_mesh* mesh, int32_t n_groups, const int32_t* group_counts,
                               const double* group_capacity, const double* init_positions,
                               const double* init_weights, const int32_t* init_groups,
                               const int32_t* init_faces, const double* init_barycentric,
                               const int32_t* feature_edges, int32_t n_feature_edges,
                               const capscatter_sampler_options* options, capscatter_result** out_result) {
  // A run's evaluations keep their large buffers cached for the next one (buffer.h); the run is
  // over when this returns, whatever its status: hand the memory back.
  struct ReleaseOnReturn {
    ~ReleaseOnReturn() { release_cached_buffers(); }
  } release;
  return guarded([&] {
    if (!out_result) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "out_result is NULL");
    *out_result = nullptr;
    const SurfaceMesh& m = mesh_of(mesh);
    const capscatter_sampler_options o = read_options(options, capscatter_sampler_options_defaults);
    check_sampler_options(o);
    if (n_groups < 1) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "n_groups must be >= 1 (got " + std::to_string(n_groups) + ")");
    if (!group_counts) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "group_counts is NULL");
    SamplerInput in;
    in.group_counts.assign(group_counts, group_counts + n_groups);
    int64_t n = 0;
    for (int32_t c : in.group_counts) n += c > 0 ? c : 0;
    if (n > INT32_MAX) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "total sample count overflows int32");
    if (group_capacity) in.group_capacity.assign(group_capacity, group_capacity + n_groups);
    if (!init_positions && (init_weights || init_groups))
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "init_weights/init_groups given without init_positions");
    if (init_positions) {
      for (int32_t c : in.group_counts)
        if (c < 1) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "every group count must be >= 1");
      in.init_positions = read_points(init_positions, n);
      if (init_weights) in.init_weights.assign(init_weights, init_weights + n);
      if (init_groups) in.init_groups.assign(init_groups, init_groups + n);
      if ((init_faces != nullptr) != (init_barycentric != nullptr))
        fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "init_faces and init_barycentric go together");
      if (init_faces) {
        in.init_faces.assign(init_faces, init_faces + n);
        in.init_uv.assign(init_barycentric, init_barycentric + 2 * n);
      }
    } else if (init_faces || init_barycentric) {
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "init_faces/init_barycentric given without init_positions");
    }
    in.feature_edges = read_feature_edges(feature_edges, n_feature_edges);
    SamplerOptions so;
    so.threads = o.threads;
    so.seed = o.seed;
    so.tolerance = o.tolerance;
    so.max_rounds = o.max_rounds;
    so.max_newton_iterations = o.max_newton_iterations;
    so.lloyd_init_steps = o.lloyd_init_steps;
    so.randomness = o.randomness != 0;
    so.warm_start_weights = o.warm_start_weights != 0;
    if (o.progress) {
      const capscatter_progress_fn fn = o.progress;
      void* user = o.progress_user_data;
      so.progress = [fn, user](const char* phase, double fraction) { return fn(user, phase, fraction) != 0; };
    }
    auto* handle = new capscatter_result{run_sampler(m, in, so)};
    *out_result = handle;
  });
}

void capscatter_result_free(capscatter_result* result) { delete result; }

int32_t capscatter_result_count(const capscatter_result* result) {
  return result ? (int32_t)result->result.points.size() : 0;
}

int capscatter_result_samples(const capscatter_result* result, double* positions, double* normals,
                              double* weights, double* capacities, double* masses, int32_t* groups,
                              int32_t* faces, double* barycentric) {
  return guarded([&] {
    if (!result) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "result handle is NULL");
    const SamplerResult& r = result->result;
    const size_t n = r.points.size();
    for (size_t i = 0; i < n; ++i) {
      const SurfacePoint& p = r.points[i];
      if (positions) { positions[3 * i] = p.position.x; positions[3 * i + 1] = p.position.y; positions[3 * i + 2] = p.position.z; }
      if (normals) { normals[3 * i] = p.normal.x; normals[3 * i + 1] = p.normal.y; normals[3 * i + 2] = p.normal.z; }
      if (weights) weights[i] = r.weights[i];
      if (capacities) capacities[i] = r.targets[i];
      if (masses) masses[i] = r.masses[i];
      if (groups) groups[i] = r.groups[i];
      if (faces) faces[i] = p.face;
      if (barycentric) { barycentric[2 * i] = p.u; barycentric[2 * i + 1] = p.v; }
    }
  });
}

int capscatter_result_stats_json(const capscatter_result* result, char* buffer, size_t buffer_size,
                                 size_t* needed) {
  return guarded([&] {
    if (!result) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "result handle is NULL");
    const std::string& s = result->result.stats_json;
    if (needed) *needed = s.size() + 1;
    if (buffer && buffer_size > 0) {
      const size_t k = std::min(buffer_size - 1, s.size());
      std::memcpy(buffer, s.data(), k);
      buffer[k] = '\0';
    }
  });
}

}  // extern "C"
