// ply_io.h — minimal PLY reading/writing of point sets (vertex element only) for the CLI.
//
// Reads ASCII and binary (little/big endian) PLY; every scalar vertex property is returned as a
// double column by name; list properties and other elements are skipped. Declared element
// counts are checked against the bytes that follow the header (a binary element of fixed-size
// records must fit exactly; ASCII values take at least 2 bytes), so a lying header costs no
// memory. Writes binary little endian with typed columns. Files are written to a temporary
// name and renamed, so a failed run never leaves a half-written output.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace capscatter_cli {

struct PointTable {
  int64_t count = 0;
  std::vector<std::string> names;                       // in file order
  std::map<std::string, std::vector<double>> columns;   // name -> [count]
  bool has(const std::string& name) const { return columns.count(name) != 0; }
  const std::vector<double>& at(const std::string& name) const { return columns.at(name); }
};

// Throws std::runtime_error with a one-line message naming "<role> '<path>'" on unreadable or
// malformed files (role: "sites", "--init", "samples", ...).
PointTable read_ply_points(const std::string& path, const std::string& role);

// Vertex columns of a mesh PLY; each polygon of the face element's vertex_indices (or
// vertex_index) list goes to on_face(corners, count, face number) as it is read. Indices must be
// integers (a float-typed list holding 0.5 is an error).
using FaceCallback = std::function<void(const int64_t* corners, size_t count, int64_t face)>;
PointTable read_ply_mesh(const std::string& path, const std::string& bytes, const FaceCallback& on_face);

// A column to write: name, PLY type ("double", "float", "int", "uchar"), values [count].
struct PlyColumn {
  std::string name;
  std::string type;
  std::vector<double> values;
};

// Atomically write a PLY with one vertex element (binary little endian).
void write_ply_points(const std::string& path, const std::vector<PlyColumn>& columns);

// Write `text` to path atomically (temporary file + rename).
void write_text_file_atomic(const std::string& path, const std::string& text);

}  // namespace capscatter_cli
