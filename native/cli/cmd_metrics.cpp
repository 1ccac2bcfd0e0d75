// cmd_metrics.cpp — `capscatter metrics`: quality metrics of a point set on a mesh, through the
// C ABI only (capscatter_metrics_evaluate; capscatter_rpd_evaluate for the per-sample --cells).
#include <cctype>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <string>
#include <vector>

#include "cli_flags.h"
#include "cli_util.h"
#include "commands.h"
#include "density_source.h"
#include "output_paths.h"
#include "ply_io.h"
#include "xyz_io.h"

namespace capscatter_cli {

namespace {

const char* kUsage =
    "usage: capscatter metrics MESH SAMPLES [--json] [--density SPEC] [--lfs-strength S]\n"
    "                          [--threads T] [--cells CELLS.ply]\n"
    "\n"
    "Quality metrics of a point set on a mesh: capacity error of the restricted power cells,\n"
    "empty cells, valence histogram of the restricted regular triangulation, and nearest-\n"
    "neighbour distances normalized by the hexagonal packing spacing sqrt(2A/(sqrt(3) n)).\n"
    "\n"
    "  MESH             .off .obj .ply .stl\n"
    "  SAMPLES          a PLY with x y z and optional weight (power weight) and capacity\n"
    "                   (target mass of the cell), e.g. the output of 'capscatter sample';\n"
    "                   or plain text with one 'x y z' per line (any other extension, e.g.\n"
    "                   .xyz): weights 0 (Voronoi cells) and equal targets\n"
    "\n";

bool ends_with(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  std::string tail = s.substr(s.size() - suffix.size());
  for (char& c : tail) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return tail == suffix;
}

struct Samples {
  std::vector<double> xyz, weight, target;  // weight/target empty when absent
  int64_t count() const { return static_cast<int64_t>(xyz.size() / 3); }
};

Samples read_samples(const std::string& path) {
  if (!ends_with(path, ".ply")) {
    Samples s;
    s.xyz = read_xyz_points(path, "samples");
    return s;
  }
  const PointTable t = read_ply_points(path, "samples");
  for (const char* c : {"x", "y", "z"})
    if (!t.has(c)) throw std::runtime_error("samples '" + path + "' lack property " + c);
  Samples s;
  s.xyz.resize(3 * t.count);
  for (int64_t i = 0; i < t.count; ++i) {
    s.xyz[3 * i] = t.at("x")[i];
    s.xyz[3 * i + 1] = t.at("y")[i];
    s.xyz[3 * i + 2] = t.at("z")[i];
  }
  if (t.has("weight")) s.weight = t.at("weight");
  if (t.has("capacity")) s.target = t.at("capacity");
  return s;
}

// A JSON number; a non-finite value has no JSON spelling and is an error (the library's ranges
// make it unreachable; this keeps --json valid whatever happens).
std::string num(const char* what, double v) {
  if (!std::isfinite(v)) throw std::runtime_error(std::string("metric ") + what + " is not finite");
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

int cmd_metrics(int argc, char** argv) {
  return run_command("metrics", [&]() -> int {
    std::string cells;
    DensitySource density;
    bool json = false;
    int threads = 0;
    const std::vector<Flag> flags = {
        switch_flag({"--json"}, "print one JSON object instead of a table", json, true), density_flag(density),
        lfs_strength_flag(density), threads_flag(threads),
        text_flag({"--cells"}, "OUT.ply", "also write per sample: x y z weight target mass rel_error valence", cells)};
    std::vector<std::string> positional;
    if (!parse_command_line(argc, argv, flags, positional)) {
      std::fputs((kUsage + options_help(flags)).c_str(), stdout);
      return 0;
    }
    if (positional.size() != 2) throw UsageError("expected MESH and SAMPLES (try --help)");
    refuse_overwriting({{"mesh", positional[0]}, {"samples", positional[1]}}, {{"--cells", cells}});

    const MeshArrays arrays = read_mesh_with_density(positional[0], density);
    const Samples s = read_samples(positional[1]);
    const int64_t n = s.count();
    if (n < 1) throw std::runtime_error("samples '" + positional[1] + "' hold no points");
    if (n > INT32_MAX) throw std::runtime_error("too many samples");

    MeshHandle mesh(arrays, positional[0]);
    capscatter_rpd_options opt;
    capscatter_rpd_options_defaults(&opt);
    opt.threads = threads;
    capscatter_metrics m;
    m.struct_size = sizeof(m);
    const double* w = s.weight.empty() ? nullptr : s.weight.data();
    const double* t = s.target.empty() ? nullptr : s.target.data();
    check_status(capscatter_metrics_evaluate(mesh.mesh, s.xyz.data(), w, t, static_cast<int32_t>(n),
                                             &opt, &m),
                 "samples '" + positional[1] + "'");
    double area = 0, total_mass = 0;
    check_status(capscatter_mesh_measure(mesh.mesh, &area, &total_mass));
    int64_t nonempty = 0;
    for (int k = 0; k < 16; ++k) nonempty += m.valence_histogram[k];

    if (!cells.empty()) {
      std::vector<double> mass(n);
      std::vector<int32_t> valence(n);
      check_status(capscatter_rpd_evaluate(mesh.mesh, s.xyz.data(), w, static_cast<int32_t>(n), &opt,
                                           mass.data(), nullptr, valence.data(), nullptr));
      std::vector<PlyColumn> cols = {{"x", "double", {}},       {"y", "double", {}},
                                     {"z", "double", {}},       {"weight", "double", {}},
                                     {"target", "double", {}},  {"mass", "double", mass},
                                     {"rel_error", "double", {}}, {"valence", "int", {}}};
      for (int64_t i = 0; i < n; ++i) {
        for (int k = 0; k < 3; ++k) cols[k].values.push_back(s.xyz[3 * i + k]);
        const double ti = t ? t[i] : total_mass / static_cast<double>(n);
        cols[3].values.push_back(w ? w[i] : 0.0);
        cols[4].values.push_back(ti);
        cols[6].values.push_back((mass[i] - ti) / ti);
        cols[7].values.push_back(mass[i] > 0 ? valence[i] : 0);
      }
      write_ply_points(cells, cols);
    }

    if (json) {
      std::string o = "{";
      o += "\"n\": " + std::to_string(m.n);
      o += ", \"empty_cells\": " + std::to_string(m.empty_cells);
      o += ", \"max_rel_capacity_error\": " + num("max_rel_capacity_error", m.max_rel_capacity_error);
      o += ", \"rms_rel_capacity_error\": " + num("rms_rel_capacity_error", m.rms_rel_capacity_error);
      o += ", \"capacity_variance\": " + num("capacity_variance", m.capacity_variance);
      o += ", \"delta_min\": " + num("delta_min", m.delta_min);
      o += ", \"delta_avg\": " + num("delta_avg", m.delta_avg);
      o += ", \"hex_spacing\": " + num("hex_spacing", std::sqrt(2.0 * area / (std::sqrt(3.0) * static_cast<double>(n))));
      o += ", \"total_area\": " + num("total_area", area);
      o += ", \"total_mass\": " + num("total_mass", total_mass);
      o += ", \"weighted\": " + std::string(w ? "true" : "false");
      o += ", \"targets_given\": " + std::string(t ? "true" : "false");
      std::string pct, cnt;
      for (int k = 0; k < 16; ++k) {
        if (!m.valence_histogram[k]) continue;
        const std::string key = "\"" + std::to_string(k) + "\": ";
        if (!pct.empty()) pct += ", ", cnt += ", ";
        pct += key + num("valence_percent", 100.0 * m.valence_histogram[k] / static_cast<double>(nonempty));
        cnt += key + std::to_string(m.valence_histogram[k]);
      }
      o += ", \"valence_percent\": {" + pct + "}";
      o += ", \"valence_histogram\": {" + cnt + "}";
      o += "}\n";
      std::fputs(o.c_str(), stdout);
    } else {
      std::printf("samples                  %d (%s, %s)\n", m.n, w ? "weighted" : "unweighted",
                  t ? "given targets" : "equal targets");
      std::printf("empty cells              %d\n", m.empty_cells);
      std::printf("max rel capacity error   %.6e\n", m.max_rel_capacity_error);
      std::printf("rms rel capacity error   %.6e\n", m.rms_rel_capacity_error);
      std::printf("capacity variance        %.6e\n", m.capacity_variance);
      std::printf("delta_min                %.6f\n", m.delta_min);
      std::printf("delta_avg                %.6f\n", m.delta_avg);
      std::printf("valence (%% of non-empty)");
      for (int k = 0; k < 16; ++k)
        if (m.valence_histogram[k])
          std::printf("  %s%d: %.2f", k == 15 ? ">=" : "", k,
                      100.0 * m.valence_histogram[k] / static_cast<double>(nonempty));
      std::printf("\n");
    }
    return 0;
  });
}

}  // namespace capscatter_cli
