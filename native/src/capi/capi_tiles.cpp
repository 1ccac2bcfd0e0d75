// capi_tiles.cpp — C ABI of the tiled-scatter pieces: box clipping, closest points, cell reach,
// windows.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "capi/capi_guard.h"
#include "capi/capi_handles.h"
#include "capi/capi_inputs.h"
#include "capscatter.h"
#include "geometry/box_clip.h"
#include "geometry/surface_projection.h"
#include "sampling/window_solve.h"

using namespace capscatter;

namespace {

XyBox read_box(const double* box) {
  if (!box) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "box is NULL");
  const XyBox b{box[0], box[1], box[2], box[3]};
  check_box(b);
  return b;
}

void check_threads(int32_t threads) {
  if (threads < 0 || threads > 1024)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "threads must be in [0, 1024] (0 = all cores), not " + std::to_string(threads));
}

WindowOptions read_window_options(const capscatter_window_options* given) {
  const capscatter_window_options o = read_options(given, capscatter_window_options_defaults);
  check_threads(o.threads);
  if (!(o.tolerance > 0 && o.tolerance < 1)) {
    char text[32];
    std::snprintf(text, sizeof text, "%.17g", o.tolerance);
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, std::string("tolerance must be in (0, 1), not ") + text);
  }
  if (o.lloyd_rounds < 0 || o.lloyd_rounds > 10000)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "lloyd_rounds must be in [0, 10000], not " + std::to_string(o.lloyd_rounds));
  if (o.max_newton_iterations < 1)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "max_newton_iterations must be >= 1, not " + std::to_string(o.max_newton_iterations));
  if (o.randomness != 0 && o.randomness != 1)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "randomness must be 0 or 1, not " + std::to_string(o.randomness));
  if (o.seed > 2147483647ull)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "seed must be in [0, 2^31 - 1], not " + std::to_string(o.seed));
  WindowOptions w;
  w.randomness = o.randomness != 0;
  w.seed = o.seed;
  w.threads = o.threads;
  w.tolerance = o.tolerance;
  w.lloyd_rounds = o.lloyd_rounds;
  w.max_newton_iterations = o.max_newton_iterations;
  if (o.progress) {
    const capscatter_progress_fn fn = o.progress;
    void* user = o.progress_user_data;
    w.progress = [fn, user](const char* phase, double fraction) { return fn(user, phase, fraction) != 0; };
  }
  return w;
}

}  // namespace

extern "C" {

int capscatter_mesh_clip_box(const capscatter_mesh* mesh, const double* box, capscatter_mesh** out_mesh) {
  return guarded([&] {
    if (!out_mesh) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "out_mesh is NULL");
    *out_mesh = nullptr;
    const SurfaceMesh& m = mesh_of(mesh);
    const ClippedMesh c = clip_to_box(m, read_box(box));
    if (c.triangles.empty()) fail(CAPSCATTER_ERROR_INVALID_MESH, "no part of the surface lies over the box");
    auto* handle = new capscatter_mesh{make_surface_mesh(
        c.vertices.data(), (int32_t)c.density.size(), c.triangles.data(), (int32_t)(c.triangles.size() / 3),
        m.uniform_density ? nullptr : c.density.data())};
    *out_mesh = handle;
  });
}

int capscatter_mesh_box_mass(const capscatter_mesh* mesh, const double* box, double* out_mass) {
  return guarded([&] {
    if (!out_mass) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "out_mass is NULL");
    *out_mass = box_mass(mesh_of(mesh), read_box(box));
  });
}

