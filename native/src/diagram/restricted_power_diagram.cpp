// restricted_power_diagram.cpp — exact restricted power diagram on a triangle mesh.
//
// Implementation notes
//  * Cells. The power cell of site i is the intersection of the half-spaces
//        h_ij = { p : |p - x_i|^2 - w_i <= |p - x_j|^2 - w_j }
//    over its neighbours j in the 3D regular triangulation (power_triangulation.h). Writing
//    q = p - x_i and d = x_j - x_i, h_ij is  2 q.d - |d|^2 - w_i + w_j <= 0 : evaluating it
//    relative to x_i keeps the test translation invariant and free of large cancellations.
//  * Triangle-centric flood fill (Yan, Levy, Liu, Sun, Wang, "Isotropic remeshing with fast and
//    exact computation of restricted Voronoi diagram", 2009; paper section 5). For each triangle
//    t we find the site owning its centroid by a greedy walk on the triangulation graph (correct
//    because a cell is cut out by its triangulation neighbours only: if p is not in cell i, some
//    neighbour j of i has a smaller power distance to p), clip t by that cell, and enqueue the
//    sites across every bisector edge of the clipped polygon. The pieces of a convex triangle
//    cut by convex cells are edge-connected, so this visits exactly the cells meeting t.
//    Triangles are independent: the loop is parallel over triangles with no shared state.
//  * Traversal and integration are separate (as geogram's generic RVD separates its traversal
//    from the polygon and halfedge actions): OwnerSearch, clip_triangle_by_cell and
//    flood_triangle visit every (triangle, cell) piece and its bisector edges; CellIntegrator
//    says what is integrated over a piece (integrate_piece: mass, moment, energy) and over a
//    bisector edge (integrate_bisector_edge: length, Hessian coupling, its moment).
//  * Clipping is Sutherland-Hodgman on a convex polygon whose vertices carry the density (linear,
//    interpolated at every cut) and the label of the edge leaving them: a mesh edge, or the
//    triangulation slot of the bisector that produced it. Points on a bisector belong to both
//    sides; an edge exactly on it (constructed inputs: lattices on grids) is labelled with it, so
//    the boundary, the valence and the Hessian term are seen from each side's own triangle.
//  * Polygons are kept relative to x_i: the half-space test is then 2 q.d > offset, and the
//    moment is integrated for q and shifted by m_i x_i, which loses no digits far from the origin.
//  * Integrals are closed form over a fan of the clipped polygon, with rho linear:
//        mass    = A (r0 + r1 + r2) / 3
//        moment  = A / 12 [ (2 r0 + r1 + r2) p0 + (r0 + 2 r1 + r2) p1 + (r0 + r1 + 2 r2) p2 ]
//        energy  = integral of rho |p - x_i|^2: degree 3, a 4-point rule exact for cubics
//                  (Strang & Fix), evaluated relative to x_i.
//  * Hessian (paper, Appendix B, Theorem 6). Raising w_j by dw moves the bisector of (i, j) by
//    dw / (2 |x_j - x_i|) along x_i - x_j in space; inside triangle t the boundary segment moves
//    by dw / (2 |d_t|) with d_t the projection of x_j - x_i onto the plane of t. Hence
//        c_ij = sum_t (integral of rho over the segment) / (2 |d_t|),
//    d m_i / d w_j = -c_ij and d m_i / d w_i = sum_j c_ij. The moment moves with the same
//    strip: g_ij = sum_t (integral of rho p over the segment) / (2 |d_t|), with
//    d moment_i / d w_j = -g_ij (the sampler predicts barycenters after a weight step with it).
//  * Determinism. Triangles are processed in fixed chunks of the mesh's spatial order; each chunk
//    writes its own records, which are reduced on one thread in chunk order as the clipping goes
//    (parallel_chunks_ordered: a few chunks of records alive at once). The thread count never
//    changes a bit of the output.
//  * Candidate rows (candidate_neighbours.h). The neighbours may instead come from a kd-tree:
//    site i's row holds every site that can beat i within a radius R_i of x_i (the security
//    distance with weights), and the rows are made symmetric. The owner search then descends as
//    above and, when it stops at a site farther than its R from p, asks the tree. After the
//    pass every cell whose reach (its farthest piece vertex) is within its R is exact: a site
//    outside its row cannot beat it anywhere on its pieces, and a piece clipped by every site
//    that can cut it is the true piece, so the floods from true pieces visit every cell as
//    before. A cell beyond its R gets 1.25 times its reach and the pass is done again; one
//    that still fails, or coinciding sites, leave the evaluation to the triangulation. The
//    passes share a clip cache (below): a pass after the first re-clips only the chunks whose
//    floods met a site whose row gained or lost a site that can cut its pieces. The cache holds
//    the records of a whole pass while the evaluation runs (RpdClipCache's memory), where the
//    triangulation's pass keeps only a few chunks' records alive.
//  * Local re-clipping (RpdClipCache). The records of a chunk are a function of the cells its
//    triangles meet. Clipping a triangle by the cell of site i changes the polygon only at the
//    neighbours that cut or touch it (the others are skipped or leave it as it is, whatever the
//    security radius says), taken in distance order; a neighbour j farther from x_i than
//    R + sqrt(R^2 + max(0, w_j - w_i)), R the largest distance from x_i to a vertex of a
//    triangle i's floods visited, cannot cut any of i's pieces. A site whose position and weight
//    are unchanged since the cached evaluation, and for which every neighbour that moved,
//    changed weight, joined or left its row is that far before and after ("clean"), has the very
//    same pieces, clipped with the very same arithmetic. If every site a triangle's flood visited is clean, their pieces still cover the
//    triangle (they did, and the cells did not change), so no other cell can take area there,
//    and the flood visits the same sites again, in an order that may depend on where it starts
//    but with the same pieces and bisector edges: each site has one piece per triangle and each
//    slot one edge, so the sums do not depend on that order either. Such a chunk's records are
//    kept (their slots renumbered into the new rows); the others are clipped again; all are then
//    reduced in chunk order, as in a pass from scratch: the same bits.
#include "diagram/restricted_power_diagram.h"

#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>

#include "base/buffer.h"
#include "base/error.h"
#include "base/parallel.h"
#include "base/trace.h"
#include "diagram/candidate_neighbours.h"
#include "diagram/power_triangulation.h"

