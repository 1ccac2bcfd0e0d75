// surface_projection.cpp — CGAL AABB tree over the massive triangles (the only CGAL include of
// the sampler). CGAL finds the closest triangle; the point and its barycentrics are recomputed
// here with Ericson's closed form so that (face, u, v) reproduces the position exactly.
#include "geometry/surface_projection.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <mutex>

#include "base/error.h"
#include "base/parallel.h"
#include "base/trace.h"

namespace capscatter {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using Triangle = K::Triangle_3;

// Primitive: a face index; the datum is built on the fly from the mesh (no copy of triangles).
struct FacePrimitive {
  using Id = int32_t;
  using Datum = Triangle;
  using Point = K::Point_3;
  using Shared_data = const SurfaceMesh*;
  Id id_ = -1;
  FacePrimitive() = default;
  template <class Iterator>
  FacePrimitive(Iterator it, const Shared_data&) : id_(*it) {}
  Id id() const { return id_; }
  static Point to_point(const Vec3& p) { return Point(p.x, p.y, p.z); }
  Datum datum(const Shared_data& m) const {
    const auto& f = m->faces[id_];
    return Triangle(to_point(m->vertices[f[0]]), to_point(m->vertices[f[1]]),
                    to_point(m->vertices[f[2]]));
  }
  Point reference_point(const Shared_data& m) const { return to_point(m->vertices[m->faces[id_][0]]); }
  static Shared_data construct_shared_data(const SurfaceMesh* m) { return m; }
};
using Traits = CGAL::AABB_traits<K, FacePrimitive>;
using CgalTree = CGAL::AABB_tree<Traits>;
}  // namespace

struct SurfaceProjector::Tree {
  std::vector<int32_t> faces;
  CgalTree tree;
  std::once_flag built;
};

// Per thread: which query last saw each triangle (stamps: nothing is cleared per query), and
// the triangles still to expand.
struct SurfaceProjector::LocalScratch {
  struct Marks {
    std::vector<uint32_t> seen;
    uint32_t stamp = 0;
    std::vector<int32_t> stack;
  };
  tbb::enumerable_thread_specific<Marks> marks;
};

void closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                               double& u, double& v) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) { u = 0; v = 0; return; }
  const Vec3 bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) { u = 1; v = 0; return; }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) { u = d1 / (d1 - d3); v = 0; return; }
  const Vec3 cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) { u = 0; v = 1; return; }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) { u = 0; v = d2 / (d2 - d6); return; }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    u = 1 - w; v = w; return;
  }
  const double denom = 1.0 / (va + vb + vc);
  u = vb * denom;
  v = vc * denom;
}

SurfaceProjector::SurfaceProjector(const SurfaceMesh& mesh, double local_reach)
    : mesh_(mesh), local_reach2_(local_reach * local_reach), tree_(new Tree), local_(new LocalScratch) {
  for (int32_t f = 0; f < (int32_t)mesh.faces.size(); ++f)
    if (mesh.face_area[f] > 0 && mesh.face_mass[f] > 0) tree_->faces.push_back(f);
  if (tree_->faces.empty()) fail(CAPSCATTER_ERROR_ZERO_MASS, "no triangle carries density");
  const size_t nv = mesh.vertices.size();
  vertex_face_offset_.assign(nv + 1, 0);
  for (int32_t f : tree_->faces)
    for (int32_t v : mesh.faces[f]) ++vertex_face_offset_[v + 1];
  for (size_t v = 0; v < nv; ++v) vertex_face_offset_[v + 1] += vertex_face_offset_[v];
  vertex_faces_.resize(vertex_face_offset_[nv]);
  std::vector<int32_t> next(vertex_face_offset_.begin(), vertex_face_offset_.end() - 1);
  for (int32_t f : tree_->faces)
    for (int32_t v : mesh.faces[f]) vertex_faces_[next[v]++] = f;
}

// Built on the first search, not in the constructor: a warm start whose samples come with their
// triangles never searches (std::call_once makes concurrent first searches wait for one build).
void SurfaceProjector::build_search() const {
  std::call_once(tree_->built, [this] {
    TraceTimer timer;
    tree_->tree.insert(tree_->faces.begin(), tree_->faces.end(), &mesh_);
    tree_->tree.build();
    // Unhinted queries start from the massive face whose centroid is next along a Morton
    // curve (any start gives the exact closest point; a near one prunes the search). This
    // replaces CGAL's distance accelerator, a kd-tree that costs as much as the tree itself
    // and that CGAL would build lazily with a race.
    const Vec3 lo = mesh_.bbox_min, hi = mesh_.bbox_max;
    const double extent = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
    hint_lo_ = lo;
    hint_inv_extent_ = extent > 0 ? 1.0 / extent : 0.0;
    hint_keys_.reserve(tree_->faces.size());
    for (int32_t f : tree_->faces) {
      const auto& t = mesh_.faces[f];
      const Vec3 c = (1.0 / 3.0) * (mesh_.vertices[t[0]] + mesh_.vertices[t[1]] + mesh_.vertices[t[2]]);
      hint_keys_.emplace_back(morton_code(c, hint_lo_, hint_inv_extent_), f);
    }
    std::sort(hint_keys_.begin(), hint_keys_.end());
    timer.lap("projector: AABB tree and Morton hints");
  });
}

