// capi_inputs.h — the C ABI's arrays and option structs read into the library's types, one
// definition for every exported function that takes them.
#pragma once

#include <cstdint>
#include <vector>

#include "base/vec3.h"
#include "capscatter.h"
#include "diagram/restricted_power_diagram.h"
#include "geometry/surface_mesh.h"

namespace capscatter {

// n points from xyz triples [3 n].
std::vector<Vec3> read_points(const double* xyz, int64_t n);

// The sites [3 n] and weights [n] (NULL: all 0, `w` empty) of a diagram or metrics call on
// `mesh`. INVALID_ARGUMENT unless n >= 1, sites is given and they are in the mesh's range
// (check_sites, geometry/surface_mesh.h).
void read_sites(const SurfaceMesh& mesh, const double* sites, const double* weights, int32_t n,
                std::vector<Vec3>& x, std::vector<double>& w);

// The restricted power diagram of a caller's sites (read_sites: the same checks) on `mesh`
// with the options `ro`; x: the sites read.
RpdResult evaluate_sites(const SurfaceMesh& mesh, const double* sites, const double* weights, int32_t n,
                         const RpdOptions& ro, std::vector<Vec3>& x);

// Every number handed out is finite (the input ranges guarantee it; this keeps the promise):
// INTERNAL naming `what` and the index otherwise.
void require_finite_output(const double* v, int64_t count, const char* what);

// The diagram options of a caller's struct (NULL: the defaults). INVALID_ARGUMENT for a bad
// struct_size or threads < 0.
RpdOptions read_rpd_options(const capscatter_rpd_options* given);

}  // namespace capscatter