namespace capscatter {

namespace {

constexpr int64_t kTrianglesPerChunk = 512;
// The clipping reports (step_done) after every this many triangles, a multiple of the chunk.
constexpr int64_t kTrianglesPerReport = 32 * kTrianglesPerChunk;

// ---- traversal ------------------------------------------------------------------------------

// A vertex of a polygon being clipped, relative to the site x_i of the cell (q = p - x_i).
// `label` names the edge from this vertex to the next one: < 0 for a piece of the triangle's own
// boundary, else the adjacency slot of the bisector.
struct ClipVertex {
  Vec3 p;
  double rho;
  int32_t label;
};
using Polygon = Buffer<ClipVertex>;

// The weighted sites and their regular triangulation, with each site's neighbour slots ordered
// by distance (the security radius of clip_triangle_by_cell needs that order).
struct PowerCells {
  const std::vector<Vec3>& sites;
  const std::vector<double>& weights;  // [n] or empty (all zero)
  const PowerTriangulation& pt;
  Buffer<int32_t> clip_order;          // per row of pt.adj_index: its slots by increasing |x_j - x_i|
  Buffer<double> clip_distance;        // |x_j - x_i| in clip order
  Buffer<double> max_neighbour_weight; // [n]

  double weight(int32_t i) const { return weights.empty() ? 0.0 : weights[i]; }
};

void order_neighbours(PowerCells& cells, int threads) {
  const Buffer<int32_t>& adj_offset = cells.pt.adj_offset;
  const Buffer<int32_t>& adj_index = cells.pt.adj_index;
  const int32_t n = static_cast<int32_t>(cells.sites.size());
  cells.clip_order.assign(adj_index.size(), 0);
  cells.clip_distance.assign(adj_index.size(), 0.0);
  cells.max_neighbour_weight.assign(n, -std::numeric_limits<double>::infinity());
  parallel_chunks(n, 4096, threads, [&](int64_t, int64_t begin, int64_t end) {
    std::vector<std::pair<double, int32_t>> row;
    for (int64_t i = begin; i < end; ++i) {
      const int32_t b = adj_offset[i], e = adj_offset[i + 1];
      row.clear();
      for (int32_t s = b; s < e; ++s) {
        const int32_t j = adj_index[s];
        row.emplace_back(norm2(cells.sites[j] - cells.sites[i]), s);
        cells.max_neighbour_weight[i] = std::max(cells.max_neighbour_weight[i], cells.weight(j));
      }
      std::sort(row.begin(), row.end());
      for (int32_t k = 0; k < e - b; ++k) {
        cells.clip_order[b + k] = row[k].second;
        cells.clip_distance[b + k] = std::sqrt(row[k].first);
      }
    }
  });
}

inline double power(const Vec3& p, const Vec3& x, double w) { return norm2(p - x) - w; }

// Owner search: the site whose power cell holds p, by greedy descent of the power distance over
// triangulation neighbours (see the notes), started from a hint or from the site nearest to p in
// Morton order (hidden sites skipped). Over candidate rows (not the triangulation's) a descent
// that stops at a site i is right when p lies within i's radius R_i, since every site that can
// beat i there is in i's row (candidate_neighbours.h); farther out the site tree finishes the
// search.
class OwnerSearch {
 public:
  OwnerSearch(const PowerCells& cells, const WeightedSiteTree* tree, const Buffer<double>* radius)
      : cells_(cells), tree_(tree), radius_(radius) {
    const PowerTriangulation& pt = cells.pt;
    for (size_t k = 0; k < pt.morton_order.size(); ++k)
      if (!pt.hidden[pt.morton_order[k]]) {
        alive_order_.push_back(pt.morton_order[k]);
        alive_key_.push_back(pt.morton_key[k]);
      }
  }

  int32_t owner(const Vec3& p, int32_t hint) const {
    int32_t cur = hint < 0 ? morton_start(p) : hint;
    double best = power(p, cells_.sites[cur], cells_.weight(cur));
    for (;;) {
      int32_t next = cur;
      for (int32_t s = cells_.pt.adj_offset[cur]; s < cells_.pt.adj_offset[cur + 1]; ++s) {
        const int32_t j = cells_.pt.adj_index[s];
        const double pj = power(p, cells_.sites[j], cells_.weight(j));
        if (pj < best || (pj == best && j < next)) {
          best = pj;
          next = j;
        }
      }
      if (next == cur)
        return tree_ && norm2(p - cells_.sites[cur]) > (*radius_)[cur] * (*radius_)[cur]
                   ? tree_->power_nearest(p, cur)
                   : cur;
      cur = next;
    }
  }

 private:
  int32_t morton_start(const Vec3& p) const {
    const uint64_t key = morton_code(p, cells_.pt.key_lo, cells_.pt.key_inv_extent);
    size_t k = std::lower_bound(alive_key_.begin(), alive_key_.end(), key) - alive_key_.begin();
    if (k == alive_key_.size()) --k;
    return alive_order_[k];
  }

