/*
 * capscatter.h — the C ABI of libcapscatter (Capacity Scatter).
 *
 * Capacity-constrained blue-noise sampling on triangle meshes, after
 *   S. Zhang, J. Guo, H. Zhang, X. Jia, D.-M. Yan, J.-H. Yong, P. Wonka,
 *   "Capacity Constrained Blue-Noise Sampling on Surfaces", Computers & Graphics 2016.
 *
 * Conventions
 *  - Every function that can fail returns an int status (CAPSCATTER_OK == 0). On failure,
 *    capscatter_last_error() returns a one-line, human-readable message for the calling thread.
 *    No C++ exception ever crosses this boundary, and no function aborts the process.
 *  - Arrays are plain, caller-owned, C-contiguous: points are float64 xyz triples, triangles are
 *    int32 index triples. Output arrays are written only when the call succeeds (all or nothing).
 *  - Handles (capscatter_mesh, capscatter_result) are opaque; free them with their _free function.
 *    A mesh is immutable after creation and may be used from several threads at once.
 *  - Option structs start with `struct_size`; fill them with the matching _defaults() function,
 *    then change fields. Fields may be appended in later versions (the ABI version then stays
 *    compatible); older callers pass a smaller struct_size and get defaults for the new fields.
 *  - Units: lengths are those of the input vertices; masses are integrals of density over area
 *    (density is dimensionless per-vertex, so mass == area for uniform density 1).
 *  - Determinism: for the same inputs and seed, outputs are bit-identical whatever `threads` is.
 */
#ifndef CAPSCATTER_H
#define CAPSCATTER_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(_WIN32)
#define CAPSCATTER_API __declspec(dllexport)
#else
#define CAPSCATTER_API __attribute__((visibility("default")))
#endif

/* Bumped only on incompatible changes (removed/reordered fields or functions). */
#define CAPSCATTER_ABI_VERSION 1

enum capscatter_status {
  CAPSCATTER_OK = 0,
  CAPSCATTER_ERROR_INVALID_ARGUMENT = 1, /* null pointer, bad count, bad ratio, bad option */
  CAPSCATTER_ERROR_INVALID_MESH = 2,     /* NaN/inf, index out of range, no faces, zero area */
  CAPSCATTER_ERROR_ZERO_MASS = 3,        /* density integrates to zero */
  CAPSCATTER_ERROR_CANCELLED = 4,        /* the progress callback asked to stop */
  CAPSCATTER_ERROR_NOT_CONVERGED = 5,    /* iteration limit reached before the tolerance */
  CAPSCATTER_ERROR_OUT_OF_MEMORY = 6,
  CAPSCATTER_ERROR_INTERNAL = 7          /* a bug: please report the message */
};

/* Library version string, e.g. "0.1.0". */
CAPSCATTER_API const char* capscatter_version(void);
/* CAPSCATTER_ABI_VERSION the library was built with; callers must check it matches theirs. */
CAPSCATTER_API int capscatter_abi_version(void);
/* Message of the last failed call on this thread ("" if none). Valid until the next call. */
CAPSCATTER_API const char* capscatter_last_error(void);

/* Progress callback: `phase` is a short static label ("init", "weights", "positions",
 * "randomness", "features" (capscatter_sample_features), "rpd"), `fraction` in [0, 1] is a rough overall estimate. Return non-zero to
 * cancel: the running call then returns CAPSCATTER_ERROR_CANCELLED and produces no result.
 * Called from the thread that made the call, never concurrently. */
typedef int (*capscatter_progress_fn)(void* user_data, const char* phase, double fraction);

/* ---------------------------------------------------------------------------------------------
 * Surface mesh
 * ------------------------------------------------------------------------------------------- */
typedef struct capscatter_mesh capscatter_mesh;

/* Create a mesh from arrays.
 *  vertices  [3*n_vertices] float64 xyz
 *  triangles [3*n_triangles] int32 vertex indices (0-based)
 *  density   [n_vertices] float64 >= 0, linear over each triangle; NULL means 1 everywhere.
 * Degenerate (zero-area) triangles, open boundaries, several components and non-manifold edges
 * are accepted. Errors: NaN/inf coordinates or density, negative density, index out of range,
 * no triangles, zero total area (INVALID_MESH), zero total mass (ZERO_MASS). */
