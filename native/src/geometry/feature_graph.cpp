// feature_graph.cpp — mesh edges by dihedral angle, and the graph (corners) of a feature edge list.
#include "geometry/feature_graph.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "base/error.h"
#include "base/json.h"

namespace capscatter {

namespace {

// One side of a mesh edge: the edge (a < b), the triangle, and whether the triangle runs a -> b.
struct EdgeSide {
  MeshEdge edge;
  int32_t face;
  bool forward;
  bool operator<(const EdgeSide& o) const { return edge != o.edge ? edge < o.edge : face < o.face; }
};

// Every (edge, triangle) incidence of the mesh, sorted by edge then triangle.
std::vector<EdgeSide> edge_sides(const SurfaceMesh& mesh) {
  std::vector<EdgeSide> sides;
  sides.reserve(3 * mesh.faces.size());
  for (size_t f = 0; f < mesh.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int32_t a = mesh.faces[f][k], b = mesh.faces[f][(k + 1) % 3];
      if (a == b) continue;
      sides.push_back({{std::min(a, b), std::max(a, b)}, (int32_t)f, a < b});
    }
  std::sort(sides.begin(), sides.end());
  return sides;
}

bool massive(const SurfaceMesh& mesh, int32_t f) { return mesh.face_mass[f] > 0 && mesh.face_area[f] > 0; }

// The sides [b, e) of one edge, restricted to non-degenerate triangles: is it a feature?
bool is_feature(const SurfaceMesh& mesh, const EdgeSide* b, const EdgeSide* e, double cos_limit,
                bool by_angle, bool boundary) {
  std::vector<const EdgeSide*> real;
  for (const EdgeSide* s = b; s != e; ++s)
    if (mesh.face_area[s->face] > 0) real.push_back(s);
  if (real.size() == 1) return boundary;
  if (real.size() >= 3) return by_angle;
  if (real.size() != 2 || !by_angle) return false;
  Vec3 n0 = mesh.face_normal[real[0]->face], n1 = mesh.face_normal[real[1]->face];
  // Consistently oriented neighbours run the shared edge in opposite directions.
  if (real[0]->forward == real[1]->forward) n1 = -1.0 * n1;
  return dot(n0, n1) < cos_limit;
}

// The corners of a graph (see kCornerTurnDegrees): per vertex, its feature edges.
std::vector<int32_t> graph_corners(const SurfaceMesh& mesh, const std::vector<MeshEdge>& edges) {
  std::map<int32_t, std::vector<int32_t>> other;  // vertex -> the other ends of its edges
  for (const MeshEdge& e : edges) {
    other[e[0]].push_back(e[1]);
    other[e[1]].push_back(e[0]);
  }
  const double cos_turn = std::cos(kCornerTurnDegrees * M_PI / 180);
  std::vector<int32_t> corners;
  for (const auto& [v, ends] : other) {
    bool corner = ends.size() != 2;
    if (!corner) {
      const Vec3 in = mesh.vertices[v] - mesh.vertices[ends[0]];
      const Vec3 out = mesh.vertices[ends[1]] - mesh.vertices[v];
      const double len = norm(in) * norm(out);
      corner = !(len > 0) || dot(in, out) < cos_turn * len;
    }
    if (corner) corners.push_back(v);
  }
  return corners;
}

}  // namespace

std::vector<MeshEdge> detect_feature_edges(const SurfaceMesh& mesh, double angle_degrees, bool boundary) {
  if (std::isnan(angle_degrees) || angle_degrees > 180)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
         "feature angle must be in [0, 180] degrees (or negative for none), not " + json_number(angle_degrees));
  const bool by_angle = angle_degrees >= 0;
  const double cos_limit = std::cos(angle_degrees * M_PI / 180);
  const std::vector<EdgeSide> sides = edge_sides(mesh);
  std::vector<MeshEdge> out;
  for (size_t b = 0; b < sides.size();) {
    size_t e = b;
    while (e < sides.size() && sides[e].edge == sides[b].edge) ++e;
    if (is_feature(mesh, &sides[b], &sides[e], cos_limit, by_angle, boundary)) out.push_back(sides[b].edge);
    b = e;
  }
  return out;
}

