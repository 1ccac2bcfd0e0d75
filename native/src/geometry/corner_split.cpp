// corner_split.cpp — vertex copies per distinct corner value.
#include "geometry/corner_split.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "base/error.h"

namespace capscatter {

DerivedMesh split_corners(const std::vector<Vec3>& vertices,
                          const std::vector<std::array<int32_t, 3>>& faces,
                          const std::vector<std::array<double, 3>>& corner_values) {
  const size_t nv = vertices.size(), nt = faces.size();
  if (corner_values.size() != nt)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "one value per triangle corner is needed");
  DerivedMesh m;
  m.vertices = vertices;
  m.density.assign(nv, 0.0);
  std::vector<char> seen(nv, 0);
  std::vector<std::pair<int32_t, double>> extra;  // (vertex, value) of differing corners
  for (size_t f = 0; f < nt; ++f)
    for (int k = 0; k < 3; ++k) {
      const int32_t v = faces[f][k];
      const double value = corner_values[f][k];
      if (v < 0 || size_t(v) >= nv)
        fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
             "triangle " + std::to_string(f) + " uses vertex " + std::to_string(v) + ", out of range");
      if (!std::isfinite(value))
        fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
             "corner " + std::to_string(k) + " of triangle " + std::to_string(f) + " is not finite");
      if (!seen[v]) {
        seen[v] = 1;
        m.density[v] = value;
      } else if (value != m.density[v]) {
        extra.emplace_back(v, value);
      }
    }
  std::sort(extra.begin(), extra.end());
  extra.erase(std::unique(extra.begin(), extra.end()), extra.end());
  if (nv + extra.size() > size_t(INT32_MAX))
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "splitting the corners needs too many vertices");
  for (const auto& [v, value] : extra) {
    m.vertices.push_back(vertices[v]);
    m.density.push_back(value);
  }
  m.faces = faces;
  for (size_t f = 0; f < nt; ++f)
    for (int k = 0; k < 3; ++k) {
      const int32_t v = faces[f][k];
      const double value = corner_values[f][k];
      if (value == m.density[v]) continue;
      const auto it = std::lower_bound(extra.begin(), extra.end(), std::make_pair(v, value));
      m.faces[f][k] = int32_t(nv + size_t(it - extra.begin()));
    }
  m.parent.resize(nt);
  m.parent_uv.assign(nt, {{{0, 0}, {1, 0}, {0, 1}}});
  for (size_t f = 0; f < nt; ++f) m.parent[f] = int32_t(f);
  return m;
}

std::array<double, 2> parent_barycentric(const DerivedMesh& mesh, int32_t f, double u, double v) {
  const auto& c = mesh.parent_uv[f];
  const double w = 1 - u - v;
  return {w * c[0][0] + u * c[1][0] + v * c[2][0], w * c[0][1] + u * c[1][1] + v * c[2][1]};
}

}  // namespace capscatter
