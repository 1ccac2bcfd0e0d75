// nearest_neighbours.cpp — see nearest_neighbours.h.
#include "geometry/nearest_neighbours.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "base/parallel.h"

namespace capscatter {

namespace {

struct Grid {
  Vec3 lo;
  double h = 1;
  int64_t dims[3] = {1, 1, 1};
  std::vector<int64_t> offset;  // [cells + 1] counting-sort offsets
  std::vector<int32_t> items;   // point indices, by cell, ascending within a cell

  int64_t coord(double v, int axis) const {
    const double base = axis == 0 ? lo.x : (axis == 1 ? lo.y : lo.z);
    int64_t c = static_cast<int64_t>(std::floor((v - base) / h));
    return std::min<int64_t>(std::max<int64_t>(c, 0), dims[axis] - 1);
  }
  int64_t cell(int64_t i, int64_t j, int64_t k) const { return (i * dims[1] + j) * dims[2] + k; }
};

// Number of cells for spacing h given the extents (as a double: it may be huge for tiny h).
double cell_count(const double ext[3], double h) {
  double c = 1;
  for (int a = 0; a < 3; ++a) c *= std::floor(ext[a] / h) + 1;
  return c;
}

}  // namespace

std::vector<double> nearest_neighbour_distances(const std::vector<Vec3>& points, int threads) {
  const int64_t n = static_cast<int64_t>(points.size());
  std::vector<double> out(n, std::numeric_limits<double>::infinity());
  if (n < 2) return out;

  Grid g;
  Vec3 hi = points[0];
  g.lo = points[0];
  for (const Vec3& p : points)
    for (int a = 0; a < 3; ++a) {
      g.lo[a] = std::min(g.lo[a], p[a]);
      hi[a] = std::max(hi[a], p[a]);
    }
  const double ext[3] = {hi.x - g.lo.x, hi.y - g.lo.y, hi.z - g.lo.z};
  const double emax = std::max({ext[0], ext[1], ext[2]});
  if (!(emax > 0)) {  // all points coincide
    std::fill(out.begin(), out.end(), 0.0);
    return out;
  }
  // Smallest h (bisection in log scale) with at most 2n cells: cells of a surface sample then
  // hold O(1) points each.
  const double budget = 2.0 * static_cast<double>(n) + 8.0;
  double h_lo = emax * 1e-9, h_hi = emax * 2.0;
  for (int it = 0; it < 80; ++it) {
    const double mid = std::sqrt(h_lo * h_hi);
    if (cell_count(ext, mid) <= budget) h_hi = mid;
    else h_lo = mid;
  }
  g.h = h_hi;
  for (int a = 0; a < 3; ++a) g.dims[a] = static_cast<int64_t>(std::floor(ext[a] / g.h)) + 1;
  const int64_t cells = g.dims[0] * g.dims[1] * g.dims[2];

  std::vector<int64_t> cell_of(n);
  g.offset.assign(cells + 1, 0);
  for (int64_t i = 0; i < n; ++i) {
    const Vec3& p = points[i];
    cell_of[i] = g.cell(g.coord(p.x, 0), g.coord(p.y, 1), g.coord(p.z, 2));
    ++g.offset[cell_of[i] + 1];
  }
  for (int64_t c = 0; c < cells; ++c) g.offset[c + 1] += g.offset[c];
  g.items.resize(n);
  {
    std::vector<int64_t> fill(g.offset.begin(), g.offset.end() - 1);
    for (int64_t i = 0; i < n; ++i) g.items[fill[cell_of[i]]++] = static_cast<int32_t>(i);
  }

  const int64_t max_r = std::max({g.dims[0], g.dims[1], g.dims[2]});
  parallel_chunks(n, 1024, threads, [&](int64_t, int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      const Vec3& p = points[i];
      const int64_t c[3] = {g.coord(p.x, 0), g.coord(p.y, 1), g.coord(p.z, 2)};
      double best2 = std::numeric_limits<double>::infinity();
      for (int64_t r = 0; r <= max_r; ++r) {
        for (int64_t a = std::max<int64_t>(c[0] - r, 0); a <= std::min(c[0] + r, g.dims[0] - 1); ++a)
          for (int64_t b = std::max<int64_t>(c[1] - r, 0); b <= std::min(c[1] + r, g.dims[1] - 1); ++b) {
            const bool face_ab = std::llabs(a - c[0]) == r || std::llabs(b - c[1]) == r;
            for (int64_t z = std::max<int64_t>(c[2] - r, 0); z <= std::min(c[2] + r, g.dims[2] - 1); ++z) {
              if (!face_ab && std::llabs(z - c[2]) != r) continue;  // inside the shell: done before
              const int64_t cell = g.cell(a, b, z);
              for (int64_t s = g.offset[cell]; s < g.offset[cell + 1]; ++s) {
                const int32_t j = g.items[s];
                if (j == i) continue;
                const Vec3& q = points[j];
                const double dx = p.x - q.x, dy = p.y - q.y, dz = p.z - q.z;
                best2 = std::min(best2, dx * dx + dy * dy + dz * dz);
              }
            }
          }
        if (best2 < std::numeric_limits<double>::infinity()) {
          const double rh = static_cast<double>(r) * g.h;
          if (best2 <= rh * rh) break;
        }
      }
      out[i] = std::sqrt(best2);
    }
  });
  return out;
}

}  // namespace capscatter
