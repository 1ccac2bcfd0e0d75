// cli_util.h — small helpers shared by the subcommands: strict number parsing, error printing,
// and the mesh handle built from a file.
#pragma once

#include <cstdint>
#include <cstdio>
#include <new>
#include <stdexcept>
#include <string>

#include "capscatter.h"
#include "mesh_io.h"

namespace capscatter_cli {

// Thrown for a user error; the subcommand prints "capscatter <cmd>: error: <what>" and exits 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

int64_t parse_int(const std::string& flag, const std::string& text);
double parse_double(const std::string& flag, const std::string& text);
// The value of --threads: 0 (all cores) to 1024.
int parse_threads(const std::string& text);

// text with control bytes (< 0x20, 0x7f) written as \xNN: a message about a hostile file or
// path stays one printable line.
std::string printable(const std::string& text);

// RAII mesh handle from arrays (throws std::runtime_error with the library's message).
struct MeshHandle {
  capscatter_mesh* mesh = nullptr;
  MeshHandle(const MeshArrays& arrays, const std::string& path);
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
    std::fprintf(stderr, "capscatter %s: error: %s\n", name, printable(e.what()).c_str());
    return 2;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "capscatter %s: error: out of memory\n", name);
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "capscatter %s: error: %s\n", name, printable(e.what()).c_str());
    return 1;
  }
}

// Throw std::runtime_error(capscatter_last_error()) if status != OK; with a label, the message
// starts with it ("sites 'a.ply': site 3 ...").
void check_status(int status);
void check_status(int status, const std::string& label);

}  // namespace capscatter_cli
