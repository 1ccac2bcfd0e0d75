// fuzz_reader.cpp — libFuzzer target for one reader of the CLI, chosen at compile time
// (FUZZ_KIND: off, obj, ply, stl = read_mesh of that format, then the C ABI's mesh validation;
// points = read_ply_points; xyz = read_xyz_points). The input becomes a file, as for the CLI.
// Any std::exception is an accepted answer; a crash, a sanitizer report, a leak, a timeout or
// an allocation beyond -rss_limit_mb / -malloc_limit_mb is a finding.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "capscatter.h"
#include "mesh_io.h"
#include "ply_io.h"
#include "xyz_io.h"

namespace {

// A file of this process in memory when /dev/shm is there; removed when the fuzzer exits (the
// name lives as long as the process, for the exit handler).
const std::string& input_path() {
  static const std::string* path = [] {
    const std::string dir = ::access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
    auto* p = new std::string(dir + "/capscatter_fuzz_" + std::to_string(::getpid()) + "." FUZZ_EXTENSION);
    std::atexit([] { std::remove(input_path().c_str()); });
    return p;
  }();
  return *path;
}

void write_input(const uint8_t* data, size_t size) {
  std::FILE* f = std::fopen(input_path().c_str(), "wb");
  if (!f) __builtin_trap();
  if (size && std::fwrite(data, 1, size, f) != size) __builtin_trap();
  std::fclose(f);
}

void read_as_mesh() {
  // Density from a PLY's "density" column when there is one (its absence is an error too).
  const capscatter_cli::MeshArrays m = capscatter_cli::read_mesh(input_path(), FUZZ_DENSITY);
  capscatter_mesh* mesh = nullptr;
  const int status = capscatter_mesh_create(m.vertices.data(), static_cast<int32_t>(m.vertices.size() / 3),
                                            m.triangles.data(), static_cast<int32_t>(m.triangles.size() / 3),
                                            m.density.empty() ? nullptr : m.density.data(), &mesh);
  if ((status == CAPSCATTER_OK) != (mesh != nullptr)) __builtin_trap();
  capscatter_mesh_free(mesh);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  write_input(data, size);
  try {
#if defined(FUZZ_POINTS)
    capscatter_cli::read_ply_points(input_path(), "sites");
#elif defined(FUZZ_XYZ)
    capscatter_cli::read_xyz_points(input_path(), "samples");
#else
    read_as_mesh();
#endif
  } catch (const std::exception&) {
  }
  return 0;
}
