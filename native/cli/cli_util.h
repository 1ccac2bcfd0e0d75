// cli_util.h — small helpers shared by the subcommands: strict number parsing, error printing,
// and the mesh handle built from a file.
#pragma once

#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "capscatter.h"
#include "mesh_io.h"

namespace capscatter_cli {

// Thrown for a user error; the subcommand prints "capscatter <cmd>: error: <what>" and exits 1.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

int64_t parse_int(const std::string& flag, const std::string& text);
double parse_double(const std::string& flag, const std::string& text);
// The value of --threads: 0 (all cores) to 1024.
int parse_threads(const std::string& text);

// Value of a flag that takes an argument: argv[i+1], advancing i; throws if missing.
std::string flag_value(int argc, char** argv, int& i);

// RAII mesh handle from arrays (throws std::runtime_error with the library's message).
struct MeshHandle {
  capscatter_mesh* mesh = nullptr;
  explicit MeshHandle(const MeshArrays& arrays);
  ~MeshHandle() { capscatter_mesh_free(mesh); }
  MeshHandle(const MeshHandle&) = delete;
  MeshHandle& operator=(const MeshHandle&) = delete;
};

// Run a subcommand's body: a UsageError prints "capscatter <name>: error: ..." and exits 2,
// any other exception the same line and exits 1 (one line, never a crash).
template <class Body>
int run_command(const char* name, Body&& body) {
  try {
    return body();
  } catch (const UsageError& e) {
    std::fprintf(stderr, "capscatter %s: error: %s\n", name, e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "capscatter %s: error: %s\n", name, e.what());
    return 1;
  }
}

// Throw std::runtime_error(capscatter_last_error()) if status != OK.
void check_status(int status);

}  // namespace capscatter_cli
