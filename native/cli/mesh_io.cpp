// mesh_io.cpp — mesh files into plain arrays.
//
// Implementation notes
//  - Exactness first: OpenMesh 9's OFF/OBJ/PLY readers hand coordinates over as float32 (1e-8
//    relative error in the cell masses against the file's decimal values) and stop at "nan"
//    with a misleading error. OFF (ASCII and binary), OBJ and PLY are therefore parsed here in
//    double precision (strtod: NaN and inf reach the library's validation and get a clear
//    message). STL stores float32 by definition and goes through OpenMesh.
//  - Hostile files: the bytes are read whole first (input_file.h); declared counts only reserve
//    what the remaining bytes can hold, and the arrays grow as records really arrive.
//  - OpenMesh's own mesh types would re-build halfedge topology and, for non-manifold input,
//    duplicate vertices and move faces to the end; the sampler needs the triangle soup exactly
//    in file order (its output `face` indices refer to it). So OpenMesh's STL reader gets a
//    minimal BaseImporter that records vertices and faces as they are parsed, and nothing else.
//  - A per-vertex `density` of a PLY file is one of its vertex columns.
#include "mesh_io.h"

#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/importer/BaseImporter.hh>

#include <climits>
#include <cstring>
#include <new>
#include <stdexcept>

#include "input_file.h"
#include "ply_io.h"

namespace capscatter_cli {

namespace {

using namespace OpenMesh;

class SoupImporter : public IO::BaseImporter {
 public:
  std::vector<double> points;
  std::vector<std::vector<int>> polygons;

  VertexHandle add_vertex(const Vec3f& p) override { return push(p[0], p[1], p[2]); }
  VertexHandle add_vertex(const Vec3d& p) override { return push(p[0], p[1], p[2]); }
  VertexHandle add_vertex() override { return push(0, 0, 0); }
  HalfedgeHandle add_edge(VertexHandle, VertexHandle) override { return HalfedgeHandle(); }
  FaceHandle add_face(const VHandles& idx) override {
    std::vector<int> poly;
    for (const auto& v : idx) poly.push_back(v.idx());
    polygons.push_back(poly);
    return FaceHandle(static_cast<int>(polygons.size()) - 1);
  }
  FaceHandle add_face(HalfedgeHandle) override { return FaceHandle(); }
  void add_face_texcoords(FaceHandle, VertexHandle, const std::vector<Vec2f>&) override {}
  void add_face_texcoords(FaceHandle, VertexHandle, const std::vector<Vec3f>&) override {}
  void set_face_texindex(FaceHandle, int) override {}
  void set_point(VertexHandle v, const Vec3f& p) override {
    if (v.idx() >= 0 && 3 * static_cast<size_t>(v.idx()) < points.size())
      for (int k = 0; k < 3; ++k) points[3 * v.idx() + k] = p[k];
  }
  void set_halfedge(VertexHandle, HalfedgeHandle) override {}
  void set_normal(VertexHandle, const Vec3f&) override {}
  void set_normal(VertexHandle, const Vec3d&) override {}
  void set_color(VertexHandle, const Vec3uc&) override {}
  void set_color(VertexHandle, const Vec4uc&) override {}
  void set_color(VertexHandle, const Vec3f&) override {}
  void set_color(VertexHandle, const Vec4f&) override {}
  void set_texcoord(VertexHandle, const Vec2f&) override {}
  void set_status(VertexHandle, const Attributes::StatusInfo&) override {}
  void set_next(HalfedgeHandle, HalfedgeHandle) override {}
  void set_face(HalfedgeHandle, FaceHandle) override {}
  void request_face_texcoords2D() override {}
  void set_texcoord(HalfedgeHandle, const Vec2f&) override {}
  void set_texcoord(VertexHandle, const Vec3f&) override {}
  void set_texcoord(HalfedgeHandle, const Vec3f&) override {}
  void set_status(HalfedgeHandle, const Attributes::StatusInfo&) override {}
  void set_color(EdgeHandle, const Vec3uc&) override {}
  void set_color(EdgeHandle, const Vec4uc&) override {}
  void set_color(EdgeHandle, const Vec3f&) override {}
  void set_color(EdgeHandle, const Vec4f&) override {}
  void set_status(EdgeHandle, const Attributes::StatusInfo&) override {}
  void set_normal(FaceHandle, const Vec3f&) override {}
  void set_normal(FaceHandle, const Vec3d&) override {}
  void set_color(FaceHandle, const Vec3uc&) override {}
  void set_color(FaceHandle, const Vec4uc&) override {}
  void set_color(FaceHandle, const Vec3f&) override {}
  void set_color(FaceHandle, const Vec4f&) override {}
  void set_status(FaceHandle, const Attributes::StatusInfo&) override {}
  void add_texture_information(int, std::string) override {}
  size_t n_vertices() const override { return points.size() / 3; }
  size_t n_faces() const override { return polygons.size(); }
  size_t n_edges() const override { return 0; }

