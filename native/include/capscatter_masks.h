/* capscatter_masks.h — the C ABI of density masks and derived meshes: part of libcapscatter and
 * of its ABI version (CAPSCATTER_ABI_VERSION), declared apart from capscatter.h so that the
 * library's internals, which need only capscatter.h, do not depend on it.
 *
 * Masks are factors in [0, 1] per triangle corner that multiply a density; a per-corner density
 * becomes the sampler's per-vertex one by capscatter_split_corners. Conventions (status codes,
 * capscatter_last_error, options structs with struct_size) as in capscatter.h. */
#ifndef CAPSCATTER_MASKS_H
#define CAPSCATTER_MASKS_H

#include "capscatter.h"

#ifdef __cplusplus
extern "C" {
#endif

enum {
  CAPSCATTER_MASK_SLOPE = 0,    /* per face: degrees between its normal (by winding) and +Z */
  CAPSCATTER_MASK_ALTITUDE = 1, /* per vertex: z + z_offset */
  CAPSCATTER_MASK_AVOID = 2,    /* per vertex: the distance d to a zone */
  CAPSCATTER_MASK_ATTRACT = 3   /* 1 - AVOID */
};
typedef struct capscatter_mask {
  uint32_t struct_size; /* sizeof(capscatter_mask) */
  int32_t kind;         /* CAPSCATTER_MASK_* */
  double low, high;     /* SLOPE, ALTITUDE: 1 in [low, high]; AVOID/ATTRACT: distance = low */
  double falloff;       /* SLOPE, ALTITUDE: linear to 0 over falloff outside [low, high];
                           AVOID: 0 for d < low, linear to 1 at low + falloff (0: a step);
                           ATTRACT: the opposite */
  double z_offset;      /* ALTITUDE: added to z (a frame shifted from the world's) */
} capscatter_mask;
/* Domains (INVALID_ARGUMENT otherwise): SLOPE low, high, falloff in [0, 180]; ALTITUDE low,
 * high, z_offset in [-1e12, 1e12], falloff in [0, 1e12]; AVOID/ATTRACT low, falloff in
 * [0, 1e12]; low <= high for SLOPE and ALTITUDE. */
CAPSCATTER_API void capscatter_mask_defaults(capscatter_mask* mask);
/* The mask at every triangle corner of the mesh: out_corner_values [3*n_triangles]. `zone` is
 * required for AVOID/ATTRACT, ignored otherwise. threads: 0 = all cores. */
CAPSCATTER_API int capscatter_mask_evaluate(const capscatter_mesh* mesh,
                                            const capscatter_mask* mask,
                                            const capscatter_zone* zone, int32_t threads,
                                            double* out_corner_values);

/* A per-vertex density carrying per-corner values exactly, as a derived mesh (the
 * capscatter_refined_* accessors of capscatter.h): corner_values [3*n_triangles] (corner k of
 * triangle f at 3 f + k, finite). Each vertex keeps its index and its first corner's value;
 * corners with another value get a copy of the vertex per distinct value, appended in
 * (vertex, value) order; unused vertices get 0. Triangles keep their order and corners. */
CAPSCATTER_API int capscatter_split_corners(const capscatter_mesh* mesh,
                                            const double* corner_values,
                                            capscatter_refined** out_refined);
/* For each triangle of a derived mesh (capscatter_exclusion_refine, capscatter_split_corners)
 * the input triangle it lies in, parent_face [n_triangles], and its corners' barycentrics
 * (u, v) there, corner_uv [6*n_triangles] (either may be NULL): a sample (face, u, v) on the
 * derived mesh maps back to the input. */
CAPSCATTER_API int capscatter_refined_parents(const capscatter_refined* refined,
                                              int32_t* parent_face, double* corner_uv);

#ifdef __cplusplus
}
#endif

#endif /* CAPSCATTER_MASKS_H */
