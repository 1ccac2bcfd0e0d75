// density_source.h — what --density SPEC (and --lfs-strength S) of every subcommand means:
//   PROP       the mesh PLY's per-vertex property PROP (a painted density)
//   lfs        the adaptive density from the local feature size, (lfs_min / lfs)^(2 S)
//              (capscatter_density_lfs; S = --lfs-strength in [0, 2], default 1 = 1 / lfs^2)
//   PROP*lfs   their product per vertex (lfs*PROP is the same)
// The word lfs always means the adaptive density, never a PLY property of that name.
#pragma once

#include <string>

#include "mesh_io.h"

namespace capscatter_cli {

struct DensitySource {
  std::string property;        // "" = none
  bool lfs = false;            // multiply by the adaptive density
  double lfs_strength = 1.0;   // its exponent S (checked by the library)
  bool strength_given = false; // --lfs-strength was on the command line
};

// Parse SPEC into `source` (property, lfs); throws UsageError for an empty factor, a repeated
// lfs or more than one property.
void parse_density_spec(const std::string& spec, DensitySource& source);
// Parse S of --lfs-strength (a finite number; its domain is checked by the library).
void parse_lfs_strength(const std::string& text, DensitySource& source);

// read_mesh with the density of `source`: the property's values, times the adaptive density
// when lfs is asked for. Throws UsageError when --lfs-strength was given without lfs.
MeshArrays read_mesh_with_density(const std::string& path, const DensitySource& source);

}  // namespace capscatter_cli