  const PowerCells& cells_;
  const WeightedSiteTree* tree_;
  const Buffer<double>* radius_;
  Buffer<int32_t> alive_order_;
  Buffer<uint64_t> alive_key_;
};

// Clip `poly` (relative to x_i) by h_ij (slot s); result in `out`.
// f(q) = 2 q.d - |d|^2 - w_i + w_j <= 0 with q = p - x_i, d = x_j - x_i.
inline void clip_by_bisector(const Polygon& poly, Polygon& out, const Vec3& d, double offset,
                             int32_t slot) {
  out.clear();
  const size_t n = poly.size();
  double f_first = 0, f_prev = 0;
  for (size_t k = 0; k < n; ++k) {
    const ClipVertex& P = poly[k];
    const double fP = k == 0 ? (f_first = 2 * dot(P.p, d) - offset) : f_prev;
    const ClipVertex& Q = poly[k + 1 == n ? 0 : k + 1];
    const double fQ = k + 1 == n ? f_first : 2 * dot(Q.p, d) - offset;
    f_prev = fQ;
    if (fP <= 0) {
      // An edge lying exactly on the bisector (e.g. a mesh edge on a lattice's bisector) is
      // the shared boundary with j, although nothing is cut away on this side.
      out.push_back(fP == 0 && fQ == 0 ? ClipVertex{P.p, P.rho, slot} : P);
      if (fQ > 0) {  // leaving: the cut edge starts here and runs along the bisector
        const double s = fP / (fP - fQ);
        out.push_back({P.p + s * (Q.p - P.p), P.rho + s * (Q.rho - P.rho), slot});
      }
    } else if (fQ <= 0) {  // entering: the rest of edge P->Q keeps P's label
      const double s = fP / (fP - fQ);
      out.push_back({P.p + s * (Q.p - P.p), P.rho + s * (Q.rho - P.rho), P.label});
    }
  }
}

// A mesh triangle as the traversal sees it.
struct Triangle {
  int32_t face;
  const Vec3* vertex[3];
  double rho[3];
  Vec3 normal;
  Vec3 centroid;
  double bounding_radius;  // of the sphere about the centroid holding the triangle, enlarged by 1e-12
};

Triangle triangle_of(const SurfaceMesh& mesh, int32_t f) {
  const auto& tri = mesh.faces[f];
  Triangle t;
  t.face = f;
  for (int v = 0; v < 3; ++v) {
    t.vertex[v] = &mesh.vertices[tri[v]];
    t.rho[v] = mesh.density[tri[v]];
  }
  t.normal = mesh.face_normal[f];
  t.centroid = (1.0 / 3.0) * (*t.vertex[0] + *t.vertex[1] + *t.vertex[2]);
  t.bounding_radius = 0;
  for (int v = 0; v < 3; ++v) t.bounding_radius = std::max(t.bounding_radius, norm(*t.vertex[v] - t.centroid));
  t.bounding_radius *= 1 + 1e-12;
  return t;
}

inline double max_norm2(const Polygon& poly) {
  double r2 = 0;
  for (const ClipVertex& v : poly) r2 = std::max(r2, norm2(v.p));
  return r2;
}

// poly = triangle t clipped by the power cell of site i, relative to x_i (fewer than 3 vertices:
// they do not meet in an area); `next` is scratch.
void clip_triangle_by_cell(const PowerCells& cells, const Triangle& t, int32_t i, Polygon& poly,
                           Polygon& next) {
  const Vec3& xi = cells.sites[i];
  const double wi = cells.weight(i);
  poly.clear();
  for (int v = 0; v < 3; ++v) poly.push_back({*t.vertex[v] - xi, t.rho[v], -1 - v});
  const Vec3 centre = t.centroid - xi;
  // Security radius (as in Levy's kNN-based Voronoi cells): the polygon lies within R of x_i,
  // so neighbour j can only cut it if 2 R |d| >= |d|^2 + w_i - w_j. With neighbours by
  // increasing |d| and w_j <= w_max, no later neighbour can cut once |d| > R + sqrt(R^2 + w_max - w_i).
  double radius2 = max_norm2(poly);
  const double slack = std::max(0.0, cells.max_neighbour_weight[i] - wi);
  double reach = std::sqrt(radius2) + std::sqrt(radius2 + slack);
  for (int32_t s = cells.pt.adj_offset[i]; s < cells.pt.adj_offset[i + 1] && poly.size() >= 3; ++s) {
    if (cells.clip_distance[s] > reach * (1 + 1e-12)) break;
    const int32_t slot = cells.clip_order[s];
    const int32_t j = cells.pt.adj_index[slot];
    const Vec3 d = cells.sites[j] - xi;
    const double offset = norm2(d) + wi - cells.weight(j);
    // Quick rejects: the triangle's bounding sphere, then every vertex, strictly inside the
    // half-space: nothing to clip or label.
    if (2 * dot(centre, d) + 2 * t.bounding_radius * cells.clip_distance[s] - offset < 0) continue;
    bool all_inside = true;
    for (const ClipVertex& v : poly)
      if (2 * dot(v.p, d) - offset >= 0) {
        all_inside = false;
        break;
      }
    if (all_inside) continue;
    clip_by_bisector(poly, next, d, offset, slot);
    poly.swap(next);
    radius2 = max_norm2(poly);
    reach = std::sqrt(radius2) + std::sqrt(radius2 + slack);
  }
}

struct FloodScratch {
  Buffer<int64_t> visited_by;  // [n] last triangle (+1) that queued the site
  Polygon poly, next;
  Buffer<int32_t> queue;
  // For the visits of a chunk (clip_triangles), allocated on first use: the last chunk (its
  // first triangle + 1) that visited each site, and where that chunk's visit of it is.
  Buffer<int64_t> seen_by_chunk;  // [n]
  Buffer<int32_t> visit_slot;     // [n]
};

// Flood fill of triangle t from `start`, the owner of a point of t: every cell meeting t is
// clipped once, action.piece(t, i, poly) is told its piece (relative to x_i) and returns whether
// the piece's bisector edges count, then action.edge(t, i, j, a, b) is told each bisector edge
// a -> b shared with cell j. The flood crosses every bisector edge, which reaches exactly the
// cells meeting t (see the notes). `stamp` is unique per triangle.
template <class Action>
void flood_triangle(const PowerCells& cells, const Triangle& t, int32_t start, int64_t stamp,
                    FloodScratch& S, Action& action) {
  S.queue.clear();
  S.queue.push_back(start);
  S.visited_by[start] = stamp;
  for (size_t qi = 0; qi < S.queue.size(); ++qi) {
    const int32_t i = S.queue[qi];
    clip_triangle_by_cell(cells, t, i, S.poly, S.next);
    if (S.poly.size() < 3) continue;
    const bool edges_count = action.piece(t, i, S.poly);
    const size_t np = S.poly.size();
    for (size_t m = 0; m < np; ++m) {
      const ClipVertex& a = S.poly[m];
      if (a.label < 0) continue;
      const int32_t j = cells.pt.adj_index[a.label];
      if (edges_count) action.edge(t, i, j, a, S.poly[m + 1 == np ? 0 : m + 1]);
      if (S.visited_by[j] != stamp) {
        S.visited_by[j] = stamp;
        S.queue.push_back(j);
      }
    }
  }
}

// ---- integrators ----------------------------------------------------------------------------

// Integral of a cubic over a triangle: Strang & Fix 4-point rule (weights -27/48, 25/48 x3).
inline double energy_of_triangle(double area, const Vec3& q0, const Vec3& q1, const Vec3& q2,
                                 double r0, double r1, double r2) {
  auto f = [&](double l0, double l1, double l2) {
    const Vec3 q = l0 * q0 + l1 * q1 + l2 * q2;
    return (l0 * r0 + l1 * r1 + l2 * r2) * norm2(q);
  };
  const double c = f(1.0 / 3, 1.0 / 3, 1.0 / 3);
  const double e = f(0.6, 0.2, 0.2) + f(0.2, 0.6, 0.2) + f(0.2, 0.2, 0.6);
  return area * (-27.0 / 48.0 * c + 25.0 / 48.0 * e);
}

// What a piece of cell i contributes: density-weighted area, first moment, energy, and the
// largest squared distance from x_i to a vertex of the piece (its reach).
struct PieceRecord {
  int32_t site;
  double mass;
  Vec3 moment;
  double energy;
  double reach2;
  double box_reach2;  // the same over the piece's part over RpdOptions::reach_box (-1: none)
};

// Integrals over the fan (p0, pk, pk+1) of a piece relative to x_i, with the density linear and
// the areas from the triangle's unit normal; `area` gets the piece's area.
PieceRecord integrate_piece(int32_t i, const Vec3& xi, const Polygon& poly, const Vec3& normal,
                            bool want_energy, double& area) {
  PieceRecord piece{i, 0.0, Vec3(), 0.0, max_norm2(poly), -1.0};
  area = 0;
  const ClipVertex& v0 = poly[0];
  for (size_t m = 1; m + 1 < poly.size(); ++m) {
    const ClipVertex& v1 = poly[m];
    const ClipVertex& v2 = poly[m + 1];
    const double a = 0.5 * dot(cross(v1.p - v0.p, v2.p - v0.p), normal);
    if (!(a > 0)) continue;
    area += a;
    piece.mass += a * (v0.rho + v1.rho + v2.rho) / 3.0;
    piece.moment += (a / 12.0) * ((2 * v0.rho + v1.rho + v2.rho) * v0.p + (v0.rho + 2 * v1.rho + v2.rho) * v1.p +
                                  (v0.rho + v1.rho + 2 * v2.rho) * v2.p);
    if (want_energy) piece.energy += energy_of_triangle(a, v0.p, v1.p, v2.p, v0.rho, v1.rho, v2.rho);
  }
  piece.moment += piece.mass * xi;  // the fan integrated q = p - x_i
  return piece;
}

// The largest |q|^2 over the part of the polygon (relative to x_i) over the xy box, -1 when that
// part has no area: the polygon clipped by the box's finite sides (Sutherland-Hodgman).
double max_norm2_over_box(const Polygon& poly, const Vec3& xi, const std::array<double, 4>& box) {
  Buffer<Vec3> cur, next;
  for (const ClipVertex& v : poly) cur.push_back(v.p + xi);
  for (int plane = 0; plane < 4 && cur.size() >= 3; ++plane) {
    const double c = box[plane];
    if (std::isinf(c)) continue;
    const int axis = plane / 2;
    const double sign = plane % 2 == 0 ? 1.0 : -1.0;  // inside: sign * (p[axis] - c) >= 0
    next.clear();
    for (size_t k = 0; k < cur.size(); ++k) {
      const Vec3 &P = cur[k], &Q = cur[(k + 1) % cur.size()];
      const double fP = sign * (P[axis] - c), fQ = sign * (Q[axis] - c);
      if (fP >= 0) next.push_back(P);
      if ((fP >= 0) != (fQ >= 0)) next.push_back(P + (fP / (fP - fQ)) * (Q - P));
    }
    cur.swap(next);
  }
  if (cur.size() < 3) return -1.0;
  double r2 = 0;
  for (const Vec3& p : cur) r2 = std::max(r2, norm2(p - xi));
  return r2;
}

// What a bisector edge of cell i with neighbour j (slot) contributes.
struct EdgeRecord {
  int32_t slot;
  int32_t site;           // i (the row of the slot)
  double coupling;        // Hessian coupling c_ij (if wanted)
  double length;
  Vec3 coupling_moment;   // g_ij (if wanted)
};

// Integrals along the bisector edge a -> b (relative to x_i; d = x_j - x_i) in a triangle with
// unit normal `normal`: its length, the Hessian coupling (paper Appendix B, Theorem 6: the
// density integral over the segment / (2 |d_t|), d_t the projection of d onto the triangle's
// plane) and its moment (the same integral weighted by p).
EdgeRecord integrate_bisector_edge(const ClipVertex& a, const ClipVertex& b, const Vec3& xi, const Vec3& d,
                                   const Vec3& normal, bool want_hessian, bool want_moment_derivative) {
  EdgeRecord e{a.label, -1, 0.0, norm(b.p - a.p), Vec3()};
  if (!want_hessian) return e;
  const double proj = norm(d - dot(d, normal) * normal);
  if (!(proj > 0)) return e;
  e.coupling = e.length * 0.5 * (a.rho + b.rho) / (2 * proj);
  // integral of rho q along the segment (rho and q linear), shifted back by x_i
  if (want_moment_derivative)
    e.coupling_moment =
        (e.length / (6 * 2 * proj)) * ((2 * a.rho + b.rho) * a.p + (a.rho + 2 * b.rho) * b.p) + e.coupling * xi;
  return e;
}

// The records of one chunk of triangles, reduced later in chunk order.
struct ChunkOutput {
  Buffer<PieceRecord> pieces;
  Buffer<EdgeRecord> edges;
};

// The flood fill's action: integrates every piece and, for a piece with area (one of zero area,
// where the cell touches t along an edge or at a point, has no boundary of its own), every
// bisector edge of positive length, into the chunk's records.
struct CellIntegrator {
  const std::vector<Vec3>& sites;
  bool want_energy, want_hessian, want_moment_derivative;
  const std::array<double, 4>* reach_box;
  ChunkOutput* out;

