// power_triangulation.cpp — CGAL Regular_triangulation_3 behind a plain-array interface.
//
// Implementation notes
//  - Kernel: Exact_predicates_inexact_constructions (exact orientation / power tests, so the
//    combinatorics are robust; we never use constructed points).
//  - Determinism: CGAL's range insertion spatially sorts after a shuffle by a default-seeded
//    boost::rand48, so the insertion order is a pure function of the input. The regular
//    triangulation does not depend on the insertion order: CGAL breaks degenerate power tests
//    (co-spherical lattices) by a symbolic perturbation that depends on the points only
//    (Devillers & Teillaud, "Perturbations for Delaunay and weighted Delaunay 3D
//    triangulations", 2011). That is what lets large inputs use CGAL's parallel insertion
//    (Parallel_tag, a spatial lock grid; its order depends on thread timing) and still give the
//    same rows, bit for bit, as one thread: rows are sorted site ids, and cell indices only serve
//    the walks. The one order-dependent case, two sites at the same position (which copy
//    survives), is detected first and inserted sequentially.
//  - Progress. The sites go in fixed batches (their boundaries depend on the count only) with a
//    report between two batches. Sequentially the batches split CGAL's own insertion sequence
//    (its spatial sort, then one located insertion after the other), so the data structure is
//    exactly the one a single range insertion builds, duplicates included; in parallel each
//    batch is one range insertion, and the triangulation is the same for the reason above.
//  - Adjacency in dimension 3: every cell carries its index in one sequential pass over the
//    cells; the row of a vertex is a walk over its incident cells, deduplicated with
//    thread-local stamp arrays (per cell and per vertex), so rows are computed in parallel with
//    read-only access to the triangulation. (CGAL's finite_adjacent_vertices marks visited cells
//    inside the data structure and cannot run concurrently.) In dimensions 1 and 2 (collinear or
//    coplanar sites) CGAL's edge iterator is used.
//  - Reuse (PowerTriangulationCache). The weight solver changes the weights, never the sites.
//    A triangulation is the regular triangulation of its vertices iff it is locally regular at
//    every facet — the vertex opposite the facet in one cell lies outside the power sphere of
//    the other cell (the lifting argument: locally convex lifted surface => convex; Edelsbrunner
//    & Shah, "Incremental topological flipping works for regular triangulations", 1996). So the
//    new weights are written into the old triangulation and every facet is tested with CGAL's
//    exact power test, infinite cells included (there the test is the orientation against the
//    hull facet, or the power circle for a coplanar hull facet). If every test is strict and
//    every site is a vertex (no hidden point, whose status could change), the old triangulation
//    IS the regular triangulation of the new weighted points — unique, since no test is
//    degenerate — and its adjacency is returned as it is: bit-identical to a rebuild. Any
//    degenerate test, or any hidden point, rebuilds from scratch.
//  - Repair by flips. A late Newton step leaves a few facets non-regular (a small fraction of
//    them: bench/README.md). Those are flipped, Lawson style: a 2-3 flip where the two cells form a convex
//    bipyramid, else a 3-2 flip of the reflex edge when it has degree 3 (CGAL's checked
//    Triangulation_3::flip; orientation tests are exact), and the facets around each flip are
//    queued in turn. The sites are fixed, so no cell inverts; what a flip sequence cannot do is
//    hide a vertex (a 4-1 flip), and in 3D it can get stuck. So the repaired triangulation
//    must pass the full certificate above, strictly, to be used; a stuck queue, a degenerate
//    test, a hull facet or too many flips rebuild from scratch instead. A certified result is
//    the unique regular triangulation, hence the same rows, bit for bit, as a rebuild.
//  - Moving a few sites (a warm start's local rounds). When at most kMaxMovedShare of the sites
//    moved or changed weight since the cached triangulation, those are removed from it and
//    inserted again as they are now (CGAL's removal and insertion keep a triangulation regular).
//    The result is used only if every site is a vertex and it passes the certificate above,
//    strictly: then it is the unique regular triangulation, the same rows as a rebuild. Only
//    cells incident to a changed site or to one of its old neighbours can have changed (the
//    cells a removal creates have the removed site's neighbours as vertices, those an insertion
//    creates the inserted site); a facet between two other cells joins the same five weighted
//    points as before. So when the cached triangulation passed the full certificate strictly,
//    only the facets of those cells are tested and only the rows of their vertices rebuilt.
//    Every decision here looks at the combinatorics only, so it does not depend on how CGAL laid
//    the cells out in memory -- which after a removal does depend on memory addresses (its hole
//    filling keys maps by handle). A repair by flips does depend on that layout (the order of
//    the flips decides whether it gets stuck), so a triangulation that had sites moved in it is
//    never repaired, only reused when certified as it is, else rebuilt: which path answers, and
//    the counters saying so, stay the same from run to run and for any thread count.
#include "diagram/power_triangulation.h"

#include "diagram/candidate_neighbours.h"

