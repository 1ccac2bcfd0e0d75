// feature_source.h — the feature curves of `capscatter sample` (paper section 5):
//   --feature-angle DEG   the mesh edges whose two triangles' normals differ by more than DEG
//                         degrees, in [0, 180] (capscatter_feature_edges)
//   --feature-edges FILE  a text file of mesh edges, one "A B" vertex index pair per line
//                         (0-based, vertices in the mesh file's order; '#' starts a comment)
//   --feature-boundary    the open-boundary edges too
// Any combination; their union is handed to the sampler (capscatter_sampler_options).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "capscatter.h"

namespace capscatter_cli {

struct FeatureSource {
  double angle = -1;       // < 0: not given
  std::string edges_path;  // "" = none
  bool boundary = false;
  bool any() const { return angle >= 0 || !edges_path.empty() || boundary; }
};

// Vertex index pairs [2 m] of the source's edges on `mesh` (the file's pairs first, in file
// order, then the detected ones). Throws std::runtime_error naming the file and line for a
// malformed line; the pairs themselves are checked by the library.
std::vector<int32_t> feature_edge_pairs(const FeatureSource& source, const capscatter_mesh* mesh);

}  // namespace capscatter_cli
