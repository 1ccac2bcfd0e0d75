// capi_handles.h — what the opaque C handles hold (shared by the capi*.cpp files).
#pragma once

#include "capscatter.h"
#include "geometry/surface_mesh.h"

struct capscatter_mesh {
  capscatter::SurfaceMesh mesh;
};

namespace capscatter {

// The mesh behind a handle, or an INVALID_ARGUMENT error for NULL.
inline const SurfaceMesh& mesh_of(const capscatter_mesh* handle) {
  if (!handle) fail(CAPSCATTER_ERROR_INVALID_ARGUMENT, "mesh handle is NULL");
  return handle->mesh;
}

}  // namespace capscatter