#include <tbb/scalable_allocator.h>
// CGAL's containers allocate through this macro: see buffer.h for why not std::allocator.
#define CGAL_ALLOCATOR(T) tbb::scalable_allocator<T>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Regular_triangulation_3.h>
#include <CGAL/Spatial_sort_traits_adapter_3.h>
#include <CGAL/property_map.h>
#include <CGAL/spatial_sort.h>
#include <CGAL/Triangulation_cell_base_with_info_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <limits>
#include <type_traits>

#include "base/parallel.h"
#include "base/trace.h"
#include "geometry/surface_mesh.h"

namespace capscatter {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
struct SiteId {
  int32_t id = -1;
};
using Vb0 = CGAL::Regular_triangulation_vertex_base_3<K>;
using Vb = CGAL::Triangulation_vertex_base_with_info_3<SiteId, K, Vb0>;
// Cells carry their index (adjacency walk stamps). Hidden points are not needed afterwards:
// discarding them saves a list per cell.
using Cb0 = CGAL::Triangulation_cell_base_with_info_3<int32_t, K>;
using Cb = CGAL::Regular_triangulation_cell_base_3<K, Cb0, CGAL::Discard_hidden_points>;
// Two data structures: CGAL's concurrent one (Parallel_tag) for the parallel insertion, and
// the sequential one otherwise, whose plain containers insert faster (bench/cgal_insertion.sh).
template <class ConcurrencyTag>
using RtOf = CGAL::Regular_triangulation_3<K, CGAL::Triangulation_data_structure_3<Vb, Cb, ConcurrencyTag>>;
using SequentialRt = RtOf<CGAL::Sequential_tag>;
using ParallelRt = RtOf<CGAL::Parallel_tag>;
using WPoint = K::Weighted_point_3;

constexpr int64_t kVerticesPerChunk = 1024;
// The insertion reports (between_batches) after every this many sites.
constexpr int64_t kSitesPerBatch = 8192;
// CGAL's parallel insertion only for this many sites on at least this many threads. On 2 cores
// it is slower than the sequential insertion at every size, and several times slower while
// another process holds one of the cores (its lock grid waits for a descheduled thread); both
// in bench/README.md. The sequential insertion gives the same rows (see the notes).
constexpr int32_t kParallelInsertionMinSites = 30000;
constexpr int kParallelInsertionMinThreads = 8;
constexpr int64_t kCellsPerChunk = 8192;
// Repair by flips only for this few non-regular facets (per cell of the triangulation), with
// this many flips per such facet at most; beyond, CGAL's insertion is the faster way.
constexpr double kMaxRepairFacetsPerCell = 0.1;
constexpr int64_t kMaxFlipsPerRepairFacet = 16;
constexpr int32_t kDeadCell = -2;  // cell info of a cell a 3-2 flip deletes (repair queue)
// Sites moved in the cached triangulation (removed and inserted again) only up to this share of
// them; beyond, CGAL's insertion from scratch is the faster way.
constexpr double kMaxMovedShare = 0.05;

// The number of threads `threads` stands for (0 = all cores of the caller's arena), >= 1.
int thread_count(int threads) {
  const int t = threads > 0 ? threads : tbb::this_task_arena::max_concurrency();
  return t > 0 ? t : 1;
}

}  // namespace

namespace {

// One CGAL triangulation with the handles the walks and the certificate need.
template <class Rt>
struct Triangulation {
  Rt rt;
  Buffer<typename Rt::Vertex_handle> vertex_of;  // [n]
  Buffer<typename Rt::Cell_handle> cells;        // every cell (infinite ones too), by index
};

}  // namespace

struct PowerTriangulationCache::State {
  std::vector<Vec3> sites;                  // the sites the current triangulation was built for
  // Exactly one of the two holds the current triangulation (the other is empty).
  std::unique_ptr<Triangulation<SequentialRt>> sequential;
  std::unique_ptr<Triangulation<ParallelRt>> parallel;
  bool reusable = false;                    // dimension 3 and every site a vertex
  bool strict = false;                      // every facet passed the certificate strictly
  bool canonical = false;                   // laid out as CGAL's insertion lays it out (see the notes)
  PowerTriangulation pt;                    // what the last call returned
};

PowerTriangulationCache::PowerTriangulationCache() = default;
PowerTriangulationCache::~PowerTriangulationCache() = default;

