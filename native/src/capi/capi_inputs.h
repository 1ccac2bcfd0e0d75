// capi_inputs.h — the C ABI's arrays and option structs read into the library's types, one
// definition for every exported function that takes them.
#pragma once

#include <cstdint>
#include <vector>

#include "base/vec3.h"
#include "capscatter.h"
#include "diagram/restricted_power_diagram.h"

namespace capscatter {

// n points from xyz triples [3 n].
std::vector<Vec3> read_points(const double* xyz, int64_t n);

// The sites [3 n] and weights [n] (NULL: all 0, `w` empty) of a diagram or metrics call.
// INVALID_ARGUMENT unless n >= 1 and sites is given.
void read_sites(const double* sites, const double* weights, int32_t n, std::vector<Vec3>& x,
                std::vector<double>& w);

// The diagram options of a caller's struct (NULL: the defaults). INVALID_ARGUMENT for a bad
// struct_size or threads < 0.
RpdOptions read_rpd_options(const capscatter_rpd_options* given);

}  // namespace capscatter
