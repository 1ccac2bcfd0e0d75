// mesh_io.cpp — mesh files through OpenMesh's readers into plain arrays.
//
// Implementation notes
//  - Exactness first: OpenMesh 9's OFF/OBJ/PLY readers hand coordinates over as float32 (1e-8
//    relative error in the cell masses against the file's decimal values) and stop at "nan"
//    with a misleading error. ASCII OFF, OBJ and PLY (ASCII/binary) are therefore parsed here in
//    double precision (strtod: NaN and inf reach the library's validation and get a clear
//    message). STL stores float32 by definition and goes through OpenMesh, as does any OFF
//    variant we do not parse (binary OFF).
//  - OpenMesh's own mesh types would re-build halfedge topology and, for non-manifold input,
//    duplicate vertices and move faces to the end; the sampler needs the triangle soup exactly
//    in file order (its output `face` indices refer to it). So OpenMesh's readers get a minimal
//    BaseImporter that records vertices and faces as they are parsed, and nothing else.
//  - A per-vertex `density` of a PLY file is one of its vertex columns.
#include "mesh_io.h"

#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/importer/BaseImporter.hh>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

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
  std::string ext = dot == std::string::npos ? "" : path.substr(dot + 1);
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

double to_double(const std::string& token, const std::string& where) {
  char* end = nullptr;
  const double v = std::strtod(token.c_str(), &end);
  if (token.empty() || *end != '\0') throw std::runtime_error(where + ": '" + token + "' is not a number");
  return v;
}

int64_t to_index(const std::string& token, const std::string& where) {
  char* end = nullptr;
  const long long v = std::strtoll(token.c_str(), &end, 10);
  if (token.empty() || (*end != '\0' && *end != '/'))
    throw std::runtime_error(where + ": '" + token + "' is not a vertex index");
  return v;
}

// ASCII OFF (OFF, COFF, NOFF, ... headers; '#' comments; extra per-vertex/face columns ignored).
// Returns false for a binary OFF, which is left to OpenMesh.
bool read_off_ascii(const std::string& path, std::vector<double>& V, std::vector<std::vector<int64_t>>& P) {
  std::ifstream in(path);
  std::string line;
  auto next_line = [&](std::istringstream& ls) {
    while (std::getline(in, line)) {
      const auto hash = line.find('#');
      if (hash != std::string::npos) line.resize(hash);
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      ls.clear();
      ls.str(line);
      return true;
    }
    return false;
  };
  std::istringstream ls;
  if (!next_line(ls)) throw std::runtime_error("mesh '" + path + "' is empty");
  std::string head;
  ls >> head;
  if (head.size() < 3 || head.substr(head.size() - 3) != "OFF")
    throw std::runtime_error("mesh '" + path + "' is not an OFF file (no OFF header)");
  std::string rest;
  if (ls >> rest && rest == "BINARY") return false;
  int64_t nv = -1, nf = -1;
  std::istringstream counts(rest.empty() ? "" : rest + " " + std::string(std::istreambuf_iterator<char>(ls), {}));
  if (!(counts >> nv >> nf)) {
    if (!next_line(ls) || !(ls >> nv >> nf)) throw std::runtime_error("mesh '" + path + "': bad OFF counts");
  }
  if (nv < 0 || nf < 0) throw std::runtime_error("mesh '" + path + "': bad OFF counts");
  V.reserve(3 * nv);
  for (int64_t i = 0; i < nv; ++i) {
    std::string t[3];
    if (!next_line(ls) || !(ls >> t[0] >> t[1] >> t[2]))
      throw std::runtime_error("mesh '" + path + "': truncated at vertex " + std::to_string(i));
    for (auto& s : t) V.push_back(to_double(s, "mesh '" + path + "' vertex " + std::to_string(i)));
  }
  for (int64_t f = 0; f < nf; ++f) {
    int64_t k = 0;
    if (!next_line(ls) || !(ls >> k) || k < 0)
      throw std::runtime_error("mesh '" + path + "': truncated at face " + std::to_string(f));
    std::vector<int64_t> poly(k);
    for (auto& v : poly)
      if (!(ls >> v)) throw std::runtime_error("mesh '" + path + "': bad face " + std::to_string(f));
    P.push_back(std::move(poly));
  }
  return true;
}