  bool piece(const Triangle& t, int32_t i, const Polygon& poly) {
    double area;
    PieceRecord r = integrate_piece(i, sites[i], poly, t.normal, want_energy, area);
    if (!(area > 0)) return false;
    if (reach_box) r.box_reach2 = max_norm2_over_box(poly, sites[i], *reach_box);
    out->pieces.push_back(r);
    return true;
  }
  void edge(const Triangle& t, int32_t i, int32_t j, const ClipVertex& a, const ClipVertex& b) {
    EdgeRecord e =
        integrate_bisector_edge(a, b, sites[i], sites[j] - sites[i], t.normal, want_hessian, want_moment_derivative);
    e.site = i;
    if (e.length > 0) out->edges.push_back(e);
  }
};

void validate_sites(const std::vector<Vec3>& sites, const std::vector<double>& weights) {
  const int32_t n = static_cast<int32_t>(sites.size());
  if (n <= 0) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "no sites given");
  if (!weights.empty() && static_cast<int32_t>(weights.size()) != n)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "weights and sites differ in count");
  for (int32_t i = 0; i < n; ++i) {
    if (!std::isfinite(sites[i].x) || !std::isfinite(sites[i].y) || !std::isfinite(sites[i].z))
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
           "site " + std::to_string(i) + " has a non-finite coordinate (NaN or inf)");
    if (!weights.empty() && !std::isfinite(weights[i]))
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "weight of site " + std::to_string(i) + " is not finite");
  }
}