SurfaceProjector::~SurfaceProjector() = default;

SurfacePoint SurfaceProjector::at(int32_t f, double u, double v) const {
  const auto& t = mesh_.faces[f];
  const Vec3 &a = mesh_.vertices[t[0]], &b = mesh_.vertices[t[1]], &c = mesh_.vertices[t[2]];
  SurfacePoint s;
  s.face = f;
  s.u = u;
  s.v = v;
  const double w = 1 - u - v;
  s.position = w * a + u * b + v * c;
  Vec3 n = w * mesh_.vertex_normal[t[0]] + u * mesh_.vertex_normal[t[1]] +
           v * mesh_.vertex_normal[t[2]];
  double len = norm(n);
  if (!(len > 1e-12)) { n = mesh_.face_normal[f]; len = norm(n); }
  s.normal = len > 0 ? (1.0 / len) * n : Vec3(0, 0, 0);
  return s;
}

SurfacePoint SurfaceProjector::project(const Vec3& q) const {
  build_search();
  const std::pair<uint64_t, int32_t> key(morton_code(q, hint_lo_, hint_inv_extent_), -1);
  size_t k = std::lower_bound(hint_keys_.begin(), hint_keys_.end(), key) - hint_keys_.begin();
  if (k == hint_keys_.size()) --k;
  return project(q, at(hint_keys_[k].second, 1.0 / 3.0, 1.0 / 3.0));
}

SurfacePoint SurfaceProjector::project(const Vec3& q, const SurfacePoint& hint) const {
  if (hint.face < 0 || !(mesh_.face_mass[hint.face] > 0 && mesh_.face_area[hint.face] > 0)) return project(q);
  build_search();
  const Point h(hint.position.x, hint.position.y, hint.position.z);
  const auto hit = tree_->tree.closest_point_and_primitive(Point(q.x, q.y, q.z), std::make_pair(h, hint.face));
  const int32_t f = hit.second;
  const auto& t = mesh_.faces[f];
  double u, v;
  closest_point_on_triangle(q, mesh_.vertices[t[0]], mesh_.vertices[t[1]], mesh_.vertices[t[2]], u, v);
  return at(f, u, v);
}

// Depth-first from hint's triangle over massive triangles sharing a vertex, expanding those
// within d0 of q (see the notes in the header). Ties keep the first triangle found; the visiting
// order depends on the mesh and the query only, so the answer is deterministic.
SurfacePoint SurfaceProjector::project_near(const Vec3& q, const SurfacePoint& hint) const {
  const int32_t f0 = hint.face;
  if (f0 < 0 || !(mesh_.face_mass[f0] > 0 && mesh_.face_area[f0] > 0)) return project(q);
  auto distance2 = [&](int32_t f, double& u, double& v) {
    const auto& t = mesh_.faces[f];
    const Vec3 &a = mesh_.vertices[t[0]], &b = mesh_.vertices[t[1]], &c = mesh_.vertices[t[2]];
    closest_point_on_triangle(q, a, b, c, u, v);
    return norm2((1 - u - v) * a + u * b + v * c - q);
  };
  double best_u, best_v;
  double best = distance2(f0, best_u, best_v);
  if (best > local_reach2_) return project(q, hint);  // the local answer cannot be taken
  const double reach = best;
  int32_t best_face = f0;
  LocalScratch::Marks& M = local_->marks.local();
  if (M.seen.size() != mesh_.faces.size()) M.seen.assign(mesh_.faces.size(), 0);
  if (++M.stamp == 0) {  // wrapped around: forget every old stamp
    std::fill(M.seen.begin(), M.seen.end(), 0);
    M.stamp = 1;
  }
  M.seen[f0] = M.stamp;
  M.stack.assign(1, f0);
  int visited = 1;
  while (!M.stack.empty()) {
    const int32_t f = M.stack.back();
    M.stack.pop_back();
    for (int32_t vertex : mesh_.faces[f])
      for (int32_t k = vertex_face_offset_[vertex]; k < vertex_face_offset_[vertex + 1]; ++k) {
        const int32_t g = vertex_faces_[k];
        if (M.seen[g] == M.stamp) continue;
        M.seen[g] = M.stamp;
        if (++visited > kMaxLocalFaces) return project(q, hint);
        double u, v;
        const double d2 = distance2(g, u, v);
        if (d2 < best) {
          best = d2;
          best_face = g;
          best_u = u;
          best_v = v;
        }
        if (d2 <= reach) M.stack.push_back(g);
      }
  }
  return at(best_face, best_u, best_v);
}

void SurfaceProjector::project_all(const std::vector<Vec3>& queries, int threads,
                                   std::vector<SurfacePoint>& out) const {
  out.resize(queries.size());
  parallel_chunks((int64_t)queries.size(), 1024, threads, [&](int64_t, int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i) out[i] = project(queries[i]);
  });
}

}  // namespace capscatter
