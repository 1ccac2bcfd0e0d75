// ply_io.cpp — PLY point tables (see ply_io.h).
#include "ply_io.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace capscatter_cli {

namespace {

// Scalar types, resolved once per property (the per-value loop then compares no strings).
enum class Type : uint8_t { none, i8, u8, i16, u16, i32, u32, f32, f64 };

struct Property {
  std::string name;
  std::string type;        // scalar type, or the item type of a list
  std::string count_type;  // non-empty for list properties
  Type code = Type::none, count_code = Type::none;
  std::vector<double>* column = nullptr;  // where a vertex scalar goes
  bool face_indices = false;              // the face list we keep
};
struct Element {
  std::string name;
  int64_t count = 0;
  std::vector<Property> props;
};

Type type_code(const std::string& t) {
  if (t == "char" || t == "int8") return Type::i8;
  if (t == "uchar" || t == "uint8") return Type::u8;
  if (t == "short" || t == "int16") return Type::i16;
  if (t == "ushort" || t == "uint16") return Type::u16;
  if (t == "int" || t == "int32") return Type::i32;
  if (t == "uint" || t == "uint32") return Type::u32;
  if (t == "float" || t == "float32") return Type::f32;
  if (t == "double" || t == "float64") return Type::f64;
  return Type::none;
}

int type_size(Type t) {
  switch (t) {
    case Type::i8: case Type::u8: return 1;
    case Type::i16: case Type::u16: return 2;
    case Type::i32: case Type::u32: case Type::f32: return 4;
    case Type::f64: return 8;
    default: return 0;
  }
}
int type_size(const std::string& t) { return type_size(type_code(t)); }

double decode(const unsigned char* b, Type t, bool swap) {
  unsigned char tmp[8];
  const int n = type_size(t);
  for (int i = 0; i < n; ++i) tmp[i] = swap ? b[n - 1 - i] : b[i];
  switch (t) {
    case Type::i8: { int8_t v; std::memcpy(&v, tmp, 1); return v; }
    case Type::u8: { uint8_t v; std::memcpy(&v, tmp, 1); return v; }
    case Type::i16: { int16_t v; std::memcpy(&v, tmp, 2); return v; }
    case Type::u16: { uint16_t v; std::memcpy(&v, tmp, 2); return v; }
    case Type::i32: { int32_t v; std::memcpy(&v, tmp, 4); return v; }
    case Type::u32: { uint32_t v; std::memcpy(&v, tmp, 4); return v; }
    case Type::f32: { float v; std::memcpy(&v, tmp, 4); return v; }
    default: { double v; std::memcpy(&v, tmp, 8); return v; }
  }
}

bool host_is_little_endian() {
  const uint16_t one = 1;
  unsigned char b;
  std::memcpy(&b, &one, 1);
  return b == 1;
}

}  // namespace

