// density_source.cpp — --density SPEC: a PLY property, the adaptive density, or their product.
#include "density_source.h"

#include <cmath>
#include <vector>

#include "capscatter.h"
#include "cli_util.h"

namespace capscatter_cli {

void parse_density_spec(const std::string& spec, DensitySource& source) {
  source.property.clear();
  source.lfs = false;
  size_t start = 0;
  while (start <= spec.size()) {
    size_t star = spec.find('*', start);
    if (star == std::string::npos) star = spec.size();
    const std::string factor = spec.substr(start, star - start);
    if (factor.empty()) throw UsageError("--density expects PROP, lfs or PROP*lfs, got '" + spec + "'");
    if (factor == "lfs") {
      if (source.lfs) throw UsageError("--density names lfs twice in '" + spec + "'");
      source.lfs = true;
    } else {
      if (!source.property.empty())
        throw UsageError("--density takes at most one vertex property, got '" + spec + "'");
      source.property = factor;
    }
    start = star + 1;
  }
}

void parse_lfs_strength(const std::string& text, DensitySource& source) {
  source.lfs_strength = parse_double("--lfs-strength", text);
  if (!std::isfinite(source.lfs_strength)) throw UsageError("--lfs-strength must be a finite number");
  source.strength_given = true;
}

MeshArrays read_mesh_with_density(const std::string& path, const DensitySource& source) {
  if (source.strength_given && !source.lfs)
    throw UsageError("--lfs-strength applies only to --density lfs (or PROP*lfs)");
  MeshArrays arrays = read_mesh(path, source.property);
  if (!source.lfs) return arrays;
  std::vector<double> rho(arrays.vertices.size() / 3);
  {
    MeshHandle mesh(arrays, path);  // lfs depends on the geometry alone, not on the property
    check_status(capscatter_density_lfs(mesh.mesh, source.lfs_strength, nullptr, rho.data()));
  }
  if (arrays.density.empty()) {
    arrays.density = rho;
  } else {
    for (size_t v = 0; v < rho.size(); ++v) arrays.density[v] *= rho[v];
  }
  return arrays;
}

}  // namespace capscatter_cli
