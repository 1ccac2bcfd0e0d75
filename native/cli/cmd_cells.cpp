// cmd_cells.cpp — `capscatter cells`: restricted power cells of given weighted sites.
#include <cstdio>
#include <string>
#include <vector>

#include "cli_flags.h"
#include "cli_util.h"
#include "commands.h"
#include "density_source.h"
#include "output_paths.h"
#include "ply_io.h"

namespace capscatter_cli {

namespace {

const char* kUsage =
    "usage: capscatter cells MESH SITES.ply -o CELLS.ply [--density SPEC] [--lfs-strength S]\n"
    "                       [--threads T]\n"
    "\n"
    "Restricted power diagram of weighted sites on a triangle mesh, by exact clipping.\n"
    "\n"
    "  MESH            .off .obj .ply .stl (polygons are fan-triangulated)\n"
    "  SITES.ply       vertex element with x y z and optional weight (power distance\n"
    "                  |p - x|^2 - weight); sites need not lie on the surface\n"
    "\n";

}  // namespace

int cmd_cells(int argc, char** argv) {
  return run_command("cells", [&]() -> int {
    std::string output;
    DensitySource density;
    int threads = 0;
    const std::vector<Flag> flags = {
        text_flag({"-o", "--output"}, "CELLS.ply",
                  "output: vertex element x y z weight mass cx cy cz valence\n"
                  "(mass = integral of density over the cell, (cx,cy,cz) = its\n"
                  "density-weighted barycenter, valence = number of neighbouring cells;\n"
                  "an empty cell has mass 0 and its site as barycenter)",
                  output),
        density_flag(density), lfs_strength_flag(density), threads_flag(threads)};
    std::vector<std::string> positional;
    if (!parse_command_line(argc, argv, flags, positional)) {
      std::fputs((kUsage + options_help(flags)).c_str(), stdout);
      return 0;
    }
    if (positional.size() != 2) throw UsageError("expected MESH and SITES.ply (try --help)");
    if (output.empty()) throw UsageError("missing -o CELLS.ply");
    refuse_overwriting({{"mesh", positional[0]}, {"sites", positional[1]}}, {{"-o", output}});

    const MeshArrays arrays = read_mesh_with_density(positional[0], density);
    const PointTable sites = read_ply_points(positional[1], "sites");
    const std::string label = "sites '" + positional[1] + "'";
    for (const char* c : {"x", "y", "z"})
      if (!sites.has(c)) throw std::runtime_error(label + " lack property " + c);
    const int64_t n = sites.count;
    if (n < 1) throw std::runtime_error(label + " hold no points");
    if (n > INT32_MAX) throw std::runtime_error(label + ": too many sites");
    std::vector<double> xyz(3 * n), weight(n, 0.0);
    for (int64_t i = 0; i < n; ++i) {
      xyz[3 * i] = sites.at("x")[i];
      xyz[3 * i + 1] = sites.at("y")[i];
      xyz[3 * i + 2] = sites.at("z")[i];
      if (sites.has("weight")) weight[i] = sites.at("weight")[i];
    }

    MeshHandle mesh(arrays, positional[0]);
    capscatter_rpd_options opt;
    capscatter_rpd_options_defaults(&opt);
    opt.threads = threads;
    std::vector<double> mass(n), centroid(3 * n);
    std::vector<int32_t> valence(n);
    check_status(capscatter_rpd_evaluate(mesh.mesh, xyz.data(), weight.data(), static_cast<int32_t>(n), &opt,
                                         mass.data(), centroid.data(), valence.data(), nullptr),
                 label);

    std::vector<PlyColumn> cols = {{"x", "double", {}},      {"y", "double", {}},
                                   {"z", "double", {}},      {"weight", "double", weight},
                                   {"mass", "double", mass}, {"cx", "double", {}},
                                   {"cy", "double", {}},     {"cz", "double", {}},
                                   {"valence", "int", {}}};
    for (int k = 0; k < 3; ++k) {
      cols[k].values.resize(n);
      cols[5 + k].values.resize(n);
      for (int64_t i = 0; i < n; ++i) {
        cols[k].values[i] = xyz[3 * i + k];
        cols[5 + k].values[i] = centroid[3 * i + k];
      }
    }
    cols[8].values.assign(valence.begin(), valence.end());
    write_ply_points(output, cols);
    return 0;
  });
}

}  // namespace capscatter_cli