FeatureGraph make_feature_graph(const SurfaceMesh& mesh, const std::vector<MeshEdge>& edges) {
  if (edges.empty()) return {};  // every run without curves: spares sorting every edge of the mesh
  const int32_t nv = (int32_t)mesh.vertices.size();
  const std::vector<EdgeSide> sides = edge_sides(mesh);
  std::vector<MeshEdge> sorted;
  for (size_t k = 0; k < edges.size(); ++k) {
    const int32_t a = edges[k][0], b = edges[k][1];
    const std::string what = "feature edge " + std::to_string(k) + " (" + std::to_string(a) + ", " + std::to_string(b) + ")";
    if (a < 0 || b < 0 || a >= nv || b >= nv)
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, what + " has a vertex index outside [0, " + std::to_string(nv) + ")");
    if (a == b) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, what + " joins a vertex to itself");
    const MeshEdge e{std::min(a, b), std::max(a, b)};
    const auto it = std::lower_bound(sides.begin(), sides.end(), EdgeSide{e, -1, false});
    if (it == sides.end() || it->edge != e)
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, what + " is not an edge of a triangle of the mesh");
    sorted.push_back(e);
  }
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  FeatureGraph g;
  for (const MeshEdge& e : sorted) {
    auto it = std::lower_bound(sides.begin(), sides.end(), EdgeSide{e, -1, false});
    for (; it != sides.end() && it->edge == e; ++it)
      if (massive(mesh, it->face)) break;
    if (it == sides.end() || it->edge != e) continue;  // no mass on either side
    g.edges.push_back(e);
    g.edge_face.push_back(it->face);
  }
  g.corners = graph_corners(mesh, g.edges);
  std::vector<int32_t> corner_face(nv, -1);
  for (size_t k = 0; k < g.edges.size(); ++k)
    for (int32_t v : g.edges[k])
      if (corner_face[v] < 0 || g.edge_face[k] < corner_face[v]) corner_face[v] = g.edge_face[k];
  for (int32_t v : g.corners) g.corner_face.push_back(corner_face[v]);
  return g;
}

FeatureCurves feature_curves(const SurfaceMesh& mesh, const FeatureGraph& graph) {
  const int32_t m = (int32_t)graph.edges.size();
  std::map<int32_t, std::vector<int32_t>> at;  // vertex -> its graph edges, in graph order
  for (int32_t k = 0; k < m; ++k)
    for (int32_t v : graph.edges[k]) at[v].push_back(k);
  std::vector<uint8_t> corner(mesh.vertices.size(), 0);
  for (int32_t v : graph.corners) corner[v] = 1;
  FeatureCurves fc;
  fc.edge_curve.assign(m, -1);
  fc.edge_arc.assign(m, {0.0, 0.0});
  // Walks a new curve from vertex `from` along edge k until a corner or an edge already taken.
  auto walk = [&](int32_t from, int32_t k, bool between_corners) {
    const int32_t c = (int32_t)fc.length.size();
    fc.edges.emplace_back();
    fc.edge_start.emplace_back();
    double arc = 0;
    for (int32_t v = from; k >= 0 && fc.edge_curve[k] < 0;) {
      const MeshEdge& e = graph.edges[k];
      const int32_t w = e[0] == v ? e[1] : e[0];
      const double len = norm(mesh.vertices[w] - mesh.vertices[v]);
      fc.edge_curve[k] = c;
      fc.edges[c].push_back(k);
      fc.edge_start[c].push_back(arc);
      fc.edge_arc[k][e[0] == v ? 0 : 1] = arc;
      arc += len;
      fc.edge_arc[k][e[0] == v ? 1 : 0] = arc;
      v = w;
      if (corner[v]) break;
      const std::vector<int32_t>& next = at[v];  // two edges: the one we came by and the other
      k = next[0] == k ? next[1] : next[0];
    }
    fc.length.push_back(arc);
    fc.between_corners.push_back(between_corners);
  };
  for (int32_t v : graph.corners)
    for (int32_t k : at[v])
      if (fc.edge_curve[k] < 0) walk(v, k, true);
  for (int32_t k = 0; k < m; ++k)
    if (fc.edge_curve[k] < 0) walk(graph.edges[k][0], k, false);
  return fc;
}

}  // namespace capscatter
