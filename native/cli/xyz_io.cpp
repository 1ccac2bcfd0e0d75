// xyz_io.cpp — see xyz_io.h.
#include "xyz_io.h"

#include <cmath>
#include <new>
#include <stdexcept>

#include "input_file.h"

namespace capscatter_cli {

std::vector<double> read_xyz_points(const std::string& path, const std::string& role) {
  const std::string label = file_label(role, path);
  try {
    std::string bytes = read_input_file(path, role);
    for (char& c : bytes)
      if (c == ',' || c == ';') c = ' ';
    TextScanner scan(bytes.data(), bytes.data() + bytes.size());
    std::vector<double> xyz;
    std::string token;
    while (scan.next_line()) {
      const std::string where = label + " line " + std::to_string(scan.line_number());
      for (int k = 0; k < 3; ++k) {
        double v = 0;
        if (!scan.next_token(token)) throw std::runtime_error(where + ": expected 'x y z'");
        if (!parse_real(token, v) || !std::isfinite(v))
          throw std::runtime_error(where + ": '" + token + "' is not a finite number");
        xyz.push_back(v);
      }
    }
    return xyz;
  } catch (const std::bad_alloc&) {
    throw std::runtime_error(label + ": out of memory while reading it");
  }
}

}  // namespace capscatter_cli
