// cmd_sample.cpp — `capscatter sample`: capacity-constrained blue-noise samples on a mesh.
// Goes through the C ABI only (capscatter_sample); writes nothing unless the run succeeds.
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "cli_util.h"
#include "commands.h"
#include "density_source.h"
#include "ply_io.h"

namespace capscatter_cli {

namespace {

const char* kHelp =
    "usage: capscatter sample MESH -n N [--groups THETA:COUNT,...] [--density SPEC]\n"
    "                         [--lfs-strength S] [--seed S]\n"
    "                         [--threads T] [--tolerance E] [--no-randomness] [--init PREV.ply]\n"
    "                         -o OUT.ply [--stats OUT.json]\n"
    "\n"
    "Capacity-constrained blue-noise sampling (Zhang et al. 2016): N samples on the surface whose\n"
    "restricted power cells all hold their target capacity (density-weighted area).\n"
    "\n"
    "  MESH              .off .obj .ply .stl (polygons are fan-triangulated)\n"
    "  -n N              number of samples (>= 1); optional when --groups or --init gives it\n"
    "  --groups T:C,...  capacity groups: C samples of relative capacity T (> 0) each; the counts\n"
    "                    must sum to N. Targets are t_i = T_k * c with sum_i t_i = total mass.\n"
    "                    Default: one group of capacity 1 (or the groups of --init).\n"
    "  --density SPEC    per-vertex density (>= 0, linear over triangles; zero-density regions\n"
    "                    get no samples): PROP, the mesh PLY's vertex property PROP; lfs, the\n"
    "                    adaptive density (lfs_min / lfs)^(2 S) from the local feature size\n"
    "                    (the paper's 1 / lfs^2 for S = 1); PROP*lfs, their product\n"
    "  --lfs-strength S  the exponent S of lfs, in [0, 2] (default 1; 0 = uniform)\n"
    "  --seed S          random seed (default 0); same seed, same output bytes\n"
    "  --threads T       worker threads, 0 = all cores; the output does not depend on it\n"
    "  --tolerance E     max relative capacity error |m_i - t_i| / t_i (default 1e-4)\n"
    "  --no-randomness   skip the randomness improvement (paper section 4.4): the rounds\n"
    "                    then relax to the regular CCVT (mostly hexagonal; about 4x slower)\n"
    "  --max-rounds R    cap on the interleaved (weights, positions) rounds (default: 12;\n"
    "                    60 with --no-randomness, which relaxes to the regular CCVT)\n"
    "  --reset-weights   the paper's schedule: weights reset to 0 and solved in every round\n"
    "                    (slower; default keeps them between rounds)\n"
    "  --init PREV.ply   warm start from a previous OUT.ply (x y z, optional weight, group,\n"
    "                    capacity, face u v): only samples whose cells changed are relaxed. Without\n"
    "                    --groups, the groups and their relative capacities come from PREV.ply.\n"
    "  -o OUT.ply        output: vertex element with x y z nx ny nz weight capacity group face u v\n"
    "                    (double; group and face int). face is the index of the containing\n"
    "                    triangle in the mesh's triangle list in file order, where a polygon\n"
    "                    with k vertices (v0 .. vk-1) becomes the k-2 fan triangles (v0, vj, vj+1)\n"
    "                    in place; when every face is a triangle this is the file's face index.\n"
    "                    The position is (1-u-v) a + u b + v c for that triangle (a, b, c).\n"
    "                    nx ny nz is the interpolated vertex normal, weight the power weight,\n"
    "                    capacity the target t_i.\n"
    "  --stats OUT.json  run statistics: time per phase, iterations, capacity errors, valences\n"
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
    if (count < 1) throw UsageError("--groups count must be >= 1, got '" + item.substr(colon + 1) + "'");
    out.push_back({theta, count});
    start = comma + 1;
  }
  return out;
}

}  // namespace

