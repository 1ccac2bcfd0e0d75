// xyz_io.h — plain-text point lists ("x y z" per line) for the CLI.
#pragma once

#include <string>
#include <vector>

namespace capscatter_cli {

// One "x y z" per line (',' ';' and tabs separate too, '#' starts a comment, extra columns are
// ignored): [3n] coordinates. Every coordinate must be a finite number. Throws
// std::runtime_error naming "<role> '<path>'" and the line.
std::vector<double> read_xyz_points(const std::string& path, const std::string& role);

}  // namespace capscatter_cli
