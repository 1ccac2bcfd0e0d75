// box_clip.cpp — exact clipping of a surface by the four half-spaces of an xy box.
#include "geometry/box_clip.h"

#include <cmath>
#include <map>
#include <tuple>

#include "base/error.h"

namespace capscatter {

namespace {

// A vertex of a clipped polygon and its identity: an input vertex (kind 0: a), a point where an
// input edge a < b crosses plane c (kind 1), or where the segment along plane b inside triangle a
// crosses plane c (kind 2: unique to that triangle).
struct PolyVertex {
  Vec3 p;
  double rho;
  std::tuple<int, int64_t, int64_t, int64_t> key;
};

// What the polygon edge from vertex k to k + 1 lies on: an input edge (plane < 0; a < b) or the
// plane `plane` (0: x >= x0, 1: x <= x1, 2: y >= y0, 3: y <= y1).
struct EdgeSupport {
  int plane;
  int32_t a, b;
};

struct Polygon {
  std::vector<PolyVertex> v;
  std::vector<EdgeSupport> e;
};

bool inside(const Vec3& p, const XyBox& box, int plane) {
  const double c = p[plane / 2];
  return plane % 2 == 0 ? c >= box[plane] : c <= box[plane];
}

// Where the polygon edge (from, to) on `support` crosses `plane` of triangle f.
PolyVertex crossing(const SurfaceMesh& mesh, int32_t f, const EdgeSupport& support, const PolyVertex& from,
                    const PolyVertex& to, const XyBox& box, int plane) {
  const int axis = plane / 2;
  const double c = box[plane];
  if (support.plane < 0) {  // on an input edge: from its endpoints in index order (shared)
    const Vec3 &A = mesh.vertices[support.a], &B = mesh.vertices[support.b];
    const double t = (c - A[axis]) / (B[axis] - A[axis]);
    const double ra = mesh.density[support.a], rb = mesh.density[support.b];
    return {A + t * (B - A), ra + t * (rb - ra), {1, support.a, support.b, plane}};
  }
  const double t = (c - from.p[axis]) / (to.p[axis] - from.p[axis]);
  return {from.p + t * (to.p - from.p), from.rho + t * (to.rho - from.rho), {2, f, support.plane, plane}};
}

// Sutherland-Hodgman step: poly clipped by one plane.
Polygon clip_by_plane(const SurfaceMesh& mesh, int32_t f, const Polygon& poly, const XyBox& box, int plane) {
  Polygon out;
  const size_t m = poly.v.size();
  for (size_t k = 0; k < m; ++k) {
    const PolyVertex &cur = poly.v[k], &nxt = poly.v[(k + 1) % m];
    const bool cin = inside(cur.p, box, plane), nin = inside(nxt.p, box, plane);
    if (cin) {
      out.v.push_back(cur);
      out.e.push_back(poly.e[k]);
    }
    if (cin != nin) {
      out.v.push_back(crossing(mesh, f, poly.e[k], cur, nxt, box, plane));
      out.e.push_back(cin ? EdgeSupport{plane, -1, -1} : poly.e[k]);
    }
  }
  return out;
}

enum class Coverage { outside, whole, clipped };

// Triangle f against the box: wholly outside, wholly inside, or its clipped polygon in `poly`.
Coverage clip_triangle(const SurfaceMesh& mesh, int32_t f, const XyBox& box, Polygon& poly) {
  const std::array<int32_t, 3>& t = mesh.faces[f];
  bool all_in = true;
  for (int plane = 0; plane < 4; ++plane) {
    if (std::isinf(box[plane])) continue;
    int in = 0;
    for (int k = 0; k < 3; ++k) in += inside(mesh.vertices[t[k]], box, plane);
    if (in == 0) return Coverage::outside;
    all_in = all_in && in == 3;
  }
  if (all_in) return Coverage::whole;
  poly.v.clear();
  poly.e.clear();
  for (int k = 0; k < 3; ++k) {
    const int32_t a = t[k], b = t[(k + 1) % 3];
    poly.v.push_back({mesh.vertices[a], mesh.density[a], {0, a, 0, 0}});
    poly.e.push_back({-1, std::min(a, b), std::max(a, b)});
  }
  for (int plane = 0; plane < 4 && poly.v.size() >= 3; ++plane)
    if (!std::isinf(box[plane])) poly = clip_by_plane(mesh, f, poly, box, plane);
  return poly.v.size() >= 3 ? Coverage::clipped : Coverage::outside;
}

double piece_mass(const PolyVertex& a, const PolyVertex& b, const PolyVertex& c) {
  return 0.5 * norm(cross(b.p - a.p, c.p - a.p)) * (a.rho + b.rho + c.rho) / 3.0;
}

}  // namespace

void check_box(const XyBox& box) {
  for (double c : box)
    if (std::isnan(c)) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "box bound is NaN");
  if (!(box[0] <= box[1]) || !(box[2] <= box[3]))
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "box is empty (need x0 <= x1 and y0 <= y1)");
}

ClippedMesh clip_to_box(const SurfaceMesh& mesh, const XyBox& box) {
  check_box(box);
  ClippedMesh out;
  std::map<std::tuple<int, int64_t, int64_t, int64_t>, int32_t> index;
  auto vertex = [&](const PolyVertex& pv) {
    auto [it, added] = index.emplace(pv.key, (int32_t)out.density.size());
    if (added) {
      out.vertices.insert(out.vertices.end(), {pv.p.x, pv.p.y, pv.p.z});
      out.density.push_back(pv.rho);
    }
    return it->second;
  };
  Polygon poly;
  for (int32_t f = 0; f < (int32_t)mesh.faces.size(); ++f) {
    const Coverage c = clip_triangle(mesh, f, box, poly);
    if (c == Coverage::outside) continue;
    if (c == Coverage::whole) {
      for (int32_t v : mesh.faces[f]) out.triangles.push_back(vertex({mesh.vertices[v], mesh.density[v], {0, v, 0, 0}}));
      out.parent.push_back(f);
      continue;
    }
    const int32_t first = vertex(poly.v[0]);
    for (size_t k = 1; k + 1 < poly.v.size(); ++k) {
      out.triangles.insert(out.triangles.end(), {first, vertex(poly.v[k]), vertex(poly.v[k + 1])});
      out.parent.push_back(f);
    }
  }
  return out;
}

double box_mass(const SurfaceMesh& mesh, const XyBox& box) {
  check_box(box);
  double mass = 0;
  Polygon poly;
  for (int32_t f = 0; f < (int32_t)mesh.faces.size(); ++f) {
    const Coverage c = clip_triangle(mesh, f, box, poly);
    if (c == Coverage::whole) mass += mesh.face_mass[f];
    if (c != Coverage::clipped) continue;
    for (size_t k = 1; k + 1 < poly.v.size(); ++k) mass += piece_mass(poly.v[0], poly.v[k], poly.v[k + 1]);
  }
  return mass;
}

}  // namespace capscatter
