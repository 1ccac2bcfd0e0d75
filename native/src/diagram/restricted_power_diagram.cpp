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
#include "diagram/restricted_power_diagram.h"

#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "base/buffer.h"
#include "base/error.h"
#include "base/parallel.h"
#include "base/trace.h"
#include "diagram/power_triangulation.h"

namespace capscatter {

namespace {

constexpr int64_t kTrianglesPerChunk = 512;

// A vertex of a polygon being clipped, relative to the site x_i of the cell (q = p - x_i).
// `label` names the edge from this vertex to the next one: < 0 for a piece of the triangle's own
// boundary, else the adjacency slot of the bisector.
struct ClipVertex {
  Vec3 p;
  double rho;
  int32_t label;
};

// Per-piece and per-boundary-edge contributions, reduced later in chunk order.
struct PieceRecord {
  int32_t site;
  double mass;
  Vec3 moment;
  double energy;
};
struct EdgeRecord {
  int32_t slot;
  double coupling;
  double length;
  Vec3 coupling_moment;
};
struct ChunkOutput {
  Buffer<PieceRecord> pieces;
  Buffer<EdgeRecord> edges;
};

struct ThreadScratch {
  Buffer<int64_t> visited_by;  // [n] last triangle (+1) that queued the site
  Buffer<ClipVertex> poly, next;
  Buffer<int32_t> queue;
};

inline double power(const Vec3& p, const Vec3& x, double w) { return norm2(p - x) - w; }

// Clip `poly` (relative to x_i) by h_ij (slot s); result in `out`.
// f(q) = 2 q.d - |d|^2 - w_i + w_j <= 0 with q = p - x_i, d = x_j - x_i.
inline void clip_by_bisector(const Buffer<ClipVertex>& poly, Buffer<ClipVertex>& out,
                             const Vec3& d, double offset, int32_t slot) {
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

}  // namespace

void evaluate_rpd(const SurfaceMesh& mesh, const std::vector<Vec3>& sites,
                  const std::vector<double>& weights, const RpdOptions& options, RpdResult& out) {
  const int32_t n = static_cast<int32_t>(sites.size());
  if (n <= 0) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "no sites given");
  if (!weights.empty() && static_cast<int32_t>(weights.size()) != n)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "weights and sites differ in count");
  for (int32_t i = 0; i < n; ++i) {
    const double w = weights.empty() ? 0.0 : weights[i];
    if (!std::isfinite(sites[i].x) || !std::isfinite(sites[i].y) || !std::isfinite(sites[i].z))
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
           "site " + std::to_string(i) + " has a non-finite coordinate (NaN or inf)");
    if (!std::isfinite(w))
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "weight of site " + std::to_string(i) + " is not finite");
  }
  auto weight = [&](int32_t i) { return weights.empty() ? 0.0 : weights[i]; };

  keep_large_buffers_cached();
  TraceTimer timer;
  PowerTriangulationCache local_cache;
  const PowerTriangulation& pt = build_power_triangulation(
      sites, weights, options.threads,
      options.triangulation_cache ? *options.triangulation_cache : local_cache);
  timer.lap("rpd: regular triangulation");
  const Buffer<int32_t>& adj_offset = pt.adj_offset;
  const Buffer<int32_t>& adj_index = pt.adj_index;

  // Per site, the slots of its neighbours ordered by distance (the security radius below needs
  // that order), with the largest neighbour weight.
  Buffer<int32_t> clip_order(adj_index.size());
  Buffer<double> clip_distance(adj_index.size());  // |x_j - x_i| in clip order
  Buffer<double> max_neighbour_weight(n, -std::numeric_limits<double>::infinity());
  parallel_chunks(n, 4096, options.threads, [&](int64_t, int64_t begin, int64_t end) {
    std::vector<std::pair<double, int32_t>> row;
    for (int64_t i = begin; i < end; ++i) {
      const int32_t b = adj_offset[i], e = adj_offset[i + 1];
      row.clear();
      for (int32_t s = b; s < e; ++s) {
        const int32_t j = adj_index[s];
        row.emplace_back(norm2(sites[j] - sites[i]), s);
        max_neighbour_weight[i] = std::max(max_neighbour_weight[i], weight(j));
      }
      std::sort(row.begin(), row.end());
      for (int32_t k = 0; k < e - b; ++k) {
        clip_order[b + k] = row[k].second;
        clip_distance[b + k] = std::sqrt(row[k].first);
      }
    }
  });

  // Point location start: the site nearest in Morton order, skipping hidden ones.
  Buffer<int32_t> alive_order;
  Buffer<uint64_t> alive_key;
  for (int32_t k = 0; k < n; ++k)
    if (!pt.hidden[pt.morton_order[k]]) {
      alive_order.push_back(pt.morton_order[k]);
      alive_key.push_back(pt.morton_key[k]);
    }
  auto morton_start = [&](const Vec3& p) {
    const uint64_t key = morton_code(p, pt.key_lo, pt.key_inv_extent);
    size_t k = std::lower_bound(alive_key.begin(), alive_key.end(), key) - alive_key.begin();
    if (k == alive_key.size()) --k;
    return alive_order[k];
  };
  // Greedy descent of the power distance over triangulation neighbours (see notes).
  auto owner_of = [&](const Vec3& p, int32_t start) {
    int32_t cur = start;
    double best = power(p, sites[cur], weight(cur));
    for (;;) {
      int32_t next = cur;
      for (int32_t s = adj_offset[cur]; s < adj_offset[cur + 1]; ++s) {
        const int32_t j = adj_index[s];
        const double pj = power(p, sites[j], weight(j));
        if (pj < best || (pj == best && j < next)) {
          best = pj;
          next = j;
        }
      }
      if (next == cur) return cur;
      cur = next;
    }
  };

  timer.lap("rpd: neighbour order");
  const std::vector<int32_t>& order = mesh.spatial_order;
  const int64_t n_tri = static_cast<int64_t>(order.size());
  // Chunk records live in a small pool of slots, reduced in chunk order as the clipping goes
  // (parallel_chunks_ordered): the same sums, in the same order, as storing every chunk first.
  const int slots = ordered_slots(options.threads);
  Buffer<ChunkOutput> pool(slots);
  tbb::enumerable_thread_specific<ThreadScratch> scratch([&] {
    ThreadScratch s;
    s.visited_by.assign(n, 0);
    return s;
  });
  const bool want_energy = options.want_energy;
  const bool want_hessian = options.want_hessian;
  const bool want_moment_derivative = options.want_hessian && options.want_moment_derivative;

  out.n = n;
  out.mass.assign(n, 0.0);
  out.moment.assign(n, Vec3());
  out.energy.assign(want_energy ? n : 0, 0.0);
  out.hidden = pt.hidden;
  out.coupling.assign(adj_index.size(), 0.0);
  out.boundary_length.assign(adj_index.size(), 0.0);
  out.coupling_moment.assign(want_moment_derivative ? adj_index.size() : 0, Vec3());
  auto clip_chunk = [&](int64_t, int64_t begin, int64_t end, int slot) {
    ThreadScratch& S = scratch.local();
    ChunkOutput& C = pool[slot];
    C.pieces.clear();
    C.edges.clear();
    int32_t hint = -1;
    for (int64_t k = begin; k < end; ++k) {
      const int32_t f = order[k];
      const auto& tri = mesh.faces[f];
      const Vec3& nrm = mesh.face_normal[f];
      const Vec3 centroid =
          (1.0 / 3.0) * (mesh.vertices[tri[0]] + mesh.vertices[tri[1]] + mesh.vertices[tri[2]]);
      double bounding_radius = 0;  // of the sphere about the centroid holding the triangle
      for (int v = 0; v < 3; ++v)
        bounding_radius = std::max(bounding_radius, norm(mesh.vertices[tri[v]] - centroid));
      bounding_radius *= 1 + 1e-12;
      hint = owner_of(centroid, hint < 0 ? morton_start(centroid) : hint);
      const int64_t stamp = k + 1;
      S.queue.clear();
      S.queue.push_back(hint);
      S.visited_by[hint] = stamp;
      for (size_t qi = 0; qi < S.queue.size(); ++qi) {
        const int32_t i = S.queue[qi];
        const Vec3& xi = sites[i];
        const double wi = weight(i);
        S.poly.clear();
        for (int v = 0; v < 3; ++v)
          S.poly.push_back({mesh.vertices[tri[v]] - xi, mesh.density[tri[v]], -1 - v});
        const Vec3 centre = centroid - xi;
        // Security radius (as in Levy's kNN-based Voronoi cells): the polygon lies within R of
        // x_i, so neighbour j can only cut it if 2 R |d| >= |d|^2 + w_i - w_j. With neighbours
        // by increasing |d| and w_j <= w_max, no later neighbour can cut once
        // |d| > R + sqrt(R^2 + w_max - w_i).
        double radius2 = 0;
        for (const ClipVertex& v : S.poly) radius2 = std::max(radius2, norm2(v.p));
        const double slack = std::max(0.0, max_neighbour_weight[i] - wi);
        double reach = std::sqrt(radius2) + std::sqrt(radius2 + slack);
        for (int32_t s = adj_offset[i]; s < adj_offset[i + 1] && S.poly.size() >= 3; ++s) {
          if (clip_distance[s] > reach * (1 + 1e-12)) break;
          const int32_t slot = clip_order[s];
          const int32_t j = adj_index[slot];
          const Vec3 d = sites[j] - xi;
          const double offset = norm2(d) + wi - weight(j);
          // Quick rejects: the triangle's bounding sphere, then every vertex, strictly inside
          // the half-space: nothing to clip or label.
          if (2 * dot(centre, d) + 2 * bounding_radius * clip_distance[s] - offset < 0) continue;
          bool all_inside = true;
          for (const ClipVertex& v : S.poly)
            if (2 * dot(v.p, d) - offset >= 0) {
              all_inside = false;
              break;
            }
          if (all_inside) continue;
          clip_by_bisector(S.poly, S.next, d, offset, slot);
          S.poly.swap(S.next);
          radius2 = 0;
          for (const ClipVertex& v : S.poly) radius2 = std::max(radius2, norm2(v.p));
          reach = std::sqrt(radius2) + std::sqrt(radius2 + slack);
        }
        if (S.poly.size() < 3) continue;

        // Integrate over the fan (p0, pk, pk+1); area from the triangle's unit normal.
        PieceRecord piece{i, 0.0, Vec3(), 0.0};
        double piece_area = 0;
        const ClipVertex& v0 = S.poly[0];
        for (size_t m = 1; m + 1 < S.poly.size(); ++m) {
          const ClipVertex& v1 = S.poly[m];
          const ClipVertex& v2 = S.poly[m + 1];
          const double area = 0.5 * dot(cross(v1.p - v0.p, v2.p - v0.p), nrm);
          if (!(area > 0)) continue;
          piece_area += area;
          piece.mass += area * (v0.rho + v1.rho + v2.rho) / 3.0;
          piece.moment += (area / 12.0) * ((2 * v0.rho + v1.rho + v2.rho) * v0.p +
                                           (v0.rho + 2 * v1.rho + v2.rho) * v1.p +
                                           (v0.rho + v1.rho + 2 * v2.rho) * v2.p);
          if (want_energy)
            piece.energy += energy_of_triangle(area, v0.p, v1.p, v2.p, v0.rho, v1.rho, v2.rho);
        }
        piece.moment += piece.mass * xi;  // the fan integrated q = p - x_i
        // A piece of zero area (the cell touches t along an edge or at a point) has no boundary
        // of its own: record nothing, but still flood through it (it may be the start cell).
        const bool has_area = piece_area > 0;
        if (has_area) C.pieces.push_back(piece);

        // Bisector edges: Hessian couplings, boundary lengths, and the flood fill.
        const size_t np = S.poly.size();
        for (size_t m = 0; m < np; ++m) {
          const ClipVertex& a = S.poly[m];
          if (a.label < 0) continue;
          const ClipVertex& b = S.poly[m + 1 == np ? 0 : m + 1];
          const int32_t j = adj_index[a.label];
          const double length = norm(b.p - a.p);
          if (has_area && length > 0) {
            double coupling = 0;
            Vec3 coupling_moment;
            if (want_hessian) {
              const Vec3 d = sites[j] - xi;
              const double proj = norm(d - dot(d, nrm) * nrm);
              if (proj > 0) {
                coupling = length * 0.5 * (a.rho + b.rho) / (2 * proj);
                // integral of rho q along the segment (rho and q linear), shifted back by x_i
                if (want_moment_derivative)
                  coupling_moment = (length / (6 * 2 * proj)) * ((2 * a.rho + b.rho) * a.p + (a.rho + 2 * b.rho) * b.p) +
                                    coupling * xi;
              }
            }
            C.edges.push_back({a.label, coupling, length, coupling_moment});
          }
          if (S.visited_by[j] != stamp) {
            S.visited_by[j] = stamp;
            S.queue.push_back(j);
          }
        }
      }
    }
  };
  auto reduce_chunk = [&](int64_t, int slot) {
    const ChunkOutput& C = pool[slot];
    for (const PieceRecord& r : C.pieces) {
      out.mass[r.site] += r.mass;
      out.moment[r.site] += r.moment;
      if (want_energy) out.energy[r.site] += r.energy;
    }
    for (const EdgeRecord& e : C.edges) {
      out.coupling[e.slot] += e.coupling;
      out.boundary_length[e.slot] += e.length;
      if (want_moment_derivative) out.coupling_moment[e.slot] += e.coupling_moment;
    }
  };
  parallel_chunks_ordered(n_tri, kTrianglesPerChunk, options.threads, slots, clip_chunk, reduce_chunk);
  pool.clear();

  timer.lap("rpd: clipping and ordered reduction");
  // Symmetrize from the smaller-index side; count the RRT valence. A boundary shorter than a
  // rounding-level fraction of the model size is a numerical sliver, not an adjacency.
  const double min_length = 1e-10 * std::max(mesh.bbox_diagonal(), 1e-300);
  out.valence.assign(n, 0);
  for (int32_t i = 0; i < n; ++i) {
    for (int32_t s = adj_offset[i]; s < adj_offset[i + 1]; ++s) {
      const int32_t j = adj_index[s];
      if (j <= i) continue;
      const auto row_b = adj_index.begin() + adj_offset[j], row_e = adj_index.begin() + adj_offset[j + 1];
      const auto it = std::lower_bound(row_b, row_e, i);
      if (it == row_e || *it != i) continue;  // (cannot happen: the adjacency is symmetric)
      const int32_t r = static_cast<int32_t>(it - adj_index.begin());
      out.coupling[r] = out.coupling[s];
      out.boundary_length[r] = out.boundary_length[s];
      if (want_moment_derivative) out.coupling_moment[r] = out.coupling_moment[s];
      const double len = out.boundary_length[s];
      if (len > min_length) {
        ++out.valence[i];
        ++out.valence[j];
      }
    }
  }
  timer.lap("rpd: reduction");
  out.adj_offset = adj_offset;
  out.adj_index = adj_index;
}

}  // namespace capscatter
