// cli_flags.cpp — see cli_flags.h.
#include "cli_flags.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <set>

#include "cli_util.h"

namespace capscatter_cli {

bool parse_command_line(int argc, char** argv, const std::vector<Flag>& flags,
                        std::vector<std::string>& positional) {
  std::set<const Flag*> seen;
  bool options_end = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (options_end || a.size() < 2 || a[0] != '-') {
      positional.push_back(a);
      continue;
    }
    if (a == "--") {
      options_end = true;
      continue;
    }
    if (a == "-h" || a == "--help") return false;
    const Flag* flag = nullptr;
    for (const Flag& f : flags)
      for (const std::string& n : f.names)
        if (n == a) flag = &f;
    if (!flag) throw UsageError("unknown option '" + a + "' (try --help)");
    if (!seen.insert(flag).second) throw UsageError(a + " is given twice");
    if (flag->value.empty()) {
      flag->store("");
    } else {
      if (i + 1 >= argc) throw UsageError(a + " needs a value (" + flag->value + ")");
      flag->store(argv[++i]);
    }
  }
  return true;
}

std::string options_help(const std::vector<Flag>& flags) {
  std::vector<std::string> heads;
  size_t width = 0;
  for (const Flag& f : flags) {
    std::string h;
    for (const std::string& n : f.names) h += (h.empty() ? "" : ", ") + n;
    if (!f.value.empty()) h += " " + f.value;
    width = std::max(width, h.size());
    heads.push_back(h);
  }
  std::string out;
  for (size_t k = 0; k < flags.size(); ++k) {
    std::string line = "  " + heads[k] + std::string(width + 2 - heads[k].size(), ' ');
    const std::string& help = flags[k].help;
    size_t start = 0;
    for (;;) {
      const size_t eol = help.find('\n', start);
      out += line + help.substr(start, eol == std::string::npos ? std::string::npos : eol - start) + "\n";
      if (eol == std::string::npos) break;
      start = eol + 1;
      line = std::string(width + 4, ' ');
    }
  }
  return out;
}

Flag text_flag(std::vector<std::string> names, std::string value, std::string help, std::string& out) {
  const std::string name = names.back();
  return {std::move(names), std::move(value), std::move(help), [&out, name](const std::string& v) {
            if (v.empty()) throw UsageError(name + " needs a non-empty value");
            out = v;
          }};
}

Flag switch_flag(std::vector<std::string> names, std::string help, bool& out, bool value_when_given) {
  return {std::move(names), "", std::move(help), [&out, value_when_given](const std::string&) { out = value_when_given; }};
}

Flag int_flag(std::vector<std::string> names, std::string value, std::string help, int64_t lo, int64_t hi,
              int64_t& out) {
  const std::string name = names.back();
  return {std::move(names), std::move(value), std::move(help), [&out, name, lo, hi](const std::string& v) {
            const int64_t x = parse_int(name, v);
            if (x < lo || x > hi)
              throw UsageError(name + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "] (got " + v + ")");
            out = x;
          }};
}

Flag real_flag(std::vector<std::string> names, std::string value, std::string help, double lo, double hi,
               bool open_interval, double& out) {
  const std::string name = names.back();
  return {std::move(names), std::move(value), std::move(help), [&out, name, lo, hi, open_interval](const std::string& v) {
            const double x = parse_double(name, v);
            const bool inside = open_interval ? (x > lo && x < hi) : (x >= lo && x <= hi);
            if (!(std::isfinite(x) && inside)) {
              char domain[96];
              std::snprintf(domain, sizeof domain, "%s%g, %g%s", open_interval ? "(" : "[", lo, hi, open_interval ? ")" : "]");
              throw UsageError(name + " must be in " + domain + " (got " + v + ")");
            }
            out = x;
          }};
}

Flag threads_flag(int& out) {
  return {{"--threads"}, "T", "worker threads, 0 = all cores (the output does not depend on it)",
          [&out](const std::string& v) { out = parse_threads(v); }};
}

Flag density_flag(DensitySource& out) {
  return {{"--density"}, "SPEC",
          "per-vertex density (>= 0, linear over triangles; zero-density regions\n"
          "get no samples; default 1 everywhere): PROP, the mesh PLY's vertex\n"
          "property PROP; lfs, the adaptive density (lfs_min / lfs)^(2 S) from the\n"
          "local feature size (the paper's 1 / lfs^2 for S = 1); PROP*lfs, their product",
          [&out](const std::string& v) { parse_density_spec(v, out); }};
}

Flag lfs_strength_flag(DensitySource& out) {
  return {{"--lfs-strength"}, "S", "the exponent S of lfs, in [0, 2] (default 1; 0 = uniform)",
          [&out](const std::string& v) { parse_lfs_strength(v, out); }};
}

}  // namespace capscatter_cli
