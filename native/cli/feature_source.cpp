// feature_source.cpp — --feature-angle / --feature-edges / --feature-boundary into edge pairs.
#include "feature_source.h"

#include <stdexcept>

#include "cli_util.h"
#include "input_file.h"

namespace capscatter_cli {

namespace {

// The pairs of an edge list file (see feature_source.h), appended to `pairs`.
void read_edge_file(const std::string& path, std::vector<int32_t>& pairs) {
  const std::string bytes = read_input_file(path, "--feature-edges");
  const std::string label = file_label("--feature-edges", path);
  TextScanner scan(bytes.data(), bytes.data() + bytes.size());
  while (scan.next_line()) {
    std::string token;
    int64_t index[2];
    for (int k = 0; k < 2; ++k)
      if (!scan.next_token(token) || !parse_index(token, index[k]) || index[k] < 0 || index[k] > INT32_MAX)
        throw std::runtime_error(label + ": line " + std::to_string(scan.line_number()) +
                                 " is not a pair of vertex indices 'A B'");
    if (scan.next_token(token))
      throw std::runtime_error(label + ": line " + std::to_string(scan.line_number()) + " holds more than two indices");
    pairs.push_back(static_cast<int32_t>(index[0]));
    pairs.push_back(static_cast<int32_t>(index[1]));
  }
}

}  // namespace

std::vector<int32_t> feature_edge_pairs(const FeatureSource& source, const capscatter_mesh* mesh) {
  std::vector<int32_t> pairs;
  if (!source.edges_path.empty()) read_edge_file(source.edges_path, pairs);
  if (source.angle < 0 && !source.boundary) return pairs;
  int64_t count = 0;
  check_status(capscatter_feature_edges(mesh, source.angle, source.boundary ? 1 : 0, &count, nullptr));
  const size_t first = pairs.size();
  pairs.resize(first + 2 * static_cast<size_t>(count));
  check_status(capscatter_feature_edges(mesh, source.angle, source.boundary ? 1 : 0, &count, pairs.data() + first));
  return pairs;
}

}  // namespace capscatter_cli
