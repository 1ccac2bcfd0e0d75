// mesh_io.cpp — mesh files through OpenMesh's readers into plain arrays.
//
// Implementation notes
//  - OpenMesh's own mesh types would re-build halfedge topology and, for non-manifold input,
//    duplicate vertices and move faces to the end; the sampler needs the triangle soup exactly
//    in file order (its output `face` indices refer to it). So we hand the readers a minimal
//    BaseImporter that records vertices and faces as they are parsed, and nothing else.
//  - Coordinates arrive as double where the reader provides them, else as float.
//  - A per-vertex `density` of a PLY file is read by our PLY point reader (same vertex order).
#include "mesh_io.h"

#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/importer/BaseImporter.hh>

#include <fstream>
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

}  // namespace

MeshArrays read_mesh(const std::string& path, const std::string& density_property) {
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw std::runtime_error("cannot open mesh '" + path + "'");
  }
  const std::string ext = extension_of(path);
  if (ext != "off" && ext != "obj" && ext != "ply" && ext != "stl")
    throw std::runtime_error("mesh '" + path + "': unsupported format (use .off .obj .ply .stl)");
  SoupImporter importer;
  IO::Options options;
  if (!IO::IOManager().read(path, importer, options))
    throw std::runtime_error("mesh '" + path + "' could not be read (malformed file?)");
  MeshArrays m;
  m.vertices = std::move(importer.points);
  const int nv = static_cast<int>(m.vertices.size() / 3);
  for (size_t f = 0; f < importer.polygons.size(); ++f) {
    const auto& poly = importer.polygons[f];
    for (size_t k = 1; k + 1 < poly.size(); ++k) {
      for (int v : {poly[0], poly[k], poly[k + 1]}) {
        if (v < 0 || v >= nv)
          throw std::runtime_error("mesh '" + path + "': face " + std::to_string(f) +
                                   " uses vertex " + std::to_string(v) + ", out of range");
        m.triangles.push_back(v);
      }
      m.source_face.push_back(static_cast<int32_t>(f));
    }
  }
  if (!density_property.empty()) {
    if (ext != "ply")
      throw std::runtime_error("--density needs a PLY mesh with a per-vertex property (got ." + ext + ")");
    const PointTable table = read_ply_points(path);
    if (!table.has(density_property))
      throw std::runtime_error("mesh '" + path + "' has no vertex property '" + density_property + "'");
    if (table.count != nv)
      throw std::runtime_error("mesh '" + path + "': vertex count mismatch reading '" + density_property + "'");
    m.density = table.at(density_property);
  }
  return m;
}

}  // namespace capscatter_cli