CAPSCATTER_API int capscatter_mesh_create(const double* vertices, int32_t n_vertices,
                                          const int32_t* triangles, int32_t n_triangles,
                                          const double* density, capscatter_mesh** out_mesh);
/* Frees the mesh, and hands back to the system the scratch memory that RPD evaluations keep
 * cached between calls (tens of MB per 100K sites; capscatter_sample releases its own). */
CAPSCATTER_API void capscatter_mesh_free(capscatter_mesh* mesh);
/* Total area and total mass (integral of density); either pointer may be NULL. */
CAPSCATTER_API int capscatter_mesh_measure(const capscatter_mesh* mesh, double* total_area,
                                           double* total_mass);

/* ---------------------------------------------------------------------------------------------
 * Restricted power diagram (RPD): cells of weighted sites, clipped exactly to the surface.
 * ------------------------------------------------------------------------------------------- */
typedef struct capscatter_rpd_options {
  uint32_t struct_size; /* sizeof(capscatter_rpd_options) */
  int32_t threads;      /* 0 = all cores */
} capscatter_rpd_options;

CAPSCATTER_API void capscatter_rpd_options_defaults(capscatter_rpd_options* options);

/* Evaluate the restricted power diagram of n_sites weighted sites (power distance
 * |p - x_i|^2 - w_i). Sites need not lie on the surface.
 *  sites     [3*n_sites] xyz;  weights [n_sites] or NULL (all 0, i.e. a restricted Voronoi diagram)
 * Outputs (each may be NULL):
 *  masses    [n_sites]   integral of density over the restricted cell (0 for an empty cell)
 *  centroids [3*n_sites] density-weighted barycenter b_i (the site itself for an empty cell)
 *  valences  [n_sites]   number of cells sharing a boundary of positive length (RRT valence)
 *  energy    [1]         sum_i integral over cell i of density * |p - x_i|^2
 * options may be NULL (defaults). */
CAPSCATTER_API int capscatter_rpd_evaluate(const capscatter_mesh* mesh, const double* sites,
                                           const double* weights, int32_t n_sites,
                                           const capscatter_rpd_options* options, double* masses,
                                           double* centroids, int32_t* valences, double* energy);

/* Newton Hessian of the restricted cell masses with respect to the weights (paper, Appendix B,
 * Theorem 6), as the list of off-diagonal couplings c_ij = -d m_i / d w_j (symmetric, >= 0):
 *   c_ij = sum over triangles t of (integral of density along the boundary piece of cells i, j
 *          in t) / (2 |x_j - x_i| projected onto the plane of t),   i < j, c_ij > 0 only.
 * Then d m_i / d w_j = -c_ij (j != i) and d m_i / d w_i = sum_j c_ij.
 * Call with pairs == NULL to get the count in *n_pairs; then with arrays of that size:
 *  pairs [2*n_pairs] int32 (i, j) with i < j, sorted;  values [n_pairs] float64 c_ij.
 * Arrays smaller than the count (*n_pairs on entry) give CAPSCATTER_ERROR_INVALID_ARGUMENT with
 * the count in *n_pairs and the arrays unspecified, so one call with a guessed size suffices
 * when the guess is large enough. */
CAPSCATTER_API int capscatter_rpd_hessian(const capscatter_mesh* mesh, const double* sites,
                                          const double* weights, int32_t n_sites,
                                          const capscatter_rpd_options* options, int64_t* n_pairs,
                                          int32_t* pairs, double* values);

/* ---------------------------------------------------------------------------------------------
 * Sampler: the paper's Algorithm 1 (initialization, Newton weight optimization, position
 * relaxation, randomness improvement), with capacity groups (paper section 3.3).
 * ------------------------------------------------------------------------------------------- */
typedef struct capscatter_sampler_options {
  uint32_t struct_size;          /* sizeof(capscatter_sampler_options) */
  int32_t threads;               /* [0, 1024], 0 = all cores */
  uint64_t seed;                 /* [0, 2^31 - 1]: RNG seed for initialization and randomness
                                    improvement */
  double tolerance;              /* (0, 1): max relative capacity error |m_i - t_i| / t_i;
                                    default 1e-4 */
  int32_t max_rounds;            /* [0, 10000] caps the outer rounds of (weights, positions), 0 =
                                    none (the initial layout, solved for the capacities);
                                    default -1 = automatic: 12 with randomness (rounds stop once
                                    the layout moves by < 2% of the spacing), 60 without
                                    (< 0.25%: the regular CCVT) */
  int32_t max_newton_iterations; /* per weight optimization; default 100 */
  int32_t lloyd_init_steps;      /* Lloyd steps after random initialization; default 3 */
  int32_t randomness;            /* non-zero: randomness improvement (paper 4.4); default 1 */
  int32_t warm_start_weights;    /* non-zero: keep weights between rounds; default 1 */
  capscatter_progress_fn progress; /* may be NULL */
  void* progress_user_data;
} capscatter_sampler_options;

