// capi_zone.cpp — C ABI of zones, masks and derived meshes: distances to geometry, procedural
// masks per corner, corner splitting and exclusion by refinement.
#include <algorithm>
#include <memory>

#include "capi/capi_guard.h"
#include "capi/capi_handles.h"
#include "geometry/corner_split.h"
#include "geometry/density_masks.h"
#include "geometry/distance_field.h"
#include "geometry/exclusion_refinement.h"

using namespace capscatter;

struct capscatter_zone {
  DistanceField field;
};

struct capscatter_refined {
  DerivedMesh mesh;
};

namespace {
const DistanceField& zone_of(const capscatter_zone* zone) {
  if (!zone) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "zone handle is NULL");
  return zone->field;
}
const DerivedMesh& refined_of(const capscatter_refined* refined) {
  if (!refined) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "refined mesh handle is NULL");
  return refined->mesh;
}
void check_threads(int32_t threads) {
  if (threads < 0 || threads > 1024)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "threads must be in [0, 1024]");
}
}  // namespace

extern "C" {

int capscatter_zone_create(const double* vertices, int32_t n_vertices, const int32_t* triangles,
                           int32_t n_triangles, const int32_t* edges, int32_t n_edges,
                           capscatter_zone** out_zone) {
  return guarded([&] {
    if (!out_zone) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "out_zone is NULL");
    *out_zone = nullptr;
    *out_zone = new capscatter_zone{
        DistanceField(vertices, n_vertices, triangles, n_triangles, edges, n_edges)};
  });
}

void capscatter_zone_free(capscatter_zone* zone) { delete zone; }

int capscatter_zone_distance(const capscatter_zone* zone, const double* points, int32_t n_points,
                             int32_t threads, double* out_distance) {
  return guarded([&] {
    const DistanceField& field = zone_of(zone);
    check_threads(threads);
    if (n_points < 0 || (n_points > 0 && (!points || !out_distance)))
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "points and out_distance are required");
    std::vector<Vec3> q(n_points);
    for (int32_t i = 0; i < n_points; ++i)
      q[i] = Vec3{points[3 * int64_t(i)], points[3 * int64_t(i) + 1], points[3 * int64_t(i) + 2]};
    const std::vector<double> d = field.distances(q, threads);
    std::copy(d.begin(), d.end(), out_distance);
  });
}

int capscatter_exclusion_refine(const capscatter_mesh* mesh, const capscatter_zone* zone,
                                double distance, double tolerance, int32_t threads,
                                capscatter_refined** out_refined) {
  return guarded([&] {
    if (!out_refined) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "out_refined is NULL");
    *out_refined = nullptr;
    const SurfaceMesh& m = mesh_of(mesh);
    const DistanceField& field = zone_of(zone);
    check_threads(threads);
    *out_refined = new capscatter_refined{exclude_zone(m, field, distance, tolerance, threads)};
  });
}

int capscatter_refined_size(const capscatter_refined* refined, int32_t* n_vertices,
                            int32_t* n_triangles) {
  return guarded([&] {
    const DerivedMesh& m = refined_of(refined);
    if (n_vertices) *n_vertices = int32_t(m.vertices.size());
    if (n_triangles) *n_triangles = int32_t(m.faces.size());
  });
}

int capscatter_refined_arrays(const capscatter_refined* refined, double* vertices,
                              int32_t* triangles, double* density) {
  return guarded([&] {
    const DerivedMesh& m = refined_of(refined);
    if (vertices)
      for (size_t v = 0; v < m.vertices.size(); ++v) {
        vertices[3 * v] = m.vertices[v].x;
        vertices[3 * v + 1] = m.vertices[v].y;
        vertices[3 * v + 2] = m.vertices[v].z;
      }
    if (triangles)
      for (size_t f = 0; f < m.faces.size(); ++f)
        std::copy(m.faces[f].begin(), m.faces[f].end(), triangles + 3 * f);
    if (density) std::copy(m.density.begin(), m.density.end(), density);
  });
}

int capscatter_refined_parents(const capscatter_refined* refined, int32_t* parent_face,
                               double* corner_uv) {
  return guarded([&] {
    const DerivedMesh& m = refined_of(refined);
    if (parent_face) std::copy(m.parent.begin(), m.parent.end(), parent_face);
    if (corner_uv)
      for (size_t f = 0; f < m.parent_uv.size(); ++f)
        for (int k = 0; k < 3; ++k) {
          corner_uv[6 * f + 2 * k] = m.parent_uv[f][k][0];
          corner_uv[6 * f + 2 * k + 1] = m.parent_uv[f][k][1];
        }
  });
}

void capscatter_refined_free(capscatter_refined* refined) { delete refined; }

void capscatter_mask_defaults(capscatter_mask* mask) {
  if (!mask) return;
  *mask = capscatter_mask{};
  mask->struct_size = sizeof(capscatter_mask);
  mask->kind = CAPSCATTER_MASK_SLOPE;
}

int capscatter_mask_evaluate(const capscatter_mesh* mesh, const capscatter_mask* mask,
                             const capscatter_zone* zone, int32_t threads,
                             double* out_corner_values) {
  return guarded([&] {
    const SurfaceMesh& m = mesh_of(mesh);
    if (!mask) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "mask is NULL");
    if (!out_corner_values) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "out_corner_values is NULL");
    check_threads(threads);
    const capscatter_mask o = read_options(mask, capscatter_mask_defaults);
    const DensityMask spec{o.kind, o.low, o.high, o.falloff, o.z_offset};
    const auto values = mask_corner_values(m, spec, zone ? &zone->field : nullptr, threads);
    for (size_t f = 0; f < values.size(); ++f)
      std::copy(values[f].begin(), values[f].end(), out_corner_values + 3 * f);
  });
}

int capscatter_split_corners(const capscatter_mesh* mesh, const double* corner_values,
                             capscatter_refined** out_refined) {
  return guarded([&] {
    if (!out_refined) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "out_refined is NULL");
    *out_refined = nullptr;
    const SurfaceMesh& m = mesh_of(mesh);
    if (!corner_values) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "corner_values is NULL");
    std::vector<std::array<double, 3>> values(m.faces.size());
    for (size_t f = 0; f < values.size(); ++f)
      for (int k = 0; k < 3; ++k) values[f][k] = corner_values[3 * f + k];
    *out_refined = new capscatter_refined{split_corners(m.vertices, m.faces, values)};
  });
}

}  // extern "C"
