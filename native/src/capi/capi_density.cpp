// capi_density.cpp — C ABI of the adaptive density (capscatter_density_lfs).
#include <algorithm>
#include <vector>

#include "capi/capi_guard.h"
#include "capi/capi_handles.h"
#include "capscatter.h"
#include "geometry/local_feature_size.h"

using namespace capscatter;

extern "C" {

int capscatter_density_lfs(const capscatter_mesh* mesh, double strength, double* out_lfs,
                           double* out_density) {
  return guarded([&] {
    const SurfaceMesh& m = mesh_of(mesh);
    check_lfs_strength(strength);
    const std::vector<double> lfs = local_feature_size(m);
    const std::vector<double> rho = lfs_density(m, lfs, strength);
    // All or nothing: both results exist before either output is written.
    if (out_lfs) std::copy(lfs.begin(), lfs.end(), out_lfs);
    if (out_density) std::copy(rho.begin(), rho.end(), out_density);
  });
}

}  // extern "C"