CAPSCATTER_API void capscatter_sampler_options_defaults(capscatter_sampler_options* options);

typedef struct capscatter_result capscatter_result;

/* Run the sampler.
 *  n_groups >= 1 capacity groups; group_counts [n_groups] >= 1 samples each (total n = sum);
 *  group_capacity [n_groups] > 0 relative capacities theta_k (NULL: all 1). Targets are
 *  t_i = theta_k * c with c chosen so that sum_i t_i = total mass.
 *  Warm start (all three NULL for a cold start): init_positions [3n], init_weights [n] (may be
 *  NULL even when positions are given), init_groups [n] group index of each initial sample
 *  (NULL: samples are assigned to groups in order). Positions are projected onto the surface.
 * On success *out_result owns the samples; on any failure (including cancel) nothing is
 * allocated and *out_result is NULL. */
CAPSCATTER_API int capscatter_sample(const capscatter_mesh* mesh, int32_t n_groups,
                                     const int32_t* group_counts, const double* group_capacity,
                                     const double* init_positions, const double* init_weights,
                                     const int32_t* init_groups,
                                     const capscatter_sampler_options* options,
                                     capscatter_result** out_result);

/* capscatter_sample with a located warm start: init_faces [n] and init_barycentric [2n] give the
 * triangle and (u, v) of each initial position, as capscatter_result_samples returns them. A
 * sample whose (face, u, v) reproduces its position (within 1e-9 of the bounding-box diagonal)
 * is placed there without a closest-point search (a touch-up re-run then builds no search
 * structure at all); any other sample is projected. init_positions must be given. */
CAPSCATTER_API int capscatter_sample_located(const capscatter_mesh* mesh, int32_t n_groups,
                                             const int32_t* group_counts, const double* group_capacity,
                                             const double* init_positions, const double* init_weights,
                                             const int32_t* init_groups, const int32_t* init_faces,
                                             const double* init_barycentric,
                                             const capscatter_sampler_options* options,
                                             capscatter_result** out_result);

/* capscatter_sample_located with feature curves (paper section 5, "Feature Preserving"):
 * n_feature_edges >= 0 mesh edges as vertex index pairs feature_edges [2*n_feature_edges] (NULL
 * when 0), e.g. from capscatter_feature_edges. Each pair must be an edge of a triangle of the mesh
 * (else INVALID_ARGUMENT naming it); order and duplicates do not matter; edges with no mass on
 * either side are left out. During the optimization, the samples whose restricted power cells
 * the curves cross (over at least half a local spacing, or that lie within 0.3 local spacings of
 * a curve) are projected onto the curves; every corner (a vertex ending a curve, joining three
 * or more, or where a curve turns by more than 60 degrees) holds one sample, the nearest one at
 * the start, for the whole run, except that corners within one local spacing of one with more
 * feature edges (ties: the lower vertex index) share its sample, and a curve between two such
 * corners shorter than 2 spacings is not kept (more corners holding a sample than samples is
 * INVALID_ARGUMENT); the other samples on a curve keep 0.7 local spacings (along it) from the
 * corners ending it (they sit at its middle on a curve shorter than 1.4). Capacities are exact
 * to the tolerance as without features (a run whose final solve does not get there is
 * NOT_CONVERGED). The init_* arrays are those of
 * capscatter_sample_located (all NULL for a cold start). */
CAPSCATTER_API int capscatter_sample_features(const capscatter_mesh* mesh, int32_t n_groups,
                                              const int32_t* group_counts, const double* group_capacity,
                                              const double* init_positions, const double* init_weights,
                                              const int32_t* init_groups, const int32_t* init_faces,
                                              const double* init_barycentric, const int32_t* feature_edges,
                                              int32_t n_feature_edges,
                                              const capscatter_sampler_options* options,
                                              capscatter_result** out_result);