int cmd_sample(int argc, char** argv) {
  return run_command("sample", [&]() -> int {
    std::vector<std::string> positional;
    std::string output, stats_path, init_path, groups_text;
    DensitySource density;
    int64_t n = -1;
    int64_t seed = 0;
    int threads = 0;
    double tolerance = -1;
    bool randomness = true;
    int64_t max_rounds = -1;
    bool reset_weights = false;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "-h" || a == "--help") {
        std::fputs(kHelp, stdout);
        return 0;
      } else if (a == "-o" || a == "--output") {
        output = flag_value(argc, argv, i);
      } else if (a == "-n") {
        n = parse_int(a, flag_value(argc, argv, i));
        if (n < 1) throw UsageError("-n must be >= 1 (got " + std::to_string(n) + ")");
        if (n > INT32_MAX) throw UsageError("-n is too large");
      } else if (a == "--groups") {
        groups_text = flag_value(argc, argv, i);
      } else if (a == "--density") {
        parse_density_spec(flag_value(argc, argv, i), density);
      } else if (a == "--lfs-strength") {
        parse_lfs_strength(flag_value(argc, argv, i), density);
      } else if (a == "--seed") {
        seed = parse_int(a, flag_value(argc, argv, i));
        if (seed < 0) throw UsageError("--seed must be >= 0");
      } else if (a == "--threads") {
        threads = parse_threads(flag_value(argc, argv, i));
      } else if (a == "--tolerance") {
        tolerance = parse_double(a, flag_value(argc, argv, i));
        if (!(std::isfinite(tolerance) && tolerance > 0 && tolerance < 1))
          throw UsageError("--tolerance must be in (0, 1)");
      } else if (a == "--no-randomness") {
        randomness = false;
      } else if (a == "--max-rounds") {
        max_rounds = parse_int(a, flag_value(argc, argv, i));
        if (max_rounds < 0 || max_rounds > 10000) throw UsageError("--max-rounds must be in [0, 10000]");
      } else if (a == "--reset-weights") {
        reset_weights = true;
      } else if (a == "--init") {
        init_path = flag_value(argc, argv, i);
      } else if (a == "--stats") {
        stats_path = flag_value(argc, argv, i);
      } else if (!a.empty() && a[0] == '-') {
        throw UsageError("unknown option '" + a + "' (try --help)");
      } else {
        positional.push_back(a);
      }
    }
    if (positional.size() != 1) throw UsageError("expected exactly one MESH (try --help)");
    if (output.empty()) throw UsageError("missing -o OUT.ply");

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

    // Warm start.
    std::vector<double> init_xyz, init_w;
    std::vector<int32_t> init_g, init_face;
    std::vector<double> init_uv;
    if (!init_path.empty()) {
      const PointTable prev = read_ply_points(init_path);
      for (const char* c : {"x", "y", "z"})
        if (!prev.has(c)) throw std::runtime_error("--init '" + init_path + "' lacks property " + c);
      if (prev.count < 1) throw std::runtime_error("--init '" + init_path + "' holds no points");
      if (n >= 0 && prev.count != n)
        throw UsageError("--init holds " + std::to_string(prev.count) + " samples but " + std::to_string(n) +
                         " are requested");
      n = prev.count;
      init_xyz.resize(3 * n);
      for (int64_t i = 0; i < n; ++i) {
        init_xyz[3 * i] = prev.at("x")[i];
        init_xyz[3 * i + 1] = prev.at("y")[i];
        init_xyz[3 * i + 2] = prev.at("z")[i];
      }
      if (prev.has("weight")) init_w = prev.at("weight");
      if (prev.has("face") && prev.has("u") && prev.has("v")) {
        // Where each sample lies (a previous OUT.ply): no closest-point search for the samples
        // that these reproduce; any other (an edited mesh) is projected.
        init_face.resize(n);
        init_uv.resize(2 * n);
        for (int64_t i = 0; i < n; ++i) {
          const double f = prev.at("face")[i];
          init_face[i] = f >= 0 && f < 2147483647.0 && f == std::floor(f) ? static_cast<int32_t>(f) : -1;
          init_uv[2 * i] = prev.at("u")[i];
          init_uv[2 * i + 1] = prev.at("v")[i];
        }
      }
      if (prev.has("group")) {
        init_g.resize(n);
        int32_t kmax = -1;
        for (int64_t i = 0; i < n; ++i) {
          const double g = prev.at("group")[i];
          if (!(g >= 0 && g < 1e6 && g == std::floor(g)))
            throw std::runtime_error("--init '" + init_path + "' has an invalid group index");
          init_g[i] = static_cast<int32_t>(g);
          kmax = std::max(kmax, init_g[i]);
        }
        if (groups.empty()) {
          // Reconstruct the groups: counts from the file, relative capacities from `capacity`.
          groups.assign(kmax + 1, Group{0.0, 0});
          for (int64_t i = 0; i < n; ++i) {
            Group& g = groups[init_g[i]];
            ++g.count;
            g.theta += prev.has("capacity") ? prev.at("capacity")[i] : 1.0;
          }
          for (size_t k = 0; k < groups.size(); ++k) {
            if (groups[k].count == 0)
              throw std::runtime_error("--init '" + init_path + "' has no sample in group " + std::to_string(k));
            groups[k].theta /= groups[k].count;
            if (!(std::isfinite(groups[k].theta) && groups[k].theta > 0))
              throw std::runtime_error("--init '" + init_path + "' has a non-positive capacity");
          }
        }
      }
    }
    if (n < 0) throw UsageError("missing -n N (try --help)");
    if (groups.empty()) groups.push_back({1.0, n});

    const MeshArrays arrays = read_mesh_with_density(positional[0], density);
    MeshHandle mesh(arrays);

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
    capscatter_result* result = nullptr;
    check_status(capscatter_sample_located(
        mesh.mesh, static_cast<int32_t>(counts.size()), counts.data(), theta.data(),
        init_xyz.empty() ? nullptr : init_xyz.data(), init_w.empty() ? nullptr : init_w.data(),
        init_g.empty() ? nullptr : init_g.data(), init_face.empty() ? nullptr : init_face.data(),
        init_uv.empty() ? nullptr : init_uv.data(), &opt, &result));
    struct Free {
      capscatter_result* r;
      ~Free() { capscatter_result_free(r); }
    } guard{result};

    const int32_t count = capscatter_result_count(result);
    std::vector<double> pos(3 * count), nrm(3 * count), w(count), cap(count), bary(2 * count);
    std::vector<int32_t> grp(count), face(count);
    check_status(capscatter_result_samples(result, pos.data(), nrm.data(), w.data(), cap.data(), nullptr,
                                           grp.data(), face.data(), bary.data()));
    std::string stats;
    if (!stats_path.empty()) {
      size_t needed = 0;
      check_status(capscatter_result_stats_json(result, nullptr, 0, &needed));
      std::vector<char> buf(needed);
      check_status(capscatter_result_stats_json(result, buf.data(), buf.size(), nullptr));
      stats = std::string(buf.data()) + "\n";
    }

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
