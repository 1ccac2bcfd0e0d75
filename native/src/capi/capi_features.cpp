// capi_features.cpp — C ABI of the feature edge detection (capscatter_feature_edges).
#include <string>
#include <vector>

#include "capi/capi_guard.h"
#include "capi/capi_handles.h"
#include "capscatter.h"
#include "geometry/feature_graph.h"

using namespace capscatter;

extern "C" {

int capscatter_feature_edges(const capscatter_mesh* mesh, double angle_degrees, int32_t boundary,
                             int64_t* n_edges, int32_t* edges) {
  return guarded([&] {
    const SurfaceMesh& m = mesh_of(mesh);
    if (!n_edges) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "n_edges is NULL");
    const std::vector<MeshEdge> found = detect_feature_edges(m, angle_degrees, boundary != 0);
    const int64_t count = (int64_t)found.size();
    if (edges && *n_edges < count)
      fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "edges holds " + std::to_string(*n_edges) + " pairs but " +
                                                  std::to_string(count) + " are found (call with edges NULL first)");
    if (edges)
      for (int64_t k = 0; k < count; ++k) {
        edges[2 * k] = found[k][0];
        edges[2 * k + 1] = found[k][1];
      }
    *n_edges = count;
  });
}

}  // extern "C"