CAPSCATTER_API void capscatter_result_free(capscatter_result* result);
CAPSCATTER_API int32_t capscatter_result_count(const capscatter_result* result);
/* Copy the samples out; any pointer may be NULL.
 *  positions [3n], normals [3n] (interpolated vertex normals, unit), weights [n] power weights,
 *  capacities [n] target capacity t_i, masses [n] achieved cell mass m_i, groups [n],
 *  faces [n] containing triangle (index into the input triangles), barycentric [2n] (u, v) with
 *  p = (1-u-v) a + u b + v c for the triangle (a, b, c). */
CAPSCATTER_API int capscatter_result_samples(const capscatter_result* result, double* positions,
                                             double* normals, double* weights, double* capacities,
                                             double* masses, int32_t* groups, int32_t* faces,
                                             double* barycentric);
/* Run statistics as a JSON object (UTF-8, NUL-terminated). Writes at most buffer_size bytes;
 * *needed (may be NULL) receives the full size including the NUL. */
CAPSCATTER_API int capscatter_result_stats_json(const capscatter_result* result, char* buffer,
                                                size_t buffer_size, size_t* needed);

/* Feature edges of the mesh for capscatter_sample_features: the edges whose two
 * triangles' normals differ by more than angle_degrees (in [0, 180]; negative: none by angle;
 * the triangles' orientation is taken into account), every non-manifold edge when the angle is
 * given, and, when boundary is non-zero, the open-boundary edges (one triangle). Degenerate
 * triangles count for nothing.
 * Call with edges == NULL to get the count in *n_edges; then with edges [2 * *n_edges] int32:
 * pairs (a, b) with a < b, sorted. A too small *n_edges on input is INVALID_ARGUMENT. */
CAPSCATTER_API int capscatter_feature_edges(const capscatter_mesh* mesh, double angle_degrees,
                                            int32_t boundary, int64_t* n_edges, int32_t* edges);

/* ---------------------------------------------------------------------------------------------
 * Adaptive density from the local feature size (the paper's "adaptive" density, 1 / lfs^2).
 * ------------------------------------------------------------------------------------------- */
/* Per-vertex local feature size lfs (distance to the medial axis, estimated from the poles of the
 * Voronoi diagram of a dense sampling of the surface; clamped to [0.005, 1] x the bounding-box
 * diagonal, then made 1-Lipschitz along the mesh edges: lfs(v) <= lfs(u) + |uv|) and the density
 *   rho(v) = (lfs_min / lfs(v))^(2 strength),   strength in [0, 2],
 * lfs_min the smallest lfs of a vertex used by a triangle (so max rho = 1; strength 0 is uniform,
 * 1 the paper's 1 / lfs^2). The mesh's own density is not used; to combine lfs with a painted
 * density, multiply the two per vertex and create a mesh with the product.
 * Outputs (either may be NULL): out_lfs [n_vertices], out_density [n_vertices].
 * Deterministic: a function of the mesh's vertices and triangles alone. */
CAPSCATTER_API int capscatter_density_lfs(const capscatter_mesh* mesh, double strength,
                                          double* out_lfs, double* out_density);

/* ---------------------------------------------------------------------------------------------
 * Zones: distances to geometry, and exclusion (zero density within a distance of a zone).
 * ------------------------------------------------------------------------------------------- */
typedef struct capscatter_zone capscatter_zone;
/* A zone is a set of triangles [3*n_triangles], edges [2*n_edges] (int32 indices into vertices
 * [3*n_vertices], float64) and isolated points (the vertices no triangle or edge uses);
 * zero-area triangles count as their edges. Errors (INVALID_ARGUMENT): no vertices, non-finite
 * coordinates, an index out of range. */
CAPSCATTER_API int capscatter_zone_create(const double* vertices, int32_t n_vertices,
                                          const int32_t* triangles, int32_t n_triangles,
                                          const int32_t* edges, int32_t n_edges,
                                          capscatter_zone** out_zone);
CAPSCATTER_API void capscatter_zone_free(capscatter_zone* zone);
/* Euclidean distance from each of points [3*n_points] to the zone: out_distance [n_points].
 * threads: 0 = all cores (the result does not depend on it). */
CAPSCATTER_API int capscatter_zone_distance(const capscatter_zone* zone, const double* points,
                                            int32_t n_points, int32_t threads,
                                            double* out_distance);

