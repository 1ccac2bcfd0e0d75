// cmd_metrics.cpp — `capscatter metrics`: quality metrics of a point set on a mesh, through the
// C ABI only (capscatter_metrics_evaluate; capscatter_rpd_evaluate for the per-sample --cells).
#include <cctype>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli_util.h"
#include "commands.h"
#include "density_source.h"
#include "ply_io.h"

namespace capscatter_cli {

namespace {

const char* kHelp =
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
    "  --json           print one JSON object instead of a table\n"
    "  --density SPEC   per-vertex density: PROP (the mesh PLY's vertex property), lfs (the\n"
    "                   adaptive density from the local feature size) or PROP*lfs, as for\n"
    "                   'capscatter sample'\n"
    "  --lfs-strength S the exponent S of lfs, in [0, 2] (default 1)\n"
    "  --threads T      worker threads, 0 = all cores (results do not depend on it)\n"
    "  --cells OUT.ply  also write per sample: x y z weight target mass rel_error valence\n";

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

Samples read_text_points(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open samples '" + path + "'");
  Samples s;
  std::string line;
  int64_t lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    for (char& c : line)
      if (c == ',' || c == ';' || c == '\t' || c == '\r') c = ' ';
    std::istringstream ls(line);
    std::string tok;
    std::vector<std::string> toks;
    while (ls >> tok) toks.push_back(tok);
    if (toks.empty()) continue;
    if (toks.size() < 3)
      throw std::runtime_error("samples '" + path + "' line " + std::to_string(lineno) +
                               ": expected 'x y z'");
    for (int k = 0; k < 3; ++k) {
      char* end = nullptr;
      const double v = std::strtod(toks[k].c_str(), &end);
      if (*end != '\0' || !std::isfinite(v))
        throw std::runtime_error("samples '" + path + "' line " + std::to_string(lineno) +
                                 ": '" + toks[k] + "' is not a finite number");
      s.xyz.push_back(v);
    }
  }
  return s;
}

Samples read_samples(const std::string& path) {
  if (!ends_with(path, ".ply")) return read_text_points(path);
  const PointTable t = read_ply_points(path);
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

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

int cmd_metrics(int argc, char** argv) {
  return run_command("metrics", [&]() -> int {
    std::vector<std::string> positional;
    std::string cells;
    DensitySource density;
    bool json = false;
    int threads = 0;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "-h" || a == "--help") {
        std::fputs(kHelp, stdout);
        return 0;
      } else if (a == "--json") {
        json = true;
      } else if (a == "--density") {
        parse_density_spec(flag_value(argc, argv, i), density);
      } else if (a == "--lfs-strength") {
        parse_lfs_strength(flag_value(argc, argv, i), density);
      } else if (a == "--cells") {
        cells = flag_value(argc, argv, i);
      } else if (a == "--threads") {
        threads = parse_threads(flag_value(argc, argv, i));
      } else if (a.size() > 1 && a[0] == '-') {
        throw UsageError("unknown option '" + a + "' (try --help)");
      } else {
        positional.push_back(a);
      }
    }
    if (positional.size() != 2) throw UsageError("expected MESH and SAMPLES (try --help)");

    const MeshArrays arrays = read_mesh_with_density(positional[0], density);
    const Samples s = read_samples(positional[1]);
    const int64_t n = s.count();
    if (n < 1) throw std::runtime_error("samples '" + positional[1] + "' hold no points");
    if (n > INT32_MAX) throw std::runtime_error("too many samples");

    MeshHandle mesh(arrays);
    capscatter_rpd_options opt;
    capscatter_rpd_options_defaults(&opt);
    opt.threads = threads;
    capscatter_metrics m;
    m.struct_size = sizeof(m);
    const double* w = s.weight.empty() ? nullptr : s.weight.data();
    const double* t = s.target.empty() ? nullptr : s.target.data();
    check_status(capscatter_metrics_evaluate(mesh.mesh, s.xyz.data(), w, t, static_cast<int32_t>(n),
                                             &opt, &m));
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
      o += ", \"max_rel_capacity_error\": " + num(m.max_rel_capacity_error);
      o += ", \"rms_rel_capacity_error\": " + num(m.rms_rel_capacity_error);
      o += ", \"capacity_variance\": " + num(m.capacity_variance);
      o += ", \"delta_min\": " + num(m.delta_min);
      o += ", \"delta_avg\": " + num(m.delta_avg);
      o += ", \"hex_spacing\": " + num(std::sqrt(2.0 * area / (std::sqrt(3.0) * static_cast<double>(n))));
      o += ", \"total_area\": " + num(area);
      o += ", \"total_mass\": " + num(total_mass);
      o += ", \"weighted\": " + std::string(w ? "true" : "false");
      o += ", \"targets_given\": " + std::string(t ? "true" : "false");
      std::string pct, cnt;
      for (int k = 0; k < 16; ++k) {
        if (!m.valence_histogram[k]) continue;
        const std::string key = "\"" + std::to_string(k) + "\": ";
        if (!pct.empty()) pct += ", ", cnt += ", ";
        pct += key + num(100.0 * m.valence_histogram[k] / static_cast<double>(nonempty));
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