void reset_outputs(const RpdOptions& options, const PowerTriangulation& pt, RpdResult& out) {
  const int32_t n = pt.n;
  const size_t slots = pt.adj_index.size();
  out.n = n;
  out.mass.assign(n, 0.0);
  out.moment.assign(n, Vec3());
  out.energy.assign(options.want_energy ? n : 0, 0.0);
  out.hidden = pt.hidden;
  out.reach.assign(n, 0.0);
  out.box_reach.assign(options.reach_box ? n : 0, 0.0);
  out.coupling.assign(slots, 0.0);
  out.boundary_length.assign(slots, 0.0);
  out.coupling_moment.assign(options.want_hessian && options.want_moment_derivative ? slots : 0, Vec3());
}

void add_records(const ChunkOutput& C, RpdResult& out) {
  for (const PieceRecord& r : C.pieces) {
    out.mass[r.site] += r.mass;
    out.moment[r.site] += r.moment;
    if (!out.energy.empty()) out.energy[r.site] += r.energy;
    out.reach[r.site] = std::max(out.reach[r.site], r.reach2);  // squared until the end of evaluate_rpd
    if (!out.box_reach.empty()) out.box_reach[r.site] = std::max(out.box_reach[r.site], r.box_reach2);
  }
  for (const EdgeRecord& e : C.edges) {
    out.coupling[e.slot] += e.coupling;
    out.boundary_length[e.slot] += e.length;
    if (!out.coupling_moment.empty()) out.coupling_moment[e.slot] += e.coupling_moment;
  }
}

// Both slots of a pair get the values integrated from the smaller index's side; the RRT valence
// counts the pairs whose boundary is longer than a rounding-level fraction of the model size
// (a shorter one is a numerical sliver, not an adjacency).
void symmetrize_and_count_valences(const PowerTriangulation& pt, double min_length, RpdResult& out) {
  const Buffer<int32_t>& adj_offset = pt.adj_offset;
  const Buffer<int32_t>& adj_index = pt.adj_index;
  const bool moments = !out.coupling_moment.empty();
  out.valence.assign(out.n, 0);
  for (int32_t i = 0; i < out.n; ++i) {
    for (int32_t s = adj_offset[i]; s < adj_offset[i + 1]; ++s) {
      const int32_t j = adj_index[s];
      if (j <= i) continue;
      const auto row_b = adj_index.begin() + adj_offset[j], row_e = adj_index.begin() + adj_offset[j + 1];
      const auto it = std::lower_bound(row_b, row_e, i);
      if (it == row_e || *it != i) continue;  // (cannot happen: the adjacency is symmetric)
      const int32_t r = static_cast<int32_t>(it - adj_index.begin());
      out.coupling[r] = out.coupling[s];
      out.boundary_length[r] = out.boundary_length[s];
      if (moments) out.coupling_moment[r] = out.coupling_moment[s];
      if (out.boundary_length[s] > min_length) {
        ++out.valence[i];
        ++out.valence[j];
      }
    }
  }
}

// A site a chunk's floods visited, with the largest distance from it to a vertex of a triangle
// it was clipped against there (the radius its security test starts from).
struct Visit {
  int32_t site;
  double radius;
};

// Clips triangles [begin, end) of the mesh's spatial order into C (emptied first); `visited`
// (optional) gets the sites the floods visited, sorted, each once with its largest radius.
void clip_triangles(const SurfaceMesh& mesh, const PowerCells& cells, const OwnerSearch& owners,
                    const RpdOptions& options, int64_t begin, int64_t end, FloodScratch& S, ChunkOutput& C,
                    Buffer<Visit>* visited) {
  C.pieces.clear();
  C.edges.clear();
  if (visited) {
    visited->clear();
    if (S.seen_by_chunk.empty()) {
      S.seen_by_chunk.assign(cells.sites.size(), 0);
      S.visit_slot.assign(cells.sites.size(), 0);
    }
  }
  CellIntegrator integrator{cells.sites, options.want_energy, options.want_hessian,
                            options.want_hessian && options.want_moment_derivative, options.reach_box, &C};
  const std::vector<int32_t>& order = mesh.spatial_order;
  int32_t hint = -1;  // the owner of the previous triangle's centroid (spatial order: close by)
  for (int64_t k = begin; k < end; ++k) {
    const Triangle t = triangle_of(mesh, order[k]);
    hint = owners.owner(t.centroid, hint);
    flood_triangle(cells, t, hint, k + 1, S, integrator);
    if (visited)
      for (int32_t i : S.queue) {
        double r2 = 0;
        for (int v = 0; v < 3; ++v) r2 = std::max(r2, norm2(*t.vertex[v] - cells.sites[i]));
        if (S.seen_by_chunk[i] != begin + 1) {
          S.seen_by_chunk[i] = begin + 1;
          S.visit_slot[i] = static_cast<int32_t>(visited->size());
          visited->push_back({i, r2});
        } else {
          Visit& v = (*visited)[S.visit_slot[i]];
          v.radius = std::max(v.radius, r2);
        }
      }
  }
  if (visited) {
    for (Visit& v : *visited) v.radius = std::sqrt(v.radius);
    std::sort(visited->begin(), visited->end(), [](const Visit& a, const Visit& b) { return a.site < b.site; });
  }
}

}  // namespace