typedef struct capscatter_refined capscatter_refined;
/* Exclusion: the mesh's density made zero within `distance` (>= 0) of the zone, exactly: the
 * triangles meeting the band are refined by midpoint subdivision (conforming) until their
 * longest edge is at most `tolerance` (> 0), then the density is set to zero at each vertex v
 * with d(v) < distance + L(v) (L(v): the longest edge at v). Every triangle that keeps density
 * then lies entirely at distance >= `distance` from the zone, and the density is unchanged
 * where d >= distance + 2 tolerance (vertices zeroed have d < distance + tolerance). The
 * refined mesh keeps the input's vertices first, the triangles' winding, and the density's
 * linear interpolation outside the band. Errors (INVALID_ARGUMENT): a bad distance or
 * tolerance, a refinement beyond 20M triangles (raise the tolerance). */
CAPSCATTER_API int capscatter_exclusion_refine(const capscatter_mesh* mesh,
                                               const capscatter_zone* zone, double distance,
                                               double tolerance, int32_t threads,
                                               capscatter_refined** out_refined);
/* Sizes, then the arrays (vertices [3*n_vertices], triangles [3*n_triangles], density
 * [n_vertices]; each may be NULL) of a refined mesh. */
CAPSCATTER_API int capscatter_refined_size(const capscatter_refined* refined,
                                           int32_t* n_vertices, int32_t* n_triangles);
CAPSCATTER_API int capscatter_refined_arrays(const capscatter_refined* refined, double* vertices,
                                             int32_t* triangles, double* density);
CAPSCATTER_API void capscatter_refined_free(capscatter_refined* refined);

/* ---------------------------------------------------------------------------------------------
 * Tiled scatters: the pieces a runner needs to split one scatter into tiles and windows that
 * separate processes or machines solve (the bpy-free runner addon/capscatter_tiles/).
 * ------------------------------------------------------------------------------------------- */
/* The part of the surface over an axis-aligned box of the xy plane, box [4] = x0, x1, y0, y1
 * (x0 <= x1, y0 <= y1; infinite bounds allowed; z is not bounded): every triangle clipped
 * exactly by the four half-spaces, the density interpolated linearly at the new vertices, pieces
 * of neighbouring triangles sharing their vertices. *out_mesh is a new mesh (capscatter_mesh_free)
 * with uniform density when `mesh` has it. Errors: a NaN bound or an empty interval
 * (INVALID_ARGUMENT), no surface or no mass in the box (INVALID_MESH, ZERO_MASS). */
CAPSCATTER_API int capscatter_mesh_clip_box(const capscatter_mesh* mesh, const double* box,
                                            capscatter_mesh** out_mesh);
/* The mass of the surface over the box (0 when there is none): the total mass of the mesh
 * capscatter_mesh_clip_box would make, bit for bit, without making it. */
CAPSCATTER_API int capscatter_mesh_box_mass(const capscatter_mesh* mesh, const double* box,
                                            double* out_mass);
/* Closest points of the surface (its part carrying mass) to points [3n], as the sampler places
 * samples: out_positions [3n], out_normals [3n] (interpolated vertex normals, unit), out_faces
 * [n], out_barycentric [2n] (u, v as in capscatter_result_samples); any output may be NULL.
 * threads in [0, 1024] (0 = all cores; results do not depend on it). */
CAPSCATTER_API int capscatter_mesh_locate(const capscatter_mesh* mesh, const double* points,
                                          int32_t n_points, int32_t threads, double* out_positions,
                                          double* out_normals, int32_t* out_faces,
                                          double* out_barycentric);

/* The reach of every restricted cell: out_reach [n_sites], the largest distance |p - x_i| from
 * site i to a point of its cell on the surface (0 for an empty cell); with box [4] = x0, x1, y0,
 * y1 (as capscatter_mesh_clip_box's; may be NULL), out_box_reach [n_sites] the same over the part
 * of the cell over the box (0 when that part has no area). Every point of cell i has power
 * distance at most reach_i^2 - w_i, which a runner uses to certify that the cells it computed on
 * a window's surface are those of the whole surface. options may be NULL; either output may be
 * NULL (out_box_reach needs a box). */
CAPSCATTER_API int capscatter_rpd_reach(const capscatter_mesh* mesh, const double* sites,
                                        const double* weights, int32_t n_sites,
                                        const capscatter_rpd_options* options, const double* box,
                                        double* out_reach, double* out_box_reach);