namespace {

using State = PowerTriangulationCache::State;

// Do two sites have the same position? `keyed` is (Morton key, site) sorted: equal positions
// have equal keys, so only sites within a run of equal keys are compared.
bool has_coincident_sites(const Buffer<std::pair<uint64_t, int32_t>>& keyed, const std::vector<Vec3>& sites) {
  const int32_t n = static_cast<int32_t>(keyed.size());
  for (int32_t k = 0, end; k < n; k = end) {
    for (end = k + 1; end < n && keyed[end].first == keyed[k].first; ++end) {}
    for (int32_t a = k; a < end; ++a)
      for (int32_t b = a + 1; b < end; ++b)
        if (std::memcmp(&sites[keyed[a].second], &sites[keyed[b].second], sizeof(Vec3)) == 0) return true;
  }
  return false;
}

// Number the cells (info) in iteration order and list them in tr.cells.
template <class Rt>
void number_cells(Triangulation<Rt>& tr) {
  int32_t k = 0;
  tr.cells.clear();
  tr.cells.reserve(tr.rt.tds().number_of_cells());
  for (auto c = tr.rt.all_cells_begin(); c != tr.rt.all_cells_end(); ++c) {
    c->info() = k++;
    tr.cells.push_back(c);
  }
}

// Rows of the adjacency in dimension 3, in parallel (see the notes), for the sites `alive` (any
// order; the rows land at their site's offset). The cells are first copied
// into flat arrays (site ids, neighbour indices): the walks then stay in a few MB of memory
// instead of chasing CGAL's handles.
template <class Rt>
void adjacency_from_cells(const Triangulation<Rt>& tr, const Buffer<int32_t>& alive, int threads,
                          PowerTriangulation& pt) {
  const Rt& rt = tr.rt;
  const int32_t n = pt.n;
  const int64_t n_cells = static_cast<int64_t>(tr.cells.size());
  const int64_t n_alive = static_cast<int64_t>(alive.size());
  const auto infinite = rt.infinite_vertex();
  Buffer<int32_t> cell_site(4 * n_cells), cell_next(4 * n_cells), first_cell(n, -1);
  parallel_chunks(n_cells, kCellsPerChunk, threads, [&](int64_t, int64_t begin, int64_t end) {
    for (int64_t k = begin; k < end; ++k) {
      const typename Rt::Cell_handle c = tr.cells[k];
      for (int i = 0; i < 4; ++i) {
        const typename Rt::Vertex_handle u = c->vertex(i);
        cell_site[4 * k + i] = u == infinite ? -1 : u->info().id;
        cell_next[4 * k + i] = c->neighbor(i)->info();
      }
    }
  });
  for (int32_t id : alive) first_cell[id] = tr.vertex_of[id]->cell()->info();

  struct Marks {
    Buffer<int32_t> cell, site, stack;
  };
  tbb::enumerable_thread_specific<Marks> marks([&] {
    Marks m;
    m.cell.assign(n_cells, -1);
    m.site.assign(n, -1);
    return m;
  });
  const int64_t n_chunks = chunk_count(n_alive, kVerticesPerChunk);
  std::vector<Buffer<int32_t>> rows(n_chunks);
  parallel_chunks(n_alive, kVerticesPerChunk, threads, [&](int64_t c, int64_t begin, int64_t end) {
    Marks& M = marks.local();
    Buffer<int32_t>& flat = rows[c];
    for (int64_t a = begin; a < end; ++a) {
      const int32_t id = alive[a];
      const size_t row_begin = flat.size();
      M.stack.clear();
      M.stack.push_back(first_cell[id]);
      M.cell[first_cell[id]] = id;
      M.site[id] = id;
      while (!M.stack.empty()) {
        const int32_t cell = M.stack.back();
        M.stack.pop_back();
        const int32_t* vs = &cell_site[4 * static_cast<int64_t>(cell)];
        const int32_t* ns = &cell_next[4 * static_cast<int64_t>(cell)];
        for (int k = 0; k < 4; ++k) {
          if (vs[k] == id) continue;
          const int32_t u = vs[k];
          if (u >= 0 && M.site[u] != id) {
            M.site[u] = id;
            flat.push_back(u);
          }
          // The cell across the facet opposite vertex k shares the other three, id among them.
          if (M.cell[ns[k]] != id) {
            M.cell[ns[k]] = id;
            M.stack.push_back(ns[k]);
          }
        }
      }
      std::sort(flat.begin() + row_begin, flat.end());
      pt.adj_offset[id + 1] = static_cast<int32_t>(flat.size() - row_begin);
    }
  });
  for (int32_t i = 0; i < n; ++i) pt.adj_offset[i + 1] += pt.adj_offset[i];
  pt.adj_index.resize(pt.adj_offset[n]);
  parallel_chunks(n_alive, kVerticesPerChunk, threads, [&](int64_t c, int64_t begin, int64_t end) {
    const int32_t* src = rows[c].data();
    for (int64_t a = begin; a < end; ++a) {
      const int32_t id = alive[a];
      const int32_t len = pt.adj_offset[id + 1] - pt.adj_offset[id];
      std::copy(src, src + len, pt.adj_index.begin() + pt.adj_offset[id]);
      src += len;
    }
  });
}

// The order in which CGAL's range insertion inserts `input`: its spatial sort (a shuffle by a
// default-seeded rand48, then a multiscale Hilbert sort), a pure function of the points.
Buffer<int32_t> cgal_insertion_order(const Buffer<std::pair<WPoint, SiteId>>& input) {
  std::vector<K::Point_3> points;
  points.reserve(input.size());
  for (const auto& e : input) points.push_back(e.first.point());
  std::vector<std::size_t> order(input.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = k;
  using PointMap = CGAL::Pointer_property_map<K::Point_3>::type;
  CGAL::spatial_sort(order.begin(), order.end(),
                     CGAL::Spatial_sort_traits_adapter_3<K, PointMap>(CGAL::make_property_map(points)));
  return Buffer<int32_t>(order.begin(), order.end());
}

// Inserts `input` into the empty rt in batches of kSitesPerBatch, calling between_batches (on
// this thread; it may throw, leaving rt partly built) between two batches. Sequential: CGAL's
// own insertion sequence (cgal_insertion_order, each point located from the last one's cell),
// split, so the data structure is the one a single range insertion builds. Parallel: CGAL's
// range insertion per batch of that order. Either way the batches only interrupt the insertion:
// the regular triangulation does not depend on the order (see the notes).
template <class Rt>
void insert_in_batches(const Buffer<std::pair<WPoint, SiteId>>& input, const CGAL::Bbox_3& box, int threads,
                       const std::function<void()>& between_batches, Rt& rt) {
  const Buffer<int32_t> order = cgal_insertion_order(input);
  const int64_t n = static_cast<int64_t>(order.size());
  typename Rt::Cell_handle hint;
  for (int64_t begin = 0; begin < n; begin += kSitesPerBatch) {
    if (begin > 0 && between_batches) between_batches();
    const int64_t end = std::min(n, begin + kSitesPerBatch);
    if constexpr (std::is_same_v<Rt, ParallelRt>) {
      (void)hint;
      Buffer<std::pair<WPoint, SiteId>> batch;
      batch.reserve(end - begin);
      for (int64_t k = begin; k < end; ++k) batch.push_back(input[order[k]]);
      typename Rt::Lock_data_structure lock(box, 50);
      rt.set_lock_data_structure(&lock);
      struct Unlock {
        Rt& rt;
        ~Unlock() { rt.set_lock_data_structure(nullptr); }
      } unlock{rt};
      with_threads(threads, [&] { rt.insert(batch.begin(), batch.end()); });
    } else {
      (void)box;
      (void)threads;
      for (int64_t k = begin; k < end; ++k) {
        const auto& [p, id] = input[order[k]];
        typename Rt::Locate_type lt;
        int li, lj;
        const typename Rt::Cell_handle c = rt.locate(p, lt, li, lj, hint);
        const typename Rt::Vertex_handle v = rt.insert(p, lt, c, li, lj);
        if (v != typename Rt::Vertex_handle()) {
          v->info() = id;
          hint = v->cell();
        } else {
          hint = c;  // hidden
        }
      }
    }
  }
}

// Inserts `input` into tr (emptied first) and computes the rows of pt (n, hidden, adj_*; the
// Morton order is already set).
template <class Rt>
void triangulate(const Buffer<std::pair<WPoint, SiteId>>& input, const CGAL::Bbox_3& box, int threads,
                 const std::function<void()>& between_batches, Triangulation<Rt>& tr, PowerTriangulation& pt,
                 bool& reusable) {
  const int32_t n = pt.n;
  Rt& rt = tr.rt;
  rt.clear();
  tr.cells.clear();
  tr.vertex_of.assign(n, typename Rt::Vertex_handle());
  TraceTimer timer;
  insert_in_batches(input, box, threads, between_batches, rt);
  timer.lap("rpd: CGAL insertion");
  if (between_batches) between_batches();  // the adjacency below is a step of its own

  Buffer<int32_t> alive;
  alive.reserve(n);
  for (auto v = rt.finite_vertices_begin(); v != rt.finite_vertices_end(); ++v) {
    pt.hidden[v->info().id] = 0;
    tr.vertex_of[v->info().id] = v;
  }

  if (rt.dimension() == 3) {
    // Walk the vertices in Morton order: consecutive walks then share most of their cells,
    // which stay in cache (in id order, 100K sites spent most of the walk in cache misses).
    for (int32_t id : pt.morton_order)
      if (!pt.hidden[id]) alive.push_back(id);
    number_cells(tr);
    adjacency_from_cells(tr, alive, threads, pt);
    reusable = static_cast<int32_t>(alive.size()) == n;
    timer.lap("rpd: adjacent vertices");
    return;
  }

  Buffer<std::pair<int32_t, int32_t>> edges;
  if (rt.dimension() >= 1) {  // 1 or 2: all sites collinear or coplanar
    edges.reserve(static_cast<size_t>(rt.number_of_finite_edges()) * 2);
    for (auto e = rt.finite_edges_begin(); e != rt.finite_edges_end(); ++e) {
      const int32_t a = e->first->vertex(e->second)->info().id;
      const int32_t b = e->first->vertex(e->third)->info().id;
      edges.emplace_back(a, b);
      edges.emplace_back(b, a);
    }
  }  // dimension 0: a single distinct site, no neighbours
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  for (const auto& e : edges) ++pt.adj_offset[e.first + 1];
  for (int32_t i = 0; i < n; ++i) pt.adj_offset[i + 1] += pt.adj_offset[i];
  pt.adj_index.resize(edges.size());
  for (size_t k = 0; k < edges.size(); ++k) pt.adj_index[k] = edges[k].second;  // already sorted
}

// Returns whether CGAL's parallel insertion built it.
bool build(const std::vector<Vec3>& sites, const std::vector<double>& weights, int threads,
           const std::function<void()>& between_batches, State& st) {
  const int32_t n = static_cast<int32_t>(sites.size());
  st.reusable = false;
  st.strict = false;
  st.canonical = true;
  st.sites = sites;
  PowerTriangulation& pt = st.pt;
  pt.n = n;
  pt.hidden.assign(n, 1);
  pt.adj_offset.assign(n + 1, 0);
  pt.adj_index.clear();
  pt.morton_order.clear();
  pt.morton_key.clear();
  if (n == 0) {
    st.sequential.reset();
    st.parallel.reset();
    return false;
  }

  Vec3 lo, hi;
  const Buffer<std::pair<uint64_t, int32_t>> keyed = set_morton_order(sites, pt, lo, hi);

  Buffer<std::pair<WPoint, SiteId>> input(n);
  for (int32_t i = 0; i < n; ++i) {
    const double w = weights.empty() ? 0.0 : weights[i];
    input[i] = {WPoint(K::Point_3(sites[i].x, sites[i].y, sites[i].z), w), SiteId{i}};
  }
  // CGAL's parallel insertion (see the notes) for large inputs on several threads, when no two
  // sites coincide (which copy of a duplicate survives depends on the insertion order).
  const bool parallel = n >= kParallelInsertionMinSites && thread_count(threads) >= kParallelInsertionMinThreads &&
                        !has_coincident_sites(keyed, sites);
  const CGAL::Bbox_3 box(lo.x, lo.y, lo.z, hi.x, hi.y, hi.z);
  if (parallel) {
    st.sequential.reset();
    if (!st.parallel) st.parallel = std::make_unique<Triangulation<ParallelRt>>();
    triangulate(input, box, threads, between_batches, *st.parallel, pt, st.reusable);
  } else {
    st.parallel.reset();
    if (!st.sequential) st.sequential = std::make_unique<Triangulation<SequentialRt>>();
    triangulate(input, box, threads, between_batches, *st.sequential, pt, st.reusable);
  }
  return parallel;
}

// The power test of facet (c, i): is the vertex across it outside the power sphere of c?
// ON_UNBOUNDED_SIDE: locally regular; ON_BOUNDARY: degenerate; ON_BOUNDED_SIDE: not regular.
template <class Rt>
CGAL::Bounded_side facet_test(const Rt& rt, typename Rt::Cell_handle c, int i) {
  const typename Rt::Cell_handle d = c->neighbor(i);
  const typename Rt::Vertex_handle mirror = d->vertex(d->index(c));
  return mirror == rt.infinite_vertex() ? rt.side_of_power_sphere(d, c->vertex(i)->point(), false)
                                        : rt.side_of_power_sphere(c, mirror->point(), false);
}

// Every facet of the cached triangulation, with the current weights, tested once (from its
// lower-index cell; cells are numbered by tr.cells). Returns false on a degenerate test or
// when more than `max_bad` facets are not regular; else the non-regular ones are in `bad`, in
// cell order.
template <class Rt>
bool find_irregular_facets(Triangulation<Rt>& tr, int threads, int64_t max_bad,
                           std::vector<std::pair<typename Rt::Cell_handle, int>>& bad) {
  using Facet = std::pair<typename Rt::Cell_handle, int>;
  const Rt& rt = tr.rt;
  const int64_t n_cells = static_cast<int64_t>(tr.cells.size());
  std::vector<std::vector<Facet>> found(chunk_count(n_cells, kCellsPerChunk));
  std::atomic<int64_t> count{0};
  std::atomic<bool> degenerate{false};
  parallel_chunks(n_cells, kCellsPerChunk, threads, [&](int64_t chunk, int64_t begin, int64_t end) {
    for (int64_t k = begin; k < end; ++k) {
      if (degenerate.load(std::memory_order_relaxed) || count.load(std::memory_order_relaxed) > max_bad) return;
      const typename Rt::Cell_handle c = tr.cells[k];
      for (int i = 0; i < 4; ++i) {
        if (c->neighbor(i)->info() < k) continue;  // each facet once, from its lower-index cell
        const CGAL::Bounded_side side = facet_test(rt, c, i);
        if (side == CGAL::ON_UNBOUNDED_SIDE) continue;
        if (side == CGAL::ON_BOUNDARY) degenerate.store(true, std::memory_order_relaxed);
        found[chunk].emplace_back(c, i);
        count.fetch_add(1, std::memory_order_relaxed);
      }
    }
  });
  if (degenerate.load() || count.load() > max_bad) return false;
  bad.clear();
  for (const auto& f : found) bad.insert(bad.end(), f.begin(), f.end());
  return true;
}

// Flips the non-regular facets `bad` away (see the notes). Returns true when the queue emptied
// with at most `max_flips` flips, every test on the way strict and finite; the caller must still
// certify the whole triangulation. On false the triangulation is valid but not regular.
template <class Rt>
bool flip_to_regular(Rt& rt, const std::vector<std::pair<typename Rt::Cell_handle, int>>& bad, int64_t max_flips) {
  using Cell = typename Rt::Cell_handle;
  using Vertex = typename Rt::Vertex_handle;
  // A queued facet names its cell and its three vertices: flips reuse cells, so an entry whose
  // cell no longer holds those vertices (or was deleted) is stale and skipped.
  struct Entry {
    Cell c;
    Vertex v[3];
  };
  std::vector<Entry> queue;
  auto push = [&](Cell c, int i) {
    Entry e{c, {}};
    for (int k = 0, m = 0; k < 4; ++k)
      if (k != i) e.v[m++] = c->vertex(k);
    queue.push_back(e);
  };
  // The index in e.c of the vertex opposite e's facet, or -1 if the entry is stale.
  auto facet_index = [](const Entry& e) {
    if (e.c->info() == kDeadCell) return -1;
    int i = -1, found = 0;
    for (int k = 0; k < 4; ++k) {
      const Vertex u = e.c->vertex(k);
      if (u == e.v[0] || u == e.v[1] || u == e.v[2]) ++found;
      else i = k;
    }
    return found == 3 ? i : -1;
  };
  for (const auto& f : bad) push(f.first, f.second);
  std::vector<Entry> stuck;
  int64_t flips = 0;
  // Facets neither flip can take now may become flippable once their neighbourhood changed:
  // they are retried in further passes while a pass flips anything (flips only ever lower the
  // lifted surface, so there are no cycles; a stuck facet ends the repair).
  for (int64_t flips_before = -1; flips != flips_before && !queue.empty();) {
    flips_before = flips;
    while (!queue.empty()) {
      const Entry e = queue.back();
      queue.pop_back();
      const Cell c = e.c;
      const int i = facet_index(e);
      if (i < 0) continue;  // stale: the facet is gone
      const CGAL::Bounded_side side = facet_test(rt, c, i);
      if (side == CGAL::ON_UNBOUNDED_SIDE) continue;
      if (side == CGAL::ON_BOUNDARY || rt.is_infinite(c) || rt.is_infinite(c->neighbor(i))) return false;
      if (flips >= max_flips) return false;
      const Vertex p = c->vertex(i);
      const Cell n = c->neighbor(i);
      const Vertex q = n->vertex(n->index(c));
      if (rt.flip(c, i)) {  // 2-3: three cells around the new edge pq; queue their outer facets
        ++flips;
        int a = c->index(p), b = c->index(q);
        typename Rt::Cell_circulator cc = rt.incident_cells(c, a, b), done = cc;
        do {
          const Cell x = cc;
          x->info() = 0;
          push(x, x->index(p));
          push(x, x->index(q));
        } while (++cc != done);
        continue;
      }
      // Not convex: try the 3-2 flip of a reflex edge of the facet (degree 3 checked by CGAL).
      bool flipped = false;
      for (int k = 0; k < 3 && !flipped; ++k) {
        const Vertex a = e.v[k], b = e.v[(k + 1) % 3];
        const Vertex r = e.v[(k + 2) % 3];  // the new facet will be p q r
        const int ia = c->index(a), ib = c->index(b);
        const int32_t info = c->info();
        c->info() = kDeadCell;  // CGAL deletes c in a 3-2 flip
        if (rt.flip(c, ia, ib)) {
          flipped = true;
          ++flips;
          Cell x;
          int xi, xj, xk;
          if (!rt.is_facet(p, q, r, x, xi, xj, xk)) return false;  // cannot happen
          for (const Cell y : {x, x->neighbor(6 - xi - xj - xk)}) {
            y->info() = 0;
            for (int m = 0; m < 4; ++m)
              if (y->vertex(m) != p && y->vertex(m) != q && y->vertex(m) != r) {
                // the cell's own vertex off pqr is opposite pqr; queue the other three facets
                for (int t = 0; t < 4; ++t)
                  if (t != m) push(y, t);
              }
          }
        } else {
          c->info() = info;
        }
      }
      if (!flipped) stuck.push_back(e);
    }
    queue.swap(stuck);
    stuck.clear();
  }
  for (const Entry& e : queue) {  // still stuck after the last pass?
    const int i = facet_index(e);
    if (i >= 0 && facet_test(rt, e.c, i) != CGAL::ON_UNBOUNDED_SIDE) return false;
  }
  return true;
}

// Is the cached triangulation, with `weights` written into it, the regular triangulation of
// the weighted sites, possibly after a repair by flips? (See the notes; the sites are known to be
// the cached ones.) On true, pt's rows are up to date. between_batches (optional) runs between
// the steps of a repair and may throw, leaving tr half repaired (the caller then forgets it).
template <class Rt>
bool certify_or_repair(Triangulation<Rt>& tr, PowerTriangulation& pt, const std::vector<double>& weights,
                       int threads, bool may_flip, const std::function<void()>& between_batches,
                       bool& repaired) {
  repaired = false;
  const int32_t n = pt.n;
  for (int32_t i = 0; i < n; ++i) {
    const typename Rt::Vertex_handle v = tr.vertex_of[i];
    v->set_point(WPoint(v->point().point(), weights.empty() ? 0.0 : weights[i]));
  }
  const int64_t max_bad = static_cast<int64_t>(kMaxRepairFacetsPerCell * static_cast<double>(tr.cells.size()));
  std::vector<std::pair<typename Rt::Cell_handle, int>> bad;
  if (!find_irregular_facets(tr, threads, max_bad, bad)) return false;
  if (bad.empty()) return true;
  if (n < 6 || !may_flip) return false;  // CGAL's flips need a few vertices; rebuilding costs nothing here
  if (between_batches) between_batches();
  if (!flip_to_regular(tr.rt, bad, kMaxFlipsPerRepairFacet * static_cast<int64_t>(bad.size()))) return false;
  if (between_batches) between_batches();
  number_cells(tr);
  if (!find_irregular_facets(tr, threads, 0, bad) || !bad.empty()) return false;
  if (between_batches) between_batches();
  Buffer<int32_t> alive(pt.morton_order.begin(), pt.morton_order.end());  // every site is a vertex
  std::fill(pt.adj_offset.begin(), pt.adj_offset.end(), 0);
  pt.adj_index.clear();
  adjacency_from_cells(tr, alive, threads, pt);
  repaired = true;
  return true;
}

// Not reusable while it runs: a throw from between_batches leaves a triangulation that is
// neither the old one nor certified.
bool certify_or_repair(State& st, const std::vector<double>& weights, int threads,
                       const std::function<void()>& between_batches, bool& repaired) {
  if (!st.reusable) return false;
  st.reusable = false;
  st.strict = st.parallel
                  ? certify_or_repair(*st.parallel, st.pt, weights, threads, st.canonical, between_batches, repaired)
                  : certify_or_repair(*st.sequential, st.pt, weights, threads, st.canonical, between_batches, repaired);
  st.reusable = st.strict;
  return st.strict;
}

// Calls f(c) for every cell incident to a vertex of `around` (a cell shared by several of them
// once per such vertex); stops and returns false as soon as f returns false.
template <class F>
bool for_each_cell_around(const SequentialRt& rt, const Buffer<SequentialRt::Vertex_handle>& around, F&& f) {
  std::vector<SequentialRt::Cell_handle> cells;
  for (const SequentialRt::Vertex_handle v : around) {
    cells.clear();
    rt.incident_cells(v, std::back_inserter(cells));
    for (const SequentialRt::Cell_handle c : cells)
      if (!f(c)) return false;
  }
  return true;
}

// Are the facets of every cell incident to a vertex of `around` locally regular, strictly?
bool facets_regular_around(const SequentialRt& rt, const Buffer<SequentialRt::Vertex_handle>& around) {
  return for_each_cell_around(rt, around, [&](SequentialRt::Cell_handle c) {
    for (int i = 0; i < 4; ++i)
      if (facet_test(rt, c, i) != CGAL::ON_UNBOUNDED_SIDE) return false;
    return true;
  });
}

// pt's rows of the sites `ids` (sorted) recomputed from the triangulation, the others kept.
void update_rows(const Triangulation<SequentialRt>& tr, const Buffer<int32_t>& ids, PowerTriangulation& pt) {
  const int32_t n = pt.n;
  const SequentialRt& rt = tr.rt;
  Buffer<int32_t> offset(n + 1, 0), index;
  index.reserve(pt.adj_index.size() + 64 * ids.size());
  std::vector<SequentialRt::Vertex_handle> adjacent;
  size_t next = 0;
  for (int32_t i = 0; i < n; ++i) {
    if (next < ids.size() && ids[next] == i) {
      ++next;
      adjacent.clear();
      rt.finite_adjacent_vertices(tr.vertex_of[i], std::back_inserter(adjacent));
      const size_t begin = index.size();
      for (const SequentialRt::Vertex_handle u : adjacent) index.push_back(u->info().id);
      std::sort(index.begin() + begin, index.end());
    } else {
      index.insert(index.end(), pt.adj_index.begin() + pt.adj_offset[i], pt.adj_index.begin() + pt.adj_offset[i + 1]);
    }
    offset[i + 1] = static_cast<int32_t>(index.size());
  }
  pt.adj_offset.swap(offset);
  pt.adj_index.swap(index);
}

// Moves the few changed sites of the cached sequential triangulation (see the notes): each site
// whose position or weight changed is removed, then inserted again as it is now, and the
// result must pass the certificate, strictly, with every site a vertex. Only the cells around
// the changed sites and their old neighbours can have changed, so when the cached triangulation
// passed the full certificate strictly, only their facets are tested and only the rows of
// their vertices recomputed; otherwise the full certificate runs. On true, st and its rows are
// those of the new sites; on false the cache keeps nothing it would reuse.
bool move_changed_sites(State& st, const std::vector<Vec3>& sites, const std::vector<double>& weights, int threads) {
  const int32_t n = static_cast<int32_t>(sites.size());
  if (!st.reusable || !st.sequential || static_cast<int32_t>(st.sites.size()) != n || n < 6) return false;
  Triangulation<SequentialRt>& tr = *st.sequential;
  SequentialRt& rt = tr.rt;
  PowerTriangulation& pt = st.pt;
  Buffer<int32_t> changed;
  for (int32_t i = 0; i < n; ++i) {
    const double w = weights.empty() ? 0.0 : weights[i];
    const double old_w = tr.vertex_of[i]->point().weight();
    if (std::memcmp(&sites[i], &st.sites[i], sizeof(Vec3)) != 0 || std::memcmp(&w, &old_w, sizeof w) != 0)
      changed.push_back(i);
  }
  if (changed.empty() || static_cast<double>(changed.size()) > kMaxMovedShare * n) return false;
  const bool local = st.strict;
  // The changed sites and their old neighbours: every cell that can change is incident to one.
  Buffer<uint8_t> near(n, 0);
  for (int32_t i : changed) {
    near[i] = 1;
    for (int32_t s = pt.adj_offset[i]; s < pt.adj_offset[i + 1]; ++s) near[pt.adj_index[s]] = 1;
  }
  st.reusable = false;  // until the moved triangulation is certified
  st.strict = false;
  st.canonical = false;  // a removal lays cells out in an order of memory addresses
  st.sites.clear();
  for (int32_t i : changed) {
    rt.remove(tr.vertex_of[i]);
    tr.vertex_of[i] = SequentialRt::Vertex_handle();
    if (rt.dimension() != 3) return false;
  }
  SequentialRt::Cell_handle hint;
  for (int32_t i : changed) {
    const WPoint p(K::Point_3(sites[i].x, sites[i].y, sites[i].z), weights.empty() ? 0.0 : weights[i]);
    const SequentialRt::Vertex_handle v = rt.insert(p, hint);
    if (v == SequentialRt::Vertex_handle() || v->info().id != -1) return false;  // hidden, or on another site
    v->info().id = i;
    tr.vertex_of[i] = v;
    hint = v->cell();
  }
  if (static_cast<int32_t>(rt.number_of_vertices()) != n) return false;  // an insertion hid a site
  number_cells(tr);
  Vec3 lo, hi;
  set_morton_order(sites, pt, lo, hi);
  if (local) {
    Buffer<SequentialRt::Vertex_handle> around;
    for (int32_t i = 0; i < n; ++i)
      if (near[i]) around.push_back(tr.vertex_of[i]);
    if (!facets_regular_around(rt, around)) return false;
    // Rows change only for vertices of changed cells, all incident to `around`.
    Buffer<uint8_t> row_changes(n, 0);
    for_each_cell_around(rt, around, [&](SequentialRt::Cell_handle c) {
      for (int k = 0; k < 4; ++k)
        if (!rt.is_infinite(c->vertex(k))) row_changes[c->vertex(k)->info().id] = 1;
      return true;
    });
    Buffer<int32_t> ids;
    for (int32_t i = 0; i < n; ++i)
      if (row_changes[i]) ids.push_back(i);
    update_rows(tr, ids, pt);
  } else {
    std::vector<std::pair<SequentialRt::Cell_handle, int>> bad;
    if (!find_irregular_facets(tr, threads, 0, bad) || !bad.empty()) return false;
    Buffer<int32_t> alive(pt.morton_order.begin(), pt.morton_order.end());  // every site is a vertex
    std::fill(pt.adj_offset.begin(), pt.adj_offset.end(), 0);
    pt.adj_index.clear();
    adjacency_from_cells(tr, alive, threads, pt);
  }
  st.sites = sites;
  st.reusable = true;
  st.strict = true;
  return true;
}

bool same_sites(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec3)) == 0);
}

}  // namespace