// OBJ: `v x y z` and `f a[/t[/n]] ...` (1-based, negative = relative) lines; the rest ignored.
void read_obj(const std::string& path, std::vector<double>& V, std::vector<std::vector<int64_t>>& P) {
  std::ifstream in(path);
  std::string line;
  int64_t lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    std::istringstream ls(line);
    std::string tag;
    ls >> tag;
    const std::string where = "mesh '" + path + "' line " + std::to_string(lineno);
    if (tag == "v") {
      std::string t[3];
      if (!(ls >> t[0] >> t[1] >> t[2])) throw std::runtime_error(where + ": bad vertex");
      for (auto& s : t) V.push_back(to_double(s, where));
    } else if (tag == "f") {
      std::vector<int64_t> poly;
      std::string tok;
      const int64_t nv = static_cast<int64_t>(V.size() / 3);
      while (ls >> tok) {
        const int64_t idx = to_index(tok, where);
        poly.push_back(idx < 0 ? nv + idx : idx - 1);
      }
      P.push_back(std::move(poly));
    }
  }
}

}  // namespace

MeshArrays read_mesh(const std::string& path, const std::string& density_property) {
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw std::runtime_error("cannot open mesh '" + path + "'");
  }
  const std::string ext = extension_of(path);
  if (ext != "off" && ext != "obj" && ext != "ply" && ext != "stl")
    throw std::runtime_error("mesh '" + path + "': unsupported format (use .off .obj .ply .stl)");
  std::vector<double> V;
  std::vector<std::vector<int64_t>> P;
  std::vector<double> density;
  bool parsed = false;
  if (ext == "off") {
    parsed = read_off_ascii(path, V, P);
  } else if (ext == "obj") {
    read_obj(path, V, P);
    parsed = true;
  } else if (ext == "ply") {
    const PointTable table = read_ply_mesh(path, P);
    for (const char* c : {"x", "y", "z"})
      if (!table.has(c)) throw std::runtime_error("mesh '" + path + "' has no vertex property " + c);
    V.resize(3 * table.count);
    for (int64_t i = 0; i < table.count; ++i)
      for (int k = 0; k < 3; ++k) V[3 * i + k] = table.at(std::string(1, "xyz"[k]))[i];
    if (!density_property.empty()) {
      if (!table.has(density_property))
        throw std::runtime_error("mesh '" + path + "' has no vertex property '" + density_property + "'");
      density = table.at(density_property);
    }
    parsed = true;
  }
  if (!parsed) {  // STL, binary OFF: OpenMesh
    SoupImporter importer;
    IO::Options options;
    if (!IO::IOManager().read(path, importer, options))
      throw std::runtime_error("mesh '" + path + "' could not be read (malformed file?)");
    V = std::move(importer.points);
    for (auto& poly : importer.polygons) P.emplace_back(poly.begin(), poly.end());
  }
  if (!density_property.empty() && ext != "ply")
    throw std::runtime_error("--density needs a PLY mesh with a per-vertex property (got ." + ext + ")");

  MeshArrays m;
  m.vertices = std::move(V);
  m.density = std::move(density);
  const int64_t nv = static_cast<int64_t>(m.vertices.size() / 3);
  if (nv > INT32_MAX) throw std::runtime_error("mesh '" + path + "' has too many vertices");
  for (size_t f = 0; f < P.size(); ++f) {
    const auto& poly = P[f];
    for (size_t k = 1; k + 1 < poly.size(); ++k) {
      for (int64_t v : {poly[0], poly[k], poly[k + 1]}) {
        if (v < 0 || v >= nv)
          throw std::runtime_error("mesh '" + path + "': face " + std::to_string(f) + " uses vertex " +
                                   std::to_string(v) + ", out of range [0, " + std::to_string(nv) + ")");
        m.triangles.push_back(static_cast<int32_t>(v));
      }
      m.source_face.push_back(static_cast<int32_t>(f));
    }
  }
  return m;
}

}  // namespace capscatter_cli
