// surface_projection.h — closest point on the sampling surface (CGAL AABB tree).
//
// Samples must stay on the surface S: Lloyd moves a site to the barycenter b_i of its cell,
// which lies off a curved S, and the paper (section 4.3) projects it back. The projector answers
// "closest point of S to q" as (position, triangle, barycentric u v, interpolated unit normal).
// Only triangles carrying mass (face_mass > 0) are indexed: a sample never lands on a degenerate
// triangle or in a zero-density region (zero-density regions get no samples).
// Queries are const and thread-safe; the search structure is built by the first search (and
// only then: at() needs none).
//
// Local queries (project_near). A Lloyd target, a perturbation or a separation try lies a
// fraction of a spacing from its sample, and the tree descent costs most of such a query
// (several times a triangle test). project_near searches the triangles
// around the sample instead: from the sample's triangle, every triangle reachable through
// triangles within d0 of q (d0: the distance of q to the start triangle; sharing a vertex
// counts as adjacent). That is the global answer whenever S within d0 of q is one connected
// patch. It runs only when d0 is within `local_reach` (the sampler passes a tenth of the mean
// spacing), so its answer is too; otherwise, or when the patch passes kMaxLocalFaces
// triangles, the tree answers. So a local answer can differ from the global one only where another sheet of S
// passes closer to q than local_reach, i.e. in features thinner than a tenth of the spacing,
// which cells of that size do not resolve anyway; a far target (a cell wrapped around a thin
// leg, whose barycenter lies inside it) always gets the global closest point. (A local answer
// for far queries too costs thin models more RPD evaluations per run: bench/README.md.)
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "base/vec3.h"
#include "geometry/surface_mesh.h"

namespace capscatter {

struct SurfacePoint {
  Vec3 position;     // (1-u-v) a + u b + v c, exactly on triangle `face`
  int32_t face = -1; // index into mesh.faces
  double u = 0, v = 0;
  Vec3 normal;       // interpolated vertex normal, unit (face normal where that vanishes)
};

// The positions [n] of points [n].
inline std::vector<Vec3> positions_of(const std::vector<SurfacePoint>& points) {
  std::vector<Vec3> x(points.size());
  for (size_t i = 0; i < points.size(); ++i) x[i] = points[i].position;
  return x;
}

class SurfaceProjector {
 public:
  // local_reach: see project_near (0: project_near answers like project(q, hint)).
  explicit SurfaceProjector(const SurfaceMesh& mesh, double local_reach = 0);
  ~SurfaceProjector();
  SurfaceProjector(const SurfaceProjector&) = delete;
  SurfaceProjector& operator=(const SurfaceProjector&) = delete;

  // Closest point of the massive part of S to q (ties: CGAL's deterministic traversal order).
  SurfacePoint project(const Vec3& q) const;
  // Same answer, with a point already on S near q as the starting bound of the tree search
  // (a Lloyd target lies near its site, so this prunes most of the traversal).
  SurfacePoint project(const Vec3& q, const SurfacePoint& hint) const;
  // Closest point to q: the local search around `hint` (a point on S near q, see the notes
  // above) when hint's triangle is within local_reach of q, else project(q, hint).
  SurfacePoint project_near(const Vec3& q, const SurfacePoint& hint) const;
  static constexpr int kMaxLocalFaces = 256;
  // The point at barycentric (u, v) of face f, with its normal (no search).
  SurfacePoint at(int32_t f, double u, double v) const;
  // Project many points in parallel (deterministic: each output depends only on its input).
  void project_all(const std::vector<Vec3>& queries, int threads,
                   std::vector<SurfacePoint>& out) const;

  const SurfaceMesh& mesh() const { return mesh_; }

  // Build the search structure now (otherwise the first search does). Thread-safe; a search
  // running concurrently waits for it.
  void build_search() const;  // the AABB tree and the Morton hints, once

 private:

  const SurfaceMesh& mesh_;
  double local_reach2_;  // squared
  struct Tree;
  std::unique_ptr<Tree> tree_;
  // Massive triangles around each vertex (CSR, increasing triangle index), for project_near.
  std::vector<int32_t> vertex_face_offset_, vertex_faces_;
  struct LocalScratch;
  std::unique_ptr<LocalScratch> local_;
  // Start of unhinted searches: (Morton key of the centroid, face) of every indexed face, sorted.
  mutable std::vector<std::pair<uint64_t, int32_t>> hint_keys_;
  mutable Vec3 hint_lo_;
  mutable double hint_inv_extent_ = 0;
};

// Closest point to q on triangle (a, b, c) as barycentric (u, v): p = (1-u-v) a + u b + v c.
// Ericson, Real-Time Collision Detection, 5.1.5 (robust on every Voronoi region of the triangle).
void closest_point_on_triangle(const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c,
                               double& u, double& v);

}  // namespace capscatter