const PowerTriangulation& build_power_triangulation(const std::vector<Vec3>& sites,
                                                    const std::vector<double>& weights, int threads,
                                                    PowerTriangulationCache& cache,
                                                    const std::function<void()>& between_batches) {
  if (!cache.state) cache.state = std::make_unique<State>();
  State& st = *cache.state;
  TraceTimer timer;
  bool repaired = false;
  if (same_sites(st.sites, sites) && certify_or_repair(st, weights, threads, between_batches, repaired)) {
    ++cache.reuses;
    if (repaired) ++cache.repairs;
    timer.lap(repaired ? "rpd: triangulation repaired by flips (certified regular)"
                       : "rpd: triangulation reused (certified regular)");
  } else if (move_changed_sites(st, sites, weights, threads)) {
    ++cache.moves;
    timer.lap("rpd: triangulation with a few sites moved (certified regular)");
  } else {
    ++cache.builds;
    if (build(sites, weights, threads, between_batches, st)) ++cache.parallel_builds;
  }
  return st.pt;
}

Buffer<std::pair<uint64_t, int32_t>> set_morton_order(const std::vector<Vec3>& sites, PowerTriangulation& pt,
                                                      Vec3& lo, Vec3& hi) {
  const int32_t n = static_cast<int32_t>(sites.size());
  lo = sites[0];
  hi = sites[0];
  for (const Vec3& s : sites)
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::min(lo[d], s[d]);
      hi[d] = std::max(hi[d], s[d]);
    }
  const double extent = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
  pt.key_lo = lo;
  pt.key_inv_extent = extent > 0 ? 1.0 / extent : 0.0;
  Buffer<std::pair<uint64_t, int32_t>> keyed(n);
  for (int32_t i = 0; i < n; ++i) keyed[i] = {morton_code(sites[i], lo, pt.key_inv_extent), i};
  std::sort(keyed.begin(), keyed.end());
  pt.morton_order.resize(n);
  pt.morton_key.resize(n);
  for (int32_t k = 0; k < n; ++k) {
    pt.morton_key[k] = keyed[k].first;
    pt.morton_order[k] = keyed[k].second;
  }
  return keyed;
}

}  // namespace capscatter