typedef struct capscatter_window_options {
  uint32_t struct_size;          /* sizeof(capscatter_window_options) */
  int32_t threads;               /* [0, 1024], 0 = all cores */
  double tolerance;              /* (0, 1): max relative capacity error of the free samples at
                                    return; default 1e-4 */
  int32_t lloyd_rounds;          /* [0, 10000]: Lloyd moves of the free samples, each after a
                                    loose solve of their weights; default 0 (weights only) */
  int32_t max_newton_iterations; /* per weight solve, >= 1; default 100 */
  capscatter_progress_fn progress; /* may be NULL; phase "window" */
  void* progress_user_data;
  int32_t randomness;            /* 0 or 1: after the Lloyd rounds (lloyd_rounds >= 1), the
                                    sampler's randomness improvement of the free samples (paper
                                    4.4, with the separation), so relaxed samples look like the
                                    sampler's; default 0 */
  uint64_t seed;                 /* [0, 2^31 - 1]: its random numbers; default 0 */
} capscatter_window_options;

CAPSCATTER_API void capscatter_window_options_defaults(capscatter_window_options* options);

/* One window of a tiled scatter: the free samples (held[i] == 0) of n_sites weighted sites on the
 * window's surface `window` (usually a capscatter_mesh_clip_box), the held ones (held[i] == 1:
 * neighbours from other tiles, the halo) keeping their positions and weights. Solves the free
 * weights (and moves the free samples, lloyd_rounds) so that every free cell's mass on `window`
 * is its target: targets [n] (read for free samples only; absolute masses, not ratios). The
 * free sites are first put on the surface (closest point). When every free cell lies inside the
 * window with all its neighbours among the sites, these are its masses in the diagram of all
 * samples on the whole surface: a runner makes halos wide enough and checks the merged result.
 * Outputs (each [n] or [3n], any may be NULL; held entries are copies of the inputs):
 * out_positions, out_weights, out_masses (on `window`), out_max_rel_error [1] (free samples).
 * Errors: sizes, ranges, no free sample (INVALID_ARGUMENT), tolerance not reached
 * (NOT_CONVERGED), CANCELLED. */
CAPSCATTER_API int capscatter_window_solve(const capscatter_mesh* window, const double* sites,
                                           const double* weights, const double* targets,
                                           const uint8_t* held, int32_t n_sites,
                                           const capscatter_window_options* options,
                                           double* out_positions, double* out_weights,
                                           double* out_masses, double* out_max_rel_error);

/* ---------------------------------------------------------------------------------------------
 * Quality metrics of any point set on a mesh.
 * ------------------------------------------------------------------------------------------- */
typedef struct capscatter_metrics {
  uint32_t struct_size;          /* sizeof(capscatter_metrics), set by the caller */
  int32_t n;                     /* number of sites */
  int32_t empty_cells;           /* cells of zero mass */
  double max_rel_capacity_error; /* max_i |m_i - t_i| / t_i */
  double rms_rel_capacity_error; /* sqrt(mean_i ((m_i - t_i) / t_i)^2) */
  double capacity_variance;      /* (1 / m_total) sqrt(mean_i (m_i - t_i)^2)  (paper, Fig. 13) */
  double delta_min;              /* min nearest-neighbour distance / hexagonal packing spacing */
  double delta_avg;              /* mean nearest-neighbour distance / hexagonal packing spacing
                                    (both delta values are 0 when there are fewer than 2 sites) */
  int32_t valence_histogram[16]; /* count of non-empty cells by RRT valence, 15 = ">= 15" */
} capscatter_metrics;

/* Metrics of n sites with optional weights (NULL: 0) and targets (NULL: equal, total mass / n).
 * The hexagonal spacing is sqrt(2 A / (sqrt(3) n)) for total surface area A. */
CAPSCATTER_API int capscatter_metrics_evaluate(const capscatter_mesh* mesh, const double* sites,
                                               const double* weights, const double* targets,
                                               int32_t n_sites,
                                               const capscatter_rpd_options* options,
                                               capscatter_metrics* out_metrics);

/* ---- Density masks and derived meshes. Masks are factors in [0, 1] per triangle corner that
 * multiply a density; a per-corner density becomes the sampler's per-vertex one by
 * capscatter_split_corners. */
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

#endif /* CAPSCATTER_H */
