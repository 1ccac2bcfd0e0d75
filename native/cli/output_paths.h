// output_paths.h — an output never replaces an input, nor another output of the same run.
//
// Files are compared by identity (device and inode, so links and other spellings of the same
// file count) when they exist, and by their real directory plus name otherwise. Checked before
// any work is done, so a refused run costs nothing and writes nothing.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace capscatter_cli {

// (role, path) pairs, e.g. {"mesh", "a.off"}, {"-o", "out.ply"}; empty paths are ignored.
using NamedPaths = std::vector<std::pair<std::string, std::string>>;

// Throws UsageError "-o 'a.off' is the mesh 'a.off': refusing to overwrite an input".
void refuse_overwriting(const NamedPaths& inputs, const NamedPaths& outputs);

}  // namespace capscatter_cli
