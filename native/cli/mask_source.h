// mask_source.h — what the mask and exclusion flags of `capscatter sample` mean:
//   --slope LO:HI[:F]      SLOPE mask (degrees between a face's normal and +Z; F falloff)
//   --altitude LO:HI[:F]   ALTITUDE mask (z of the mesh file's coordinates)
//   --avoid ZONE:D[:F]     AVOID mask: distance to the mesh file ZONE (0 within D, 1 from D + F)
//   --attract ZONE:D[:F]   ATTRACT mask: 1 - AVOID
//   --exclude ZONE:R[:H]   exclusion: no sample and no cell mass within R of ZONE, exact
//                          (H: the tolerance, default a tenth of the mean spacing)
// The masks multiply the density of --density (capscatter_mask_evaluate, whose domains and
// meanings they are); the product per triangle corner becomes a per-vertex density by
// capscatter_split_corners, and the exclusion refines that mesh (capscatter_exclusion_refine).
// F defaults to 0; numbers are checked by the library.
#pragma once

#include <string>
#include <vector>

#include "capscatter.h"

#include "cli_flags.h"
#include "mesh_io.h"

namespace capscatter_cli {

struct MaskSource {
  std::vector<capscatter_mask> masks;     // in the order of the flags' table
  std::vector<std::string> zones;         // per mask: the ZONE file ("" for slope, altitude)
  std::string exclude_zone;               // "" = no exclusion
  double exclude_distance = 0;
  double exclude_tolerance = 0;           // 0 = automatic
  bool any() const { return !masks.empty() || !exclude_zone.empty(); }
  std::vector<std::string> zone_paths() const;  // every ZONE file, for the overwrite check
};

// The five flags, storing into `out`.
std::vector<Flag> mask_flags(MaskSource& out);

// The sampled mesh: `arrays` itself when no mask or exclusion is given, else the derived
// mesh, whose triangle f lies in input triangle parent[f] with corner barycentrics
// corner_uv[6 f ..] (empty parent: the input's triangles themselves).
struct MaskedMesh {
  MeshArrays arrays;
  std::vector<int32_t> parent;
  std::vector<double> corner_uv;
};

// Apply the masks and the exclusion to the mesh read from `path` (n: the sample count, for
// the automatic tolerance). Throws std::runtime_error with the library's message.
MaskedMesh apply_masks(const MeshArrays& arrays, const std::string& path, const MaskSource& masks,
                       int64_t n, int threads);

// Map (face, u, v) on the sampled mesh back to the input mesh's triangles, in place.
void map_to_input(const MaskedMesh& mesh, std::vector<int32_t>& face, std::vector<double>& uv);

}  // namespace capscatter_cli
