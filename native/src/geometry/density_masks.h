// density_masks.h — procedural density masks: factors in [0, 1] that multiply a density.
//
//   SLOPE     per face: the angle (degrees, [0, 180]) between the face's normal (by its
//             winding) and +Z, 1 in [lo, hi], linear to 0 over `falloff` degrees outside
//             (0 = a hard cut); constant over each face, so the cut follows the faces exactly.
//   ALTITUDE  per vertex: z + z_offset (the caller's frame may be shifted from the world's),
//             1 in [lo, hi], linear to 0 over `falloff` outside; linear over each triangle.
//   AVOID     per vertex: the distance d to a zone, 0 for d < lo, rising linearly to 1 at
//             lo + falloff (falloff 0: a step at lo).
//   ATTRACT   1 - AVOID.
// Values come per triangle corner (3 per face), so per-face masks need no vertex topology;
// split_corners (corner_split.h) turns corner values into a per-vertex density.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "geometry/distance_field.h"
#include "geometry/surface_mesh.h"

namespace capscatter {

enum MaskKind : int32_t { kMaskSlope = 0, kMaskAltitude = 1, kMaskAvoid = 2, kMaskAttract = 3 };

struct DensityMask {
  int32_t kind = kMaskSlope;
  double lo = 0, hi = 0;  // SLOPE, ALTITUDE: the kept range; AVOID/ATTRACT: lo = distance
  double falloff = 0;
  double z_offset = 0;    // ALTITUDE only
};

// Domains, shared by the C ABI and the CLI: SLOPE lo, hi, falloff in [0, 180]; ALTITUDE lo,
// hi, z_offset within +-1e12, falloff in [0, 1e12]; AVOID/ATTRACT lo, falloff in [0, 1e12];
// lo <= hi for SLOPE and ALTITUDE. Throws Error(INVALID_ARGUMENT) naming the value.
void check_mask(const DensityMask& mask);

// 1 in [lo, hi], linear to 0 over falloff outside (falloff 0: 0 outside).
double band_mask(double x, double lo, double hi, double falloff);

// The mask's value at every triangle corner ([nt][3]). `zone` is required for AVOID/ATTRACT
// (Error(INVALID_ARGUMENT) otherwise) and ignored for the others. threads: 0 = all cores.
std::vector<std::array<double, 3>> mask_corner_values(const SurfaceMesh& mesh,
                                                      const DensityMask& mask,
                                                      const DistanceField* zone, int threads);

}  // namespace capscatter
