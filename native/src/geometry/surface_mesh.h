// surface_mesh.h — the input surface: a validated triangle soup with piecewise-linear density.
//
// Inputs are plain arrays (libigl style). Validation rejects what cannot be sampled (NaN/inf,
// indices out of range, negative density, no faces, zero total area or mass) and accepts what a
// real scene contains (zero-area triangles, open boundaries, several components, non-manifold
// edges): the restricted power diagram works triangle by triangle and needs no topology.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "base/vec3.h"

namespace capscatter {

struct SurfaceMesh {
  std::vector<Vec3> vertices;                  // input positions
  std::vector<std::array<int32_t, 3>> faces;   // input triangles, in input order
  std::vector<double> density;                 // per vertex, >= 0 (all 1 if none was given)
  bool uniform_density = true;                 // true when no density array was given

  // Derived once at creation.
  std::vector<double> face_area;               // area of each triangle
  std::vector<double> face_mass;               // integral of density over each triangle
  std::vector<Vec3> face_normal;               // unit normal (0,0,0) for degenerate triangles
  std::vector<Vec3> vertex_normal;             // area-weighted, unit (or 0 for isolated vertices)
  std::vector<int32_t> spatial_order;          // non-degenerate faces sorted along a Morton curve
  double total_area = 0;
  double total_mass = 0;
  Vec3 bbox_min, bbox_max;
  double bbox_diagonal() const;
};

// The sizes double precision carries through the pipeline (areas take the 4th power of the
// coordinates, the solvers square the masses): vertex coordinates within +-kMaxCoordinate, a
// bounding-box diagonal of at least kMinDiagonal, a total mass in [kMinMass, kMaxMass]. Sites
// lie within kSiteReach diagonals of the mesh's center on each axis, with weights within
// +-(kSiteReach diagonal)^2.
constexpr double kMaxCoordinate = 1e60;
constexpr double kMinDiagonal = 1e-60;
constexpr double kMinMass = 1e-100;
constexpr double kMaxMass = 1e140;
constexpr double kSiteReach = 1e6;

// Build and validate. vertices [3*nv], triangles [3*nt], density [nv] or nullptr.
// Throws capscatter::Error (INVALID_MESH / ZERO_MASS) with a message naming the first offender:
// non-finite or out-of-range values, and a size or total mass outside the ranges above.
SurfaceMesh make_surface_mesh(const double* vertices, int32_t nv, const int32_t* triangles,
                              int32_t nt, const double* density);

// Sites [n] and weights [n] (or nullptr) for a diagram on `mesh`: finite and within the ranges
// above. `what` names them in the message ("site", "warm-start position"). Throws
// Error(INVALID_ARGUMENT).
void check_sites(const SurfaceMesh& mesh, const Vec3* sites, const double* weights, int64_t n,
                 const char* what);

// Density at barycentric (u, v) of face f: (1-u-v) rho_a + u rho_b + v rho_c.
double density_at(const SurfaceMesh& mesh, int32_t f, double u, double v);

}  // namespace capscatter

namespace capscatter {
// Morton (Z-order) code of p in the cube [lo, lo + 1/inv_extent]^3, 21 bits per axis.
uint64_t morton_code(const Vec3& p, const Vec3& lo, double inv_extent);
}  // namespace capscatter