namespace {

// Parse a PLY: the vertex element's scalar columns, and (if faces != nullptr) the polygons of the
// face element's `vertex_indices` (or `vertex_index`) list.
PointTable read_ply(const std::string& path, std::vector<std::vector<int64_t>>* faces) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open '" + path + "'");
  std::string line;
  if (!std::getline(in, line) || line.substr(0, 3) != "ply")
    throw std::runtime_error("'" + path + "' is not a PLY file");
  std::string format;
  std::vector<Element> elements;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format") {
      ls >> format;
    } else if (word == "element") {
      Element e;
      ls >> e.name >> e.count;
      if (!ls || e.count < 0) throw std::runtime_error("'" + path + "': bad element line: " + line);
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty()) throw std::runtime_error("'" + path + "': property before element");
      Property p;
      std::string t;
      ls >> t;
      if (t == "list") {
        ls >> p.count_type >> p.type >> p.name;
        if (!type_size(p.count_type)) throw std::runtime_error("'" + path + "': bad list type");
      } else {
        p.type = t;
        ls >> p.name;
      }
      if (!type_size(p.type)) throw std::runtime_error("'" + path + "': unknown property type '" + p.type + "'");
      elements.back().props.push_back(p);
    } else if (word == "end_header") {
      break;
    }
  }
  if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian")
    throw std::runtime_error("'" + path + "': unsupported PLY format '" + format + "'");
  const Element* vertex = nullptr;
  for (const auto& e : elements)
    if (e.name == "vertex") vertex = &e;
  if (!vertex) throw std::runtime_error("'" + path + "' has no vertex element");

  PointTable table;
  table.count = vertex->count;
  for (const auto& p : vertex->props)
    if (p.count_type.empty()) {
      table.names.push_back(p.name);
      table.columns[p.name].resize(vertex->count);
    }
  for (auto& e : elements)
    for (auto& p : e.props) {
      p.code = type_code(p.type);
      p.count_code = type_code(p.count_type);
      if (&e == vertex && p.count_type.empty()) p.column = &table.columns[p.name];
      p.face_indices = faces && e.name == "face" && (p.name == "vertex_indices" || p.name == "vertex_index");
    }

  const bool ascii = format == "ascii";
  const bool swap = (format == "binary_little_endian") != host_is_little_endian();
  auto truncated = [&] { return std::runtime_error("'" + path + "' is truncated or malformed"); };
  auto read_binary = [&](Type type) {
    unsigned char buf[8];
    if (!in.read(reinterpret_cast<char*>(buf), type_size(type))) throw truncated();
    return decode(buf, type, swap);
  };
  auto read_ascii = [&]() {
    std::string token;  // strtod, unlike operator>>, reads "nan" and "inf"
    if (!(in >> token)) throw truncated();
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0') throw truncated();
    return v;
  };
  bool vertex_done = false, faces_done = faces == nullptr;
  for (const auto& e : elements) {
    const bool is_face = faces && e.name == "face";
    for (int64_t r = 0; r < e.count; ++r) {
      for (const auto& p : e.props) {
        if (p.count_code != Type::none) {
          const double cnt = ascii ? read_ascii() : read_binary(p.count_code);
          if (!(cnt >= 0 && cnt <= 1e7)) throw truncated();
          const bool keep = p.face_indices;
          if (keep) faces->emplace_back();
          for (int64_t k = 0; k < static_cast<int64_t>(cnt); ++k) {
            const double v = ascii ? read_ascii() : read_binary(p.code);
            if (keep) faces->back().push_back(static_cast<int64_t>(v));
          }
          continue;
        }
        const double v = ascii ? read_ascii() : read_binary(p.code);
        if (p.column) (*p.column)[r] = v;
      }
    }
    vertex_done |= &e == vertex;
    faces_done |= is_face;
    if (vertex_done && faces_done) break;  // nothing further is needed
  }
  return table;
}

}  // namespace

PointTable read_ply_points(const std::string& path) { return read_ply(path, nullptr); }

PointTable read_ply_mesh(const std::string& path, std::vector<std::vector<int64_t>>& faces) {
  faces.clear();
  return read_ply(path, &faces);
}

namespace {

void rename_or_throw(const std::string& tmp, const std::string& path) {
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot write '" + path + "'");
  }
}

}  // namespace

void write_ply_points(const std::string& path, const std::vector<PlyColumn>& columns) {
  if (columns.empty()) throw std::runtime_error("no columns to write");
  const size_t count = columns[0].values.size();
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment written by capscatter\n"
         << "element vertex " << count << "\n";
  for (const auto& c : columns) {
    if (c.values.size() != count) throw std::runtime_error("column '" + c.name + "' has a different length");
    header << "property " << c.type << " " << c.name << "\n";
  }
  header << "end_header\n";
  std::string body = header.str();
  const bool le = host_is_little_endian();
  for (size_t r = 0; r < count; ++r) {
    for (const auto& c : columns) {
      unsigned char b[8];
      int n = 0;
      const double v = c.values[r];
      if (c.type == "double") { std::memcpy(b, &v, 8); n = 8; }
      else if (c.type == "float") { const float f = static_cast<float>(v); std::memcpy(b, &f, 4); n = 4; }
      else if (c.type == "int") { const int32_t i = static_cast<int32_t>(v); std::memcpy(b, &i, 4); n = 4; }
      else if (c.type == "uchar") { b[0] = static_cast<uint8_t>(v); n = 1; }
      else throw std::runtime_error("unsupported column type '" + c.type + "'");
      if (!le) for (int i = 0; i < n / 2; ++i) std::swap(b[i], b[n - 1 - i]);
      body.append(reinterpret_cast<const char*>(b), n);
    }
  }
  write_text_file_atomic(path, body);
}

void write_text_file_atomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp-capscatter";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write '" + path + "'");
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.flush();
    if (!out) {
      out.close();
      std::remove(tmp.c_str());
      throw std::runtime_error("cannot write '" + path + "' (disk full?)");
    }
  }
  rename_or_throw(tmp, path);
}

}  // namespace capscatter_cli
