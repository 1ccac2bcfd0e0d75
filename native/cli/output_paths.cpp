// output_paths.cpp — see output_paths.h.
#include "output_paths.h"

#include <sys/stat.h>

#include <climits>
#include <cstdlib>

#include "cli_util.h"

namespace capscatter_cli {

namespace {

struct Identity {
  bool exists = false;
  dev_t device = 0;
  ino_t inode = 0;
  std::string where;  // real directory + "/" + name (a best effort when the directory is missing)
};

Identity identify(const std::string& path) {
  Identity id;
  struct stat st;
  if (::stat(path.c_str(), &st) == 0) {
    id.exists = true;
    id.device = st.st_dev;
    id.inode = st.st_ino;
  }
  const size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  const std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  char buf[PATH_MAX];
  id.where = (::realpath(dir.c_str(), buf) ? std::string(buf) : dir) + "/" + name;
  return id;
}

bool same(const Identity& a, const Identity& b) {
  if (a.exists && b.exists) return a.device == b.device && a.inode == b.inode;
  return a.where == b.where;
}

}  // namespace

void refuse_overwriting(const NamedPaths& inputs, const NamedPaths& outputs) {
  std::vector<std::pair<const std::pair<std::string, std::string>*, Identity>> seen;
  for (const auto& in : inputs)
    if (!in.second.empty()) seen.emplace_back(&in, identify(in.second));
  const size_t n_inputs = seen.size();
  for (const auto& out : outputs) {
    if (out.second.empty()) continue;
    // The output's temporary file (ply_io.h) must not be an input either.
    for (const std::string& path : {out.second, out.second + ".tmp-capscatter"}) {
      const Identity id = identify(path);
      for (size_t k = 0; k < seen.size(); ++k)
        if (same(id, seen[k].second))
          throw UsageError(out.first + " '" + out.second + "' is the " + seen[k].first->first + " '" +
                           seen[k].first->second + "': refusing to overwrite " +
                           (k < n_inputs ? "an input" : "another output"));
    }
    seen.emplace_back(&out, identify(out.second));
  }
}

}  // namespace capscatter_cli
