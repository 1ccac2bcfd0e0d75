// cgal_insertion.cpp — CGAL's Regular_triangulation_3 range insertion alone, on the same points:
// sequential (Sequential_tag data structure), parallel (Parallel_tag, lock grid), and
// sequential into the Parallel_tag data structure (what the library did for every size before
// it kept one data structure per mode): the floor under any RPD evaluation that takes its
// neighbours from CGAL (issue 2). Built and run by bench/cgal_insertion.sh.
//   usage: cgal_insertion POINTS.bin REPEATS   (POINTS.bin: n*3 float64, weights 0)
// Prints one JSON object: median milliseconds of each variant over REPEATS (after a warm-up).
#include <tbb/scalable_allocator.h>
#define CGAL_ALLOCATOR(T) tbb::scalable_allocator<T>  // as the library does (native/src/base/buffer.h)
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Regular_triangulation_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <vector>

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
template <class Tag>
struct RT {
  using Vb0 = CGAL::Regular_triangulation_vertex_base_3<K>;
  using Vb = CGAL::Triangulation_vertex_base_with_info_3<int, K, Vb0>;
  using Cb = CGAL::Regular_triangulation_cell_base_3<K, CGAL::Triangulation_cell_base_3<K>,
                                                     CGAL::Discard_hidden_points>;
  using Tds = CGAL::Triangulation_data_structure_3<Vb, Cb, Tag>;
  using T = CGAL::Regular_triangulation_3<K, Tds>;
};

static double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
static double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: cgal_insertion POINTS.bin REPEATS\n");
    return 2;
  }
  std::ifstream f(argv[1], std::ios::binary | std::ios::ate);
  if (!f) return 2;
  std::vector<double> xyz(static_cast<size_t>(f.tellg()) / 8);
  f.seekg(0);
  f.read(reinterpret_cast<char*>(xyz.data()), xyz.size() * 8);
  const int n = static_cast<int>(xyz.size() / 3), repeats = std::atoi(argv[2]);
  std::vector<double> seq, par, pseq;
  for (int r = 0; r <= repeats; ++r) {
    {
      std::vector<std::pair<K::Weighted_point_3, int>> in(n);
      for (int i = 0; i < n; ++i)
        in[i] = {K::Weighted_point_3(K::Point_3(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]), 0.0), i};
      const double t = now();
      typename RT<CGAL::Sequential_tag>::T rt(in.begin(), in.end());
      if (r) seq.push_back((now() - t) * 1e3);
    }
    {
      std::vector<K::Weighted_point_3> in(n);
      for (int i = 0; i < n; ++i) in[i] = K::Weighted_point_3(K::Point_3(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]), 0.0);
      const double t = now();
      using Par = typename RT<CGAL::Parallel_tag>::T;
      typename Par::Lock_data_structure lock(CGAL::bbox_3(in.begin(), in.end()), 50);
      Par rt(in.begin(), in.end(), &lock);
      if (r) par.push_back((now() - t) * 1e3);
    }
    {
      std::vector<std::pair<K::Weighted_point_3, int>> in(n);
      for (int i = 0; i < n; ++i) in[i] = {K::Weighted_point_3(K::Point_3(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]), 0.0), i};
      const double t = now();
      typename RT<CGAL::Parallel_tag>::T rt(in.begin(), in.end());
      if (r) pseq.push_back((now() - t) * 1e3);
    }
  }
  std::printf("{\"n\": %d, \"sequential_ms\": %.2f, \"parallel_tag_ms\": %.2f, \"parallel_tag_structure_sequential_ms\": %.2f}\n", n, median(seq), median(par), median(pseq));
  return 0;
}