// The last evaluation through an RpdClipCache (see the notes).
struct RpdClipCache::State {
  bool valid = false;                    // a complete pass without hidden sites is cached
  const SurfaceMesh* mesh = nullptr;
  bool want_energy = false, want_hessian = false, want_moment_derivative = false;
  std::vector<Vec3> sites;
  std::vector<double> weights;           // [n] (zeros when none were given)
  Buffer<int32_t> adj_offset, adj_index; // the rows it was clipped with
  std::vector<ChunkOutput> chunks;       // per chunk of kTrianglesPerChunk triangles
  std::vector<Buffer<Visit>> visited;    // per chunk: the sites its floods visited, sorted
  Buffer<double> radius;                 // [n] largest radius of each site over all chunks
};

namespace {

bool same_bits(const void* a, const void* b, size_t size) { return std::memcmp(a, b, size) == 0; }

// Can neighbour k (at x_k, weight w_k) cut a piece of site j (at x_j, weight w_j) whose
// triangles lie within `radius` of x_j? Not if it lies beyond the security radius of
// clip_triangle_by_cell for that piece, with a margin.
bool may_cut(const Vec3& xj, double wj, double radius, const Vec3& xk, double wk) {
  const double reach = radius + std::sqrt(radius * radius + std::max(0.0, wk - wj));
  return norm(xk - xj) <= reach * (1 + 1e-9);
}

// Per site [n]: 0 if it is clean against the cached evaluation (see the notes): its position
// and weight unchanged, and every neighbour that moved, changed weight, joined or left its row
// unable to cut its pieces, before and after.
Buffer<uint8_t> unclean_sites(const RpdClipCache::State& st, const std::vector<Vec3>& sites,
                              const std::vector<double>& weights, const PowerTriangulation& pt, int threads) {
  const int32_t n = static_cast<int32_t>(sites.size());
  auto weight = [&](int32_t i) { return weights.empty() ? 0.0 : weights[i]; };
  Buffer<uint8_t> moved(n), unclean(n);
  for (int32_t i = 0; i < n; ++i) {
    const double w = weight(i);
    moved[i] = !same_bits(&sites[i], &st.sites[i], sizeof(Vec3)) || !same_bits(&w, &st.weights[i], sizeof w);
  }
  parallel_chunks(n, 4096, threads, [&](int64_t, int64_t begin, int64_t end) {
    for (int64_t j = begin; j < end; ++j) {
      if (moved[j]) {
        unclean[j] = 1;
        continue;
      }
      const Vec3& xj = sites[j];
      const double wj = weight(static_cast<int32_t>(j)), radius = st.radius[j];
      // The old and the new row, merged (both sorted).
      int32_t a = st.adj_offset[j], ae = st.adj_offset[j + 1], b = pt.adj_offset[j], be = pt.adj_offset[j + 1];
      bool u = false;
      while (!u && (a < ae || b < be)) {
        const int32_t ka = a < ae ? st.adj_index[a] : n, kb = b < be ? pt.adj_index[b] : n;
        const int32_t k = std::min(ka, kb);
        const bool in_old = ka == k, in_new = kb == k;
        a += in_old;
        b += in_new;
        if (in_old && in_new && !moved[k]) continue;
        u = (in_old && may_cut(xj, wj, radius, st.sites[k], st.weights[k])) ||
            (in_new && may_cut(xj, wj, radius, sites[k], weight(k)));
      }
      unclean[j] = u;
    }
  });
  return unclean;
}

// Can the cached records serve this evaluation? The same mesh and outputs (coupling moments
// may be cached and not asked for: the reduction leaves them out), no site hidden.
bool cache_usable(const RpdClipCache::State& st, const SurfaceMesh& mesh, const std::vector<Vec3>& sites,
                  const RpdOptions& options, const PowerTriangulation& pt, int64_t n_chunks) {
  return st.valid && st.mesh == &mesh && st.sites.size() == sites.size() &&
         static_cast<int64_t>(st.chunks.size()) == n_chunks && st.want_energy == options.want_energy &&
         st.want_hessian == options.want_hessian &&
         (st.want_moment_derivative || !(options.want_hessian && options.want_moment_derivative)) &&
         std::none_of(pt.hidden.begin(), pt.hidden.end(), [](uint8_t h) { return h != 0; });
}

// Per chunk of triangles: 1 to clip it, 0 to keep its cached records (see the notes).
std::vector<uint8_t> chunks_to_clip(const RpdClipCache::State& st, const SurfaceMesh& mesh,
                                    const std::vector<Vec3>& sites, const std::vector<double>& weights,
                                    const RpdOptions& options, const PowerTriangulation& pt, int64_t n_chunks) {
  std::vector<uint8_t> clip(n_chunks, 1);
  if (!cache_usable(st, mesh, sites, options, pt, n_chunks)) return clip;
  const Buffer<uint8_t> unclean = unclean_sites(st, sites, weights, pt, options.threads);
  for (int64_t c = 0; c < n_chunks; ++c)
    clip[c] = std::any_of(st.visited[c].begin(), st.visited[c].end(),
                          [&](const Visit& v) { return unclean[v.site] != 0; });
  return clip;
}

// The clipping pass with a cache (see the notes): the chunks whose floods met a site that is not
// clean, or all without a usable cached evaluation, are clipped into the cache, the others keep
// their records with their slots renumbered; then every chunk is reduced in chunk order.
void clip_through_cache(const SurfaceMesh& mesh, const std::vector<Vec3>& sites,
                        const std::vector<double>& weights, const RpdOptions& options, const PowerCells& cells,
                        const OwnerSearch& owners, RpdClipCache& cache, RpdResult& out) {
  if (!cache.state) cache.state = std::make_unique<RpdClipCache::State>();
  RpdClipCache::State& st = *cache.state;
  const int32_t n = static_cast<int32_t>(sites.size());
  const int64_t n_chunks = chunk_count(static_cast<int64_t>(mesh.spatial_order.size()), kTrianglesPerChunk);
  const std::vector<uint8_t> clip = chunks_to_clip(st, mesh, sites, weights, options, cells.pt, n_chunks);
  // The chunks are clipped with the outputs the kept ones carry (coupling moments, if cached).
  RpdOptions clip_options = options;
  clip_options.want_moment_derivative = options.want_hessian && options.want_moment_derivative;
  if (cache_usable(st, mesh, sites, options, cells.pt, n_chunks))
    clip_options.want_moment_derivative |= st.want_moment_derivative;
  const bool renumber = st.valid && (!std::equal(st.adj_offset.begin(), st.adj_offset.end(),
                                                 cells.pt.adj_offset.begin(), cells.pt.adj_offset.end()) ||
                                      !std::equal(st.adj_index.begin(), st.adj_index.end(),
                                                  cells.pt.adj_index.begin(), cells.pt.adj_index.end()));
  st.valid = false;  // until the pass is complete (step_done may throw)
  st.chunks.resize(n_chunks);
  st.visited.resize(n_chunks);
  Buffer<int64_t> todo, kept;
  for (int64_t c = 0; c < n_chunks; ++c) (clip[c] ? todo : kept).push_back(c);
  cache.chunks_clipped += static_cast<int64_t>(todo.size());
  cache.chunks_kept += static_cast<int64_t>(kept.size());
  // A kept edge's neighbour cuts a clean site's piece, so it is in the site's new row too.
  if (renumber)
    parallel_chunks(static_cast<int64_t>(kept.size()), 1, options.threads, [&](int64_t k, int64_t, int64_t) {
      for (EdgeRecord& e : st.chunks[kept[k]].edges) {
        const int32_t j = st.adj_index[e.slot];
        const auto row_b = cells.pt.adj_index.begin() + cells.pt.adj_offset[e.site];
        const auto row_e = cells.pt.adj_index.begin() + cells.pt.adj_offset[e.site + 1];
        e.slot = static_cast<int32_t>(std::lower_bound(row_b, row_e, j) - cells.pt.adj_index.begin());
      }
    });
  tbb::enumerable_thread_specific<FloodScratch> scratch([&] {
    FloodScratch s;
    s.visited_by.assign(n, 0);
    return s;
  });
  const int64_t per_report = kTrianglesPerReport / kTrianglesPerChunk;
  for (int64_t group = 0; group < static_cast<int64_t>(todo.size()); group += per_report) {
    if (group > 0 && options.step_done) options.step_done();
    const int64_t count = std::min(per_report, static_cast<int64_t>(todo.size()) - group);
    parallel_chunks(count, 1, options.threads, [&](int64_t k, int64_t, int64_t) {
      const int64_t c = todo[group + k];
      const int64_t begin = c * kTrianglesPerChunk;
      const int64_t end = std::min(begin + kTrianglesPerChunk, static_cast<int64_t>(mesh.spatial_order.size()));
      clip_triangles(mesh, cells, owners, clip_options, begin, end, scratch.local(), st.chunks[c], &st.visited[c]);
    });
  }
  for (const ChunkOutput& C : st.chunks) add_records(C, out);
  st.radius.assign(n, 0.0);
  for (const Buffer<Visit>& chunk : st.visited)
    for (const Visit& v : chunk) st.radius[v.site] = std::max(st.radius[v.site], v.radius);
  st.mesh = &mesh;
  st.want_energy = options.want_energy;
  st.want_hessian = options.want_hessian;
  st.want_moment_derivative = clip_options.want_moment_derivative;
  st.sites = sites;
  st.weights.assign(n, 0.0);
  if (!weights.empty()) st.weights = weights;
  st.adj_offset = cells.pt.adj_offset;
  st.adj_index = cells.pt.adj_index;
  st.valid = std::none_of(cells.pt.hidden.begin(), cells.pt.hidden.end(), [](uint8_t h) { return h != 0; });
}

}  // namespace