int capscatter_mesh_locate(const capscatter_mesh* mesh, const double* points, int32_t n_points, int32_t threads,
                           double* out_positions, double* out_normals, int32_t* out_faces,
                           double* out_barycentric) {
  return guarded([&] {
    const SurfaceMesh& m = mesh_of(mesh);
    check_threads(threads);
    if (n_points < 0 || (n_points > 0 && !points))
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "points must be given for n_points >= 1");
    const std::vector<Vec3> q = read_points(points, n_points);
    check_sites(m, q.data(), nullptr, n_points, "point");
    SurfaceProjector projector(m);
    std::vector<SurfacePoint> found;
    projector.project_all(q, threads, found);
    for (int32_t i = 0; i < n_points; ++i) {
      const SurfacePoint& p = found[i];
      if (out_positions) for (int k = 0; k < 3; ++k) out_positions[3 * i + k] = p.position[k];
      if (out_normals) for (int k = 0; k < 3; ++k) out_normals[3 * i + k] = p.normal[k];
      if (out_faces) out_faces[i] = p.face;
      if (out_barycentric) { out_barycentric[2 * i] = p.u; out_barycentric[2 * i + 1] = p.v; }
    }
  });
}

int capscatter_rpd_reach(const capscatter_mesh* mesh, const double* sites, const double* weights, int32_t n_sites,
                         const capscatter_rpd_options* options, const double* box, double* out_reach,
                         double* out_box_reach) {
  return guarded([&] {
    const SurfaceMesh& m = mesh_of(mesh);
    if (out_box_reach && !box) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "out_box_reach needs a box");
    RpdOptions ro = read_rpd_options(options);
    ro.want_hessian = false;
    XyBox b{};
    if (box) {
      b = read_box(box);
      ro.reach_box = &b;
    }
    std::vector<Vec3> x;
    const RpdResult r = evaluate_sites(m, sites, weights, n_sites, ro, x);
    require_finite_output(r.reach.data(), n_sites, "reach of cell");
    if (out_reach) std::copy(r.reach.begin(), r.reach.end(), out_reach);
    if (box) require_finite_output(r.box_reach.data(), n_sites, "reach of cell over the box");
    if (out_box_reach) std::copy(r.box_reach.begin(), r.box_reach.end(), out_box_reach);
  });
}

void capscatter_window_options_defaults(capscatter_window_options* o) {
  if (!o) return;
  std::memset(o, 0, sizeof *o);
  const WindowOptions d;
  o->struct_size = sizeof *o;
  o->threads = d.threads;
  o->tolerance = d.tolerance;
  o->lloyd_rounds = d.lloyd_rounds;
  o->max_newton_iterations = d.max_newton_iterations;
  o->randomness = d.randomness ? 1 : 0;
  o->seed = d.seed;
}

int capscatter_window_solve(const capscatter_mesh* window, const double* sites, const double* weights,
                            const double* targets, const uint8_t* held, int32_t n_sites,
                            const capscatter_window_options* options, double* out_positions, double* out_weights,
                            double* out_masses, double* out_max_rel_error) {
  return guarded([&] {
    const SurfaceMesh& m = mesh_of(window);
    const WindowOptions wo = read_window_options(options);
    if (n_sites < 1 || !sites || !weights || !targets || !held)
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "sites, weights, targets and held must be given for n_sites >= 1");
    const std::vector<Vec3> x = read_points(sites, n_sites);
    const std::vector<double> w(weights, weights + n_sites), t(targets, targets + n_sites);
    std::vector<uint8_t> h(n_sites);
    for (int32_t i = 0; i < n_sites; ++i) {
      if (held[i] > 1) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "held[" + std::to_string(i) + "] must be 0 or 1");
      h[i] = held[i];
    }
    const WindowResult r = solve_window(m, x, w, t, h, wo);
    for (int32_t i = 0; i < n_sites; ++i) {
      if (out_positions) for (int k = 0; k < 3; ++k) out_positions[3 * i + k] = r.positions[i][k];
      if (out_weights) out_weights[i] = r.weights[i];
      if (out_masses) out_masses[i] = r.masses[i];
    }
    if (out_max_rel_error) *out_max_rel_error = r.max_rel_error;
  });
}

}  // extern "C"