 private:
  VertexHandle push(double x, double y, double z) {
    points.push_back(x);
    points.push_back(y);
    points.push_back(z);
    return VertexHandle(static_cast<int>(points.size() / 3) - 1);
  }
};

std::string extension_of(const std::string& path) {
  const auto dot = path.find_last_of('.');
  const auto slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot + 1);
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// Fan triangles of each face as it is read, in file order: a face needs at least 3 corners,
// each a non-negative index (the upper bound is checked once the vertex count is known).
struct FaceSink {
  const std::string& label;
  MeshArrays& mesh;
  void add(const int64_t* corners, size_t k, int64_t face) {
    const std::string where = label + ": face " + std::to_string(face);
    if (k < 3) throw std::runtime_error(where + " has " + std::to_string(k) + " vertices (at least 3 needed)");
    for (size_t j = 0; j < k; ++j)
      if (corners[j] < 0 || corners[j] >= INT32_MAX)
        throw std::runtime_error(where + " uses vertex " + std::to_string(corners[j]) + ", out of range");
    if (face >= INT32_MAX) throw std::runtime_error(label + " has too many faces");
    for (size_t j = 1; j + 1 < k; ++j) {
      for (int64_t v : {corners[0], corners[j], corners[j + 1]}) mesh.triangles.push_back(static_cast<int32_t>(v));
      mesh.source_face.push_back(static_cast<int32_t>(face));
    }
  }
};

double real_token(TextScanner& s, const std::string& where) {
  std::string token;
  double v = 0;
  if (!s.next_token(token)) throw std::runtime_error(where + ": missing coordinate");
  if (!parse_real(token, v)) throw std::runtime_error(where + ": '" + token + "' is not a number");
  return v;
}

// ASCII OFF ([ST][C][N]OFF headers; '#' comments; extra per-vertex/face columns ignored).
void read_off_ascii(TextScanner& s, std::string rest_of_header, const std::string& label, MeshArrays& m) {
  int64_t nv = -1, nf = -1;
  std::string token;
  TextScanner counts(rest_of_header.data(), rest_of_header.data() + rest_of_header.size());
  TextScanner* src = &counts;
  if (!counts.next_line()) {
    if (!s.next_line()) throw std::runtime_error(label + ": bad OFF counts");
    src = &s;
  }
  if (!(src->next_token(token) && parse_index(token, nv) && src->next_token(token) && parse_index(token, nf)) ||
      nv < 0 || nf < 0)
    throw std::runtime_error(label + ": bad OFF counts");
  m.vertices.reserve(3 * reservable(nv, s.remaining(), 6));
  for (int64_t i = 0; i < nv; ++i) {
    const std::string where = label + " vertex " + std::to_string(i);
    if (!s.next_line()) throw std::runtime_error(label + ": truncated at vertex " + std::to_string(i));
    for (int k = 0; k < 3; ++k) m.vertices.push_back(real_token(s, where));
  }
  FaceSink sink{label, m};
  m.triangles.reserve(3 * reservable(nf, s.remaining(), 8));
  std::vector<int64_t> corners;
  for (int64_t f = 0; f < nf; ++f) {
    int64_t k = 0;
    if (!s.next_line() || !s.next_token(token))
      throw std::runtime_error(label + ": truncated at face " + std::to_string(f));
    if (!parse_index(token, k) || k < 0)
      throw std::runtime_error(label + ": face " + std::to_string(f) + " has a bad vertex count '" + token + "'");
    corners.clear();
    for (int64_t j = 0; j < k; ++j) {
      int64_t v = 0;
      if (!s.next_token(token)) throw std::runtime_error(label + ": face " + std::to_string(f) + " lists fewer than " + std::to_string(k) + " vertices");
      if (!parse_index(token, v))
        throw std::runtime_error(label + ": face " + std::to_string(f) + ": '" + token + "' is not a vertex index");
      corners.push_back(v);
    }
    sink.add(corners.data(), corners.size(), f);
  }
}

// Binary OFF (Geomview): int32 counts, float32 vertices (plus normals / colors / texture
// coordinates as the header's prefixes say), faces as int32 k, k int32 indices, int32 color
// count and that many float32. Big-endian by the format's definition; a file whose counts only
// make sense read little-endian (written by some tools in host order) is read that way.
void read_off_binary(const std::string& bytes, size_t offset, int extra_floats, const std::string& label, MeshArrays& m) {
  const unsigned char* p = reinterpret_cast<const unsigned char*>(bytes.data()) + offset;
  const unsigned char* end = reinterpret_cast<const unsigned char*>(bytes.data()) + bytes.size();
  auto truncated = [&] { return std::runtime_error(label + " is truncated or malformed (binary OFF)"); };
  auto read32 = [&](bool big) {
    if (end - p < 4) throw truncated();
    uint32_t v = big ? (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3]
                     : (uint32_t)p[3] << 24 | (uint32_t)p[2] << 16 | (uint32_t)p[1] << 8 | p[0];
    p += 4;
    return v;
  };
  if (end - p < 12) throw truncated();
  const size_t vertex_bytes = 4 * static_cast<size_t>(3 + extra_floats);
  auto plausible = [&](bool big) {
    const unsigned char* save = p;
    const int32_t nv = static_cast<int32_t>(read32(big)), nf = static_cast<int32_t>(read32(big));
    p = save;
    const size_t rest = static_cast<size_t>(end - p) - 12;
    return nv >= 0 && nf >= 0 && static_cast<uint64_t>(nv) <= rest / vertex_bytes &&
           static_cast<uint64_t>(nf) <= (rest - nv * vertex_bytes) / 8;
  };
  const bool big = plausible(true) || !plausible(false);
  const int32_t nv = static_cast<int32_t>(read32(big)), nf = static_cast<int32_t>(read32(big));
  read32(big);  // edge count, unused
  if (nv < 0 || nf < 0 || static_cast<uint64_t>(nv) > static_cast<size_t>(end - p) / vertex_bytes)
    throw std::runtime_error(label + ": binary OFF declares " + std::to_string(nv) + " vertices and " +
                             std::to_string(nf) + " faces, more than its " + std::to_string(bytes.size()) +
                             " bytes hold");
  auto read_float = [&] {
    const uint32_t u = read32(big);
    float f;
    std::memcpy(&f, &u, 4);
    return static_cast<double>(f);
  };
  m.vertices.reserve(3 * static_cast<size_t>(nv));
  for (int32_t i = 0; i < nv; ++i) {
    for (int k = 0; k < 3; ++k) m.vertices.push_back(read_float());
    for (int k = 0; k < extra_floats; ++k) read32(big);
  }
  FaceSink sink{label, m};
  m.triangles.reserve(3 * reservable(nf, static_cast<size_t>(end - p), 20));
  std::vector<int64_t> corners;
  for (int32_t f = 0; f < nf; ++f) {
    const int32_t k = static_cast<int32_t>(read32(big));
    if (k < 0 || static_cast<uint64_t>(k) > static_cast<size_t>(end - p) / 4) throw truncated();
    corners.clear();
    for (int32_t j = 0; j < k; ++j) corners.push_back(static_cast<int32_t>(read32(big)));
    const int32_t colors = static_cast<int32_t>(read32(big));
    if (colors < 0 || static_cast<uint64_t>(colors) > static_cast<size_t>(end - p) / 4) throw truncated();
    p += 4 * static_cast<size_t>(colors);
    sink.add(corners.data(), corners.size(), f);
  }
}

void read_off(const std::string& bytes, const std::string& label, MeshArrays& m) {
  TextScanner s(bytes.data(), bytes.data() + bytes.size());
  std::string head;
  if (!s.next_line() || !s.next_token(head)) throw std::runtime_error(label + " is empty");
  // [ST][C][N]OFF: texture coordinates, colors, normals per vertex (skipped).
  std::string prefix = head.size() >= 3 && head.compare(head.size() - 3, 3, "OFF") == 0 ? head.substr(0, head.size() - 3) : "?";
  int extra = 0;
  if (prefix.compare(0, 2, "ST") == 0) extra += 2, prefix.erase(0, 2);
  if (prefix.compare(0, 1, "C") == 0) extra += 4, prefix.erase(0, 1);
  if (prefix.compare(0, 1, "N") == 0) extra += 3, prefix.erase(0, 1);
  if (!prefix.empty())
    throw std::runtime_error(label + " is not an OFF file of 3D points (header '" + head.substr(0, 40) + "')");
  std::string token;
  std::string rest;
  while (s.next_token(token)) rest += token + " ";
  if (rest.compare(0, 7, "BINARY ") == 0) {  // the binary data starts after the header line
    read_off_binary(bytes, static_cast<size_t>(s.position() - bytes.data()), extra, label, m);
    return;
  }
  read_off_ascii(s, rest, label, m);
}

// OBJ: `v x y z` and `f a[/t[/n]] ...` (1-based, negative = relative) lines; the rest ignored.
void read_obj(const std::string& bytes, const std::string& label, MeshArrays& m) {
  TextScanner s(bytes.data(), bytes.data() + bytes.size());
  FaceSink sink{label, m};
  std::string tag, token;
  std::vector<int64_t> corners;
  int64_t faces = 0;
  while (s.next_line()) {
    if (!s.next_token(tag)) continue;
    const std::string where = label + " line " + std::to_string(s.line_number());
    if (tag == "v") {
      for (int k = 0; k < 3; ++k) m.vertices.push_back(real_token(s, where));
    } else if (tag == "f") {
      const int64_t nv = static_cast<int64_t>(m.vertices.size() / 3);
      corners.clear();
      while (s.next_token(token)) {
        int64_t idx = 0;
        const std::string index = token.substr(0, token.find('/'));
        if (!parse_index(index, idx) || idx == 0)
          throw std::runtime_error(where + ": '" + token + "' is not a vertex index");
        corners.push_back(idx < 0 ? nv + idx : idx - 1);
      }
      sink.add(corners.data(), corners.size(), faces++);
    }
  }
}

// STL (float32 by definition) through OpenMesh; a binary STL must be exactly 84 + 50 n bytes.
void read_stl(const std::string& path, const std::string& bytes, const std::string& label, MeshArrays& m) {
  const bool ascii = bytes.compare(0, 5, "solid") == 0;
  if (bytes.size() >= 84) {
    uint32_t n = 0;
    std::memcpy(&n, bytes.data() + 80, 4);
    if (!ascii && bytes.size() != 84 + 50 * static_cast<uint64_t>(n))
      throw std::runtime_error(label + ": binary STL declares " + std::to_string(n) + " triangles (" +
                               std::to_string(84 + 50 * static_cast<uint64_t>(n)) + " bytes) but has " +
                               std::to_string(bytes.size()) + " bytes");
  } else if (!ascii) {
    throw std::runtime_error(label + " is not an STL file (too short)");
  }
  SoupImporter importer;
  IO::Options options;
  if (!IO::IOManager().read(path, importer, options))
    throw std::runtime_error(label + " could not be read (malformed file?)");
  m.vertices = std::move(importer.points);
  FaceSink sink{label, m};
  std::vector<int64_t> corners;
  for (size_t f = 0; f < importer.polygons.size(); ++f) {
    corners.assign(importer.polygons[f].begin(), importer.polygons[f].end());
    sink.add(corners.data(), corners.size(), static_cast<int64_t>(f));
  }
}

void read_ply_into(const std::string& path, const std::string& bytes, const std::string& density_property,
                   const std::string& label, MeshArrays& m) {
  FaceSink sink{label, m};
  const PointTable table = read_ply_mesh(path, bytes, [&](const int64_t* c, size_t k, int64_t f) { sink.add(c, k, f); });
  for (const char* c : {"x", "y", "z"})
    if (!table.has(c)) throw std::runtime_error(label + " has no vertex property " + c);
  m.vertices.resize(3 * static_cast<size_t>(table.count));
  for (int k = 0; k < 3; ++k) {
    const std::vector<double>& col = table.at(std::string(1, "xyz"[k]));
    for (int64_t i = 0; i < table.count; ++i) m.vertices[3 * i + k] = col[i];
  }
  if (!density_property.empty()) {
    if (!table.has(density_property))
      throw std::runtime_error(label + " has no vertex property '" + density_property + "'");
    m.density = table.at(density_property);
  }
}

}  // namespace

MeshArrays read_mesh(const std::string& path, const std::string& density_property) {
  const std::string label = file_label("mesh", path);
  const std::string ext = extension_of(path);
  MeshArrays m;
  try {
    const std::string bytes = read_input_file(path, "mesh");
    if (ext != "off" && ext != "obj" && ext != "ply" && ext != "stl")
      throw std::runtime_error(label + ": unsupported format (use .off .obj .ply .stl)");
    if (!density_property.empty() && ext != "ply")
      throw std::runtime_error("--density needs a PLY mesh with a per-vertex property (got ." + ext + ")");
    if (ext == "off") read_off(bytes, label, m);
    else if (ext == "obj") read_obj(bytes, label, m);
    else if (ext == "ply") read_ply_into(path, bytes, density_property, label, m);
    else read_stl(path, bytes, label, m);
  } catch (const std::bad_alloc&) {
    throw std::runtime_error(label + ": out of memory while reading it");
  }
  const int64_t nv = static_cast<int64_t>(m.vertices.size() / 3);
  if (nv > INT32_MAX) throw std::runtime_error(label + " has too many vertices");
  for (size_t t = 0; t < m.triangles.size(); ++t)
    if (m.triangles[t] >= nv)
      throw std::runtime_error(label + ": face " + std::to_string(m.source_face[t / 3]) + " uses vertex " +
                               std::to_string(m.triangles[t]) + ", out of range [0, " + std::to_string(nv) + ")");
  return m;
}

}  // namespace capscatter_cli