RpdClipCache::RpdClipCache() = default;
RpdClipCache::~RpdClipCache() = default;

namespace {

// The clipping of every triangle by the cells of `pt`'s rows, into `out` (through the clip cache
// when one is given); with candidate rows, `tree` and the rows' `radius` complete the owner
// search.
void clip_cells(const SurfaceMesh& mesh, const std::vector<Vec3>& sites, const std::vector<double>& weights,
                const PowerTriangulation& pt, const WeightedSiteTree* tree, const Buffer<double>* radius,
                const RpdOptions& options, TraceTimer& timer, RpdResult& out) {
  const int32_t n = static_cast<int32_t>(sites.size());
  PowerCells cells{sites, weights, pt, {}, {}, {}};
  order_neighbours(cells, options.threads);
  const OwnerSearch owners(cells, tree, radius);
  timer.lap("rpd: neighbour order");

  reset_outputs(options, cells.pt, out);
  if (options.clip_cache) {
    const int64_t before = options.clip_cache->chunks_clipped;
    clip_through_cache(mesh, sites, weights, options, cells, owners, *options.clip_cache, out);
    if (trace_enabled()) {
      char label[96];
      std::snprintf(label, sizeof label, "rpd: clipping of %lld chunks (the others kept) and reduction",
                    static_cast<long long>(options.clip_cache->chunks_clipped - before));
      timer.lap(label);
    }
  } else {
    // Chunk records live in a small pool of slots, reduced in chunk order as the clipping goes
    // (parallel_chunks_ordered): the same sums, in the same order, as storing every chunk first.
    const int slots = ordered_slots(options.threads);
    Buffer<ChunkOutput> pool(slots);
    tbb::enumerable_thread_specific<FloodScratch> scratch([&] {
      FloodScratch s;
      s.visited_by.assign(n, 0);
      return s;
    });
    auto reduce_chunk = [&](int64_t, int slot) { add_records(pool[slot], out); };
    // The pass runs in fixed groups of chunks with a report between two (on this thread, where
    // step_done may throw): the same chunks, reduced in the same order as in one pass.
    const int64_t n_triangles = static_cast<int64_t>(mesh.spatial_order.size());
    for (int64_t group = 0; group < n_triangles; group += kTrianglesPerReport) {
      if (group > 0 && options.step_done) options.step_done();
      const int64_t count = std::min(kTrianglesPerReport, n_triangles - group);
      parallel_chunks_ordered(
          count, kTrianglesPerChunk, options.threads, slots,
          [&](int64_t, int64_t begin, int64_t end, int slot) {
            clip_triangles(mesh, cells, owners, options, group + begin, group + end, scratch.local(), pool[slot],
                           nullptr);
          },
          reduce_chunk);
    }
    pool.clear();
    timer.lap("rpd: clipping and ordered reduction");
  }
  if (options.step_done) options.step_done();

  symmetrize_and_count_valences(cells.pt, 1e-10 * std::max(mesh.bbox_diagonal(), 1e-300), out);
  for (double& r : out.reach) r = std::sqrt(r);
  for (double& r : out.box_reach) r = std::sqrt(r);
  timer.lap("rpd: reduction");
  out.adj_offset = cells.pt.adj_offset;
  out.adj_index = cells.pt.adj_index;
}

// Candidate rows (candidate_neighbours.h): each site's row starts from the radius
// kCandidateRadius times the distance to its kCandidateNeighbour-th nearest site; a cell whose
// reach exceeds its radius was clipped by rows that may miss a site cutting it, so its radius
// becomes kCandidateGrowth times that reach and the pass is done again, at most
// kCandidateAttempts passes in all.
constexpr int kCandidateNeighbour = 6;
constexpr double kCandidateRadius = 0.8;
constexpr double kCandidateGrowth = 1.25;
constexpr int kCandidateAttempts = 3;

// The evaluation with candidate rows; false (out unspecified) when some cell could not be
// certified in kCandidateAttempts passes or two sites coincide.
bool evaluate_with_candidates(const SurfaceMesh& mesh, const std::vector<Vec3>& sites,
                              const std::vector<double>& weights, const RpdOptions& options, TraceTimer& timer,
                              RpdResult& out) {
  const int32_t n = static_cast<int32_t>(sites.size());
  PowerTriangulationCache local_cache;
  PowerTriangulationCache& cache = options.triangulation_cache ? *options.triangulation_cache : local_cache;
  if (!cache.candidates) cache.candidates = std::make_unique<CandidateState>();
  CandidateState& state = *cache.candidates;
  if (state.tree && state.tree->has_sites(sites)) {
    state.tree->set_weights(weights);
    timer.lap("rpd: site tree kept, new weights");
  } else {
    state.tree.reset();
    if (has_coincident_sites(sites)) return false;
    state.tree = std::make_unique<WeightedSiteTree>(sites, weights);
    const WeightedSiteTree& tree = *state.tree;
    state.first_radius.assign(n, 0.0);
    const Buffer<int32_t>& order = tree.leaf_order();
    parallel_chunks(n, 4096, options.threads, [&](int64_t, int64_t begin, int64_t end) {
      for (int64_t k = begin; k < end; ++k)
        state.first_radius[order[k]] = kCandidateRadius * tree.kth_neighbour_distance(order[k], kCandidateNeighbour);
    });
    timer.lap("rpd: site tree and radii");
  }
  const WeightedSiteTree& tree = *state.tree;
  Buffer<double> radius = state.first_radius;
  // The passes go through a clip cache of their own: growing some radii changes the rows of
  // those sites and of the sites near them only, so a later pass re-clips the chunks of
  // triangles whose floods met a cell that can differ and keeps the others' records, with the
  // bits of a pass from scratch (see the notes). A reach box is not cached (full passes).
  RpdClipCache passes;
  RpdOptions pass_options = options;
  if (!options.reach_box) pass_options.clip_cache = &passes;
  for (int attempt = 0; attempt < kCandidateAttempts; ++attempt) {
    PowerTriangulation rows;
    build_candidate_rows(sites, tree, radius, options.threads, rows);
    if (trace_enabled()) {
      char label[96];
      std::snprintf(label, sizeof label, "rpd: candidate rows (%.1f per site)",
                    static_cast<double>(rows.adj_index.size()) / std::max(n, 1));
      timer.lap(label);
    }
    if (options.step_done) options.step_done();
    clip_cells(mesh, sites, weights, rows, &tree, &radius, pass_options, timer, out);
    int64_t uncertified = 0;
    for (int32_t i = 0; i < n; ++i)
      if (out.reach[i] > radius[i]) {
        radius[i] = kCandidateGrowth * out.reach[i];
        ++uncertified;
      }
    if (trace_enabled()) {
      char label[96];
      std::snprintf(label, sizeof label, "rpd: certificate (%lld cells beyond their radius)",
                    static_cast<long long>(uncertified));
      timer.lap(label);
    }
    if (uncertified == 0) {
      out.candidate_passes = attempt + 1;
      out.candidate_chunks_clipped = pass_options.clip_cache ? passes.chunks_clipped : -1;
      return true;
    }
  }
  return false;
}

// The options' source, unless the environment variable CAPSCATTER_NEIGHBOURS says
// "triangulation" or "candidates" (for side-by-side benchmarks; read once per process).
RpdOptions::Neighbours neighbour_source(const RpdOptions& options) {
  static const int forced = [] {
    const char* v = std::getenv("CAPSCATTER_NEIGHBOURS");
    if (!v) return -1;
    if (std::strcmp(v, "triangulation") == 0) return static_cast<int>(RpdOptions::Neighbours::kTriangulation);
    if (std::strcmp(v, "candidates") == 0) return static_cast<int>(RpdOptions::Neighbours::kCandidates);
    return -1;
  }();
  return forced < 0 ? options.neighbours : static_cast<RpdOptions::Neighbours>(forced);
}

}  // namespace

void evaluate_rpd(const SurfaceMesh& mesh, const std::vector<Vec3>& sites,
                  const std::vector<double>& weights, const RpdOptions& options, RpdResult& out) {
  validate_sites(sites, weights);
  if (options.reach_box && options.clip_cache)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "a reach box cannot be used with a clip cache");
  keep_large_buffers_cached();
  TraceTimer timer;
  if (neighbour_source(options) == RpdOptions::Neighbours::kCandidates && !options.clip_cache &&
      evaluate_with_candidates(mesh, sites, weights, options, timer, out))
    return;
  out.candidate_passes = 0;
  out.candidate_chunks_clipped = 0;
  PowerTriangulationCache local_cache;
  const PowerTriangulation& pt =
      build_power_triangulation(sites, weights, options.threads,
                                options.triangulation_cache ? *options.triangulation_cache : local_cache,
                                options.step_done);
  timer.lap("rpd: regular triangulation");
  if (options.step_done) options.step_done();
  clip_cells(mesh, sites, weights, pt, nullptr, nullptr, options, timer, out);
}

}  // namespace capscatter
