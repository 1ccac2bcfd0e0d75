// cmd_sample.cpp — `capscatter sample`: capacity-constrained blue-noise samples on a mesh.
// Goes through the C ABI only (capscatter_sample); writes nothing unless the run succeeds.
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "cli_flags.h"
#include "cli_util.h"
#include "commands.h"
#include "density_source.h"
#include "feature_source.h"
#include "mask_source.h"
#include "output_paths.h"
#include "ply_io.h"

namespace capscatter_cli {

namespace {

const char* kUsage =
    "usage: capscatter sample MESH -n N [--groups THETA:COUNT,...] [--density SPEC]\n"
    "                         [--lfs-strength S] [--feature-angle DEG] [--feature-edges FILE]\n"
    "                         [--feature-boundary] [--seed S]\n"
    "                         [--threads T] [--tolerance E] [--no-randomness] [--init PREV.ply]\n"
    "                         -o OUT.ply [--stats OUT.json]\n"
    "\n"
    "Capacity-constrained blue-noise sampling (Zhang et al. 2016): N samples on the surface whose\n"
    "restricted power cells all hold their target capacity (density-weighted area).\n"
    "\n"
    "  MESH              .off .obj .ply .stl (polygons are fan-triangulated)\n"
    "\n";

const char* kFooter =
    "\n"
    "At most max(65536, 16 x triangles with positive density) samples are accepted.\n";

struct Group {
  double theta;
  int64_t count;
};

std::vector<Group> parse_groups(const std::string& text) {
  std::vector<Group> out;
  size_t start = 0;
  while (start <= text.size()) {
    size_t comma = text.find(',', start);
    if (comma == std::string::npos) comma = text.size();
    const std::string item = text.substr(start, comma - start);
    const size_t colon = item.find(':');
    if (colon == std::string::npos)
      throw UsageError("--groups expects THETA:COUNT items separated by commas, got '" + item + "'");
    const double theta = parse_double("--groups capacity", item.substr(0, colon));
    if (!(std::isfinite(theta) && theta > 0))
      throw UsageError("--groups capacity must be a positive finite number, got '" + item.substr(0, colon) + "'");
    const int64_t count = parse_int("--groups count", item.substr(colon + 1));
    if (count < 1 || count > INT32_MAX)
      throw UsageError("--groups count must be in [1, 2147483647], got '" + item.substr(colon + 1) + "'");
    out.push_back({theta, count});
    start = comma + 1;
  }
  return out;
}

// A previous OUT.ply as a warm start for this mesh: positions, and where present weights,
// (face, u, v) and groups. n: the requested count (-1: the file's); groups: those of --groups,
// or (when empty) rebuilt from the file's group and capacity columns.
struct WarmStart {
  std::vector<double> xyz, weight, uv;
  std::vector<int32_t> group, face;
};

WarmStart read_warm_start(const std::string& init_path, const std::string& mesh_path, int64_t n_triangles,
                          int64_t& n, std::vector<Group>& groups) {
  WarmStart w;
  const PointTable prev = read_ply_points(init_path, "--init");
  const std::string label = "--init '" + init_path + "'";
  for (const char* c : {"x", "y", "z"})
    if (!prev.has(c)) throw std::runtime_error(label + " lacks property " + c);
  if (prev.count < 1) throw std::runtime_error(label + " holds no points");
  if (n >= 0 && prev.count != n)
    throw UsageError("--init holds " + std::to_string(prev.count) + " samples but " + std::to_string(n) +
                     " are requested");
  n = prev.count;
  w.xyz.resize(3 * n);
  for (int64_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) w.xyz[3 * i + k] = prev.at(std::string(1, "xyz"[k]))[i];
  if (prev.has("weight")) w.weight = prev.at("weight");
  if (prev.has("face") && prev.has("u") && prev.has("v")) {
    // Where each sample lies: no closest-point search for the samples that these reproduce;
    // any other (an edited density or shape) is projected. A face beyond this mesh's triangles
    // means the layout is another mesh's.
    w.face.resize(n);
    w.uv.resize(2 * n);
    for (int64_t i = 0; i < n; ++i) {
      const double f = prev.at("face")[i];
      if (!(f >= 0 && f == std::floor(f)))
        throw std::runtime_error(label + ": sample " + std::to_string(i) + " has an invalid face index");
      if (f >= static_cast<double>(n_triangles))
        throw std::runtime_error(label + ": sample " + std::to_string(i) + " lies on face " +
                                 std::to_string(static_cast<int64_t>(f)) + " but mesh '" + mesh_path + "' has " +
                                 std::to_string(n_triangles) + " triangles: a layout of another mesh (start without --init)");
      w.face[i] = static_cast<int32_t>(f);
      w.uv[2 * i] = prev.at("u")[i];
      w.uv[2 * i + 1] = prev.at("v")[i];
    }
  }
  if (!prev.has("group")) return w;
  w.group.resize(n);
  int32_t kmax = -1;
  for (int64_t i = 0; i < n; ++i) {
    const double g = prev.at("group")[i];
    if (!(g >= 0 && g < 1e6 && g == std::floor(g))) throw std::runtime_error(label + " has an invalid group index");
    w.group[i] = static_cast<int32_t>(g);
    kmax = std::max(kmax, w.group[i]);
  }
  if (!groups.empty()) return w;
  // Reconstruct the groups: counts from the file, relative capacities from `capacity`.
  groups.assign(kmax + 1, Group{0.0, 0});
  for (int64_t i = 0; i < n; ++i) {
    Group& g = groups[w.group[i]];
    ++g.count;
    g.theta += prev.has("capacity") ? prev.at("capacity")[i] : 1.0;
  }
  for (size_t k = 0; k < groups.size(); ++k) {
    if (groups[k].count == 0) throw std::runtime_error(label + " has no sample in group " + std::to_string(k));
    groups[k].theta /= groups[k].count;
    if (!(std::isfinite(groups[k].theta) && groups[k].theta > 0))
      throw std::runtime_error(label + " has a capacity that is not a positive finite number");
  }
  return w;
}

// The columns of OUT.ply (see the -o help) from a sampler result on `sampled`.
std::vector<PlyColumn> sample_columns(const capscatter_result* result, const MaskedMesh& sampled) {
  const int32_t count = capscatter_result_count(result);
  std::vector<double> pos(3 * count), nrm(3 * count), w(count), cap(count), bary(2 * count);
  std::vector<int32_t> grp(count), face(count);
  check_status(capscatter_result_samples(result, pos.data(), nrm.data(), w.data(), cap.data(), nullptr,
                                         grp.data(), face.data(), bary.data()));
  map_to_input(sampled, face, bary);
  std::vector<PlyColumn> cols;
  const char* names[] = {"x", "y", "z", "nx", "ny", "nz"};
  for (int k = 0; k < 6; ++k) {
    PlyColumn c{names[k], "double", std::vector<double>(count)};
    const std::vector<double>& src = k < 3 ? pos : nrm;
    for (int32_t i = 0; i < count; ++i) c.values[i] = src[3 * i + k % 3];
    cols.push_back(std::move(c));
  }
  cols.push_back({"weight", "double", w});
  cols.push_back({"capacity", "double", cap});
  cols.push_back({"group", "int", std::vector<double>(grp.begin(), grp.end())});
  cols.push_back({"face", "int", std::vector<double>(face.begin(), face.end())});
  PlyColumn u{"u", "double", std::vector<double>(count)}, v{"v", "double", std::vector<double>(count)};
  for (int32_t i = 0; i < count; ++i) {
    u.values[i] = bary[2 * i];
    v.values[i] = bary[2 * i + 1];
  }
  cols.push_back(std::move(u));
  cols.push_back(std::move(v));
  return cols;
}

}  // namespace

int cmd_sample(int argc, char** argv) {
  return run_command("sample", [&]() -> int {
    std::string output, stats_path, init_path, groups_text;
    DensitySource density;
    MaskSource masks;
    FeatureSource features;
    int64_t n = -1, seed = 0, max_rounds = -1;
    int threads = 0;
    double tolerance = -1;
    bool randomness = true, reset_weights = false;
    std::vector<Flag> flags = {
        int_flag({"-n"}, "N", "number of samples; optional when --groups or --init gives it", 1, INT32_MAX, n),
        text_flag({"--groups"}, "T:C,...",
                  "capacity groups: C samples of relative capacity T (> 0) each; the counts\n"
                  "must sum to N. Targets are t_i = T_k * c with sum_i t_i = total mass.\n"
                  "Default: one group of capacity 1 (or the groups of --init).",
                  groups_text),
        density_flag(density), lfs_strength_flag(density),
        real_flag({"--feature-angle"}, "DEG",
                  "feature curves (paper section 5): the edges whose two triangles' normals\n"
                  "differ by more than DEG degrees, in [0, 180]. Samples whose cells a curve\n"
                  "crosses are kept on it; each corner (curve end, junction of 3+ curves,\n"
                  "turn by more than 60 degrees) holds one sample",
                  0, 180, false, features.angle),
        text_flag({"--feature-edges"}, "FILE",
                  "feature curves from a text file: one mesh edge 'A B' (0-based vertex\n"
                  "indices, the mesh file's vertex order) per line, '#' comments; with\n"
                  "--feature-angle the union",
                  features.edges_path),
        switch_flag({"--feature-boundary"}, "the open-boundary edges are feature curves too", features.boundary, true),
        int_flag({"--seed"}, "S", "random seed (default 0); same seed, same output bytes", 0, INT32_MAX, seed),
        threads_flag(threads),
        real_flag({"--tolerance"}, "E", "max relative capacity error |m_i - t_i| / t_i (default 1e-4)", 0, 1, true,
                  tolerance),
        switch_flag({"--no-randomness"},
                    "skip the randomness improvement (paper section 4.4): the rounds\n"
                    "then relax to the regular CCVT (mostly hexagonal; about 4x slower)",
                    randomness, false),
        int_flag({"--max-rounds"}, "R",
                 "cap on the interleaved (weights, positions) rounds (default: 12;\n"
                 "60 with --no-randomness, which relaxes to the regular CCVT)",
                 0, 10000, max_rounds),
        switch_flag({"--reset-weights"},
                    "the paper's schedule: weights reset to 0 and solved in every round\n"
                    "(slower; default keeps them between rounds)",
                    reset_weights, true),
        text_flag({"--init"}, "PREV.ply",
                  "warm start from a previous OUT.ply of this mesh (x y z, optional weight,\n"
                  "group, capacity, face u v): only samples whose cells changed are relaxed.\n"
                  "Without --groups, the groups and their relative capacities come from\n"
                  "PREV.ply. A layout of another mesh (faces beyond this one's, samples\n"
                  "far from its surface) is refused.",
                  init_path),
        text_flag({"-o", "--output"}, "OUT.ply",
                  "output: vertex element with x y z nx ny nz weight capacity group face u v\n"
                  "(double; group and face int). face is the index of the containing\n"
                  "triangle in the mesh's triangle list in file order, where a polygon\n"
                  "with k vertices (v0 .. vk-1) becomes the k-2 fan triangles (v0, vj, vj+1)\n"
                  "in place; when every face is a triangle this is the file's face index.\n"
                  "The position is (1-u-v) a + u b + v c for that triangle (a, b, c).\n"
                  "nx ny nz is the interpolated vertex normal, weight the power weight,\n"
                  "capacity the target t_i.",
                  output),
        text_flag({"--stats"}, "OUT.json", "run statistics: time per phase, iterations, capacity errors, valences",
                  stats_path)};
    const std::vector<Flag> mask_table = mask_flags(masks);
    flags.insert(flags.begin() + 4, mask_table.begin(), mask_table.end());  // after the density
    std::vector<std::string> positional;
    if (!parse_command_line(argc, argv, flags, positional)) {
      std::fputs((kUsage + options_help(flags) + kFooter).c_str(), stdout);
      return 0;
    }
    if (positional.size() != 1) throw UsageError("expected exactly one MESH (try --help)");
    if (output.empty()) throw UsageError("missing -o OUT.ply");
    NamedPaths inputs = {{"mesh", positional[0]}, {"--init", init_path}, {"--feature-edges", features.edges_path}};
    for (const std::string& zone : masks.zone_paths()) inputs.push_back({"zone", zone});
    refuse_overwriting(inputs, {{"-o", output}, {"--stats", stats_path}});

    // Groups: from --groups, else from --init, else one group of N.
    std::vector<Group> groups;
    if (!groups_text.empty()) {
      groups = parse_groups(groups_text);
      int64_t sum = 0;
      for (const Group& g : groups) sum += g.count;
      if (n >= 0 && sum != n)
        throw UsageError("--groups counts sum to " + std::to_string(sum) + " but -n is " + std::to_string(n));
      if (sum > INT32_MAX) throw UsageError("--groups counts are too large");
      n = sum;
    }

    const MeshArrays arrays = read_mesh_with_density(positional[0], density);
    const int64_t n_triangles = static_cast<int64_t>(arrays.triangles.size() / 3);

    WarmStart warm;
    if (!init_path.empty()) warm = read_warm_start(init_path, positional[0], n_triangles, n, groups);
    if (n < 0) throw UsageError("missing -n N (try --help)");
    if (groups.empty()) groups.push_back({1.0, n});

    const MaskedMesh sampled = apply_masks(arrays, positional[0], masks, n, threads);
    MeshHandle mesh(sampled.arrays, positional[0]);
    // The warm start's faces are the input's; on a refined mesh its samples are projected.
    const bool located = sampled.parent.empty();

    std::vector<int32_t> counts;
    std::vector<double> theta;
    for (const Group& g : groups) {
      counts.push_back(static_cast<int32_t>(g.count));
      theta.push_back(g.theta);
    }
    capscatter_sampler_options opt;
    capscatter_sampler_options_defaults(&opt);
    opt.threads = threads;
    opt.seed = static_cast<uint64_t>(seed);
    if (tolerance > 0) opt.tolerance = tolerance;
    opt.randomness = randomness ? 1 : 0;
    if (max_rounds >= 0) opt.max_rounds = static_cast<int32_t>(max_rounds);
    if (reset_weights) opt.warm_start_weights = 0;
    if (!features.edges_path.empty() && !located)
      throw UsageError("--feature-edges names vertices of the mesh file, but the masks refined the mesh: "
                       "give the curves by --feature-angle (or sample without the refining masks)");
    const std::vector<int32_t> feature_pairs = feature_edge_pairs(features, mesh.mesh);
    capscatter_result* result = nullptr;
    const int status = capscatter_sample_features(
        mesh.mesh, static_cast<int32_t>(counts.size()), counts.data(), theta.data(),
        warm.xyz.empty() ? nullptr : warm.xyz.data(), warm.weight.empty() ? nullptr : warm.weight.data(),
        warm.group.empty() ? nullptr : warm.group.data(),
        warm.face.empty() || !located ? nullptr : warm.face.data(),
        warm.uv.empty() || !located ? nullptr : warm.uv.data(), feature_pairs.empty() ? nullptr : feature_pairs.data(),
        static_cast<int32_t>(feature_pairs.size() / 2), &opt, &result);
    if (status != CAPSCATTER_OK) {
      const std::string message = capscatter_last_error();
      if (message.compare(0, 10, "warm-start") == 0) throw std::runtime_error("--init '" + init_path + "': " + message);
      throw std::runtime_error(message);
    }
    struct Free {
      capscatter_result* r;
      ~Free() { capscatter_result_free(r); }
    } guard{result};

    const std::vector<PlyColumn> cols = sample_columns(result, sampled);
    std::string stats;
    if (!stats_path.empty()) {
      size_t needed = 0;
      check_status(capscatter_result_stats_json(result, nullptr, 0, &needed));
      std::vector<char> buf(needed);
      check_status(capscatter_result_stats_json(result, buf.data(), buf.size(), nullptr));
      stats = std::string(buf.data()) + "\n";
    }
    write_ply_points(output, cols);
    if (!stats_path.empty()) {
      try {
        write_text_file_atomic(stats_path, stats);
      } catch (...) {
        std::remove(output.c_str());  // all or nothing
        throw;
      }
    }
    return 0;
  });
}

}  // namespace capscatter_cli
