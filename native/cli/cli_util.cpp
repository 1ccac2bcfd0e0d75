// cli_util.cpp — see cli_util.h.
#include "cli_util.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace capscatter_cli {

int64_t parse_int(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno == ERANGE)
    throw UsageError(flag + " expects an integer, got '" + text + "'");
  return v;
}

double parse_double(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0') throw UsageError(flag + " expects a number, got '" + text + "'");
  return v;
}

int parse_threads(const std::string& text) {
  const int64_t t = parse_int("--threads", text);
  if (t < 0 || t > 1024) throw UsageError("--threads must be in [0, 1024]");
  return static_cast<int>(t);
}

std::string printable(const std::string& text) {
  std::string out;
  for (const char c : text) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", u);
      out += buf;
    } else {
      out += c;
    }
  }
  return out;
}

void check_status(int status) {
  if (status != CAPSCATTER_OK) throw std::runtime_error(capscatter_last_error());
}

void check_status(int status, const std::string& label) {
  if (status != CAPSCATTER_OK) throw std::runtime_error(label + ": " + capscatter_last_error());
}

MeshHandle::MeshHandle(const MeshArrays& a, const std::string& path) {
  check_status(capscatter_mesh_create(a.vertices.data(), static_cast<int32_t>(a.vertices.size() / 3),
                                      a.triangles.data(), static_cast<int32_t>(a.triangles.size() / 3),
                                      a.density.empty() ? nullptr : a.density.data(), &mesh),
               "mesh '" + path + "'");
}

}  // namespace capscatter_cli
