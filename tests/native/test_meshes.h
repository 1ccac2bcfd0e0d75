// test_meshes.h — small meshes built in code for the native tests (no files needed).
#pragma once

#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <utility>
#include <vector>

#include "geometry/surface_mesh.h"

namespace capscatter_test {

struct Arrays {
  std::vector<double> V;   // [3 nv]
  std::vector<int32_t> F;  // [3 nt]
  int32_t nv() const { return static_cast<int32_t>(V.size() / 3); }
  int32_t nt() const { return static_cast<int32_t>(F.size() / 3); }
};

// Unit square [0,1]^2 at z = 0, split into 2 n^2 triangles.
inline Arrays grid_square(int n, double z = 0.0) {
  Arrays a;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) a.V.insert(a.V.end(), {double(i) / n, double(j) / n, z});
  auto id = [&](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      a.F.insert(a.F.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      a.F.insert(a.F.end(), {id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return a;
}

// Icosphere of radius 1: the icosahedron subdivided `levels` times, projected to the sphere.
inline Arrays icosphere(int levels) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  Arrays a;
  a.V = {-1, t, 0, 1, t, 0, -1, -t, 0, 1, -t, 0, 0, -1, t, 0, 1, t,
         0, -1, -t, 0, 1, -t, t, 0, -1, t, 0, 1, -t, 0, -1, -t, 0, 1};
  a.F = {0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11, 1, 5, 9, 5, 11, 4, 11, 10, 2, 10, 7, 6, 7, 1, 8,
         3, 9, 4, 3, 4, 2, 3, 2, 6, 3, 6, 8, 3, 8, 9, 4, 9, 5, 2, 4, 11, 6, 2, 10, 8, 6, 7, 9, 8, 1};
  auto normalize = [&](int v) {
    double* p = &a.V[3 * v];
    const double r = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    for (int k = 0; k < 3; ++k) p[k] /= r;
  };
  for (int v = 0; v < a.nv(); ++v) normalize(v);
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int u, int v) {
      const auto key = std::minmax(u, v);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      const int m = a.nv();
      for (int k = 0; k < 3; ++k) a.V.push_back(0.5 * (a.V[3 * u + k] + a.V[3 * v + k]));
      normalize(m);
      mid[key] = m;
      return m;
    };
    std::vector<int32_t> F;
    for (int f = 0; f < a.nt(); ++f) {
      const int u = a.F[3 * f], v = a.F[3 * f + 1], w = a.F[3 * f + 2];
      const int uv = midpoint(u, v), vw = midpoint(v, w), wu = midpoint(w, u);
      F.insert(F.end(), {u, uv, wu, v, vw, uv, w, wu, vw, uv, vw, wu});
    }
    a.F = F;
  }
  return a;
}

inline capscatter::SurfaceMesh build(const Arrays& a, const std::vector<double>* density = nullptr) {
  return capscatter::make_surface_mesh(a.V.data(), a.nv(), a.F.data(), a.nt(),
                                       density ? density->data() : nullptr);
}

// n weights uniform in [-amplitude, amplitude] (seeded).
inline std::vector<double> random_weights(size_t n, double amplitude, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-amplitude, amplitude);
  std::vector<double> w(n);
  for (double& wi : w) wi = U(rng);
  return w;
}

// n points uniformly by area on the mesh (seeded).
inline std::vector<capscatter::Vec3> random_surface_points(const capscatter::SurfaceMesh& m, int n,
                                                           uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::vector<double> cdf(m.faces.size());
  double acc = 0;
  for (size_t f = 0; f < m.faces.size(); ++f) cdf[f] = (acc += m.face_area[f]);
  std::vector<capscatter::Vec3> pts;
  for (int i = 0; i < n; ++i) {
    const double r = U(rng) * acc;
    const size_t f = std::min(cdf.size() - 1, size_t(std::lower_bound(cdf.begin(), cdf.end(), r) - cdf.begin()));
    double u = U(rng), v = U(rng);
    if (u + v > 1) u = 1 - u, v = 1 - v;
    const auto& t = m.faces[f];
    pts.push_back((1 - u - v) * m.vertices[t[0]] + u * m.vertices[t[1]] + v * m.vertices[t[2]]);
  }
  return pts;
}

}  // namespace capscatter_test
