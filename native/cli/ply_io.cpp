// ply_io.cpp — PLY point tables: parsed from a file's bytes, written atomically (see ply_io.h).
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "input_file.h"
#include "ply_io.h"

namespace capscatter_cli {

namespace {

// Scalar types, resolved once per property (the per-value loop then compares no strings).
enum class Type : uint8_t { none, i8, u8, i16, u16, i32, u32, f32, f64 };

struct Property {
  std::string name;
  Type code = Type::none, count_code = Type::none;  // count_code != none: a list
  std::vector<double>* column = nullptr;            // where a vertex scalar goes
  bool face_indices = false;                        // the face list we keep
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

size_t type_size(Type t) {
  switch (t) {
    case Type::i8: case Type::u8: return 1;
    case Type::i16: case Type::u16: return 2;
    case Type::i32: case Type::u32: case Type::f32: return 4;
    case Type::f64: return 8;
    default: return 0;
  }
}

double decode(const unsigned char* b, Type t, bool swap) {
  unsigned char tmp[8];
  const size_t n = type_size(t);
  for (size_t i = 0; i < n; ++i) tmp[i] = swap ? b[n - 1 - i] : b[i];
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

struct Header {
  std::string format;
  std::vector<Element> elements;
  size_t data_offset = 0;  // first byte after "end_header\n"
};

Header parse_header(const std::string& bytes, const std::string& label) {
  if (bytes.compare(0, 4, "ply\n") != 0 && bytes.compare(0, 5, "ply\r\n") != 0)
    throw std::runtime_error(label + " is not a PLY file");
  Header h;
  size_t pos = 0;
  for (;;) {
    const size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) throw std::runtime_error(label + ": no end_header");
    std::string line = bytes.substr(pos, eol - pos);
    pos = eol + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format") {
      ls >> h.format;
    } else if (word == "element") {
      Element e;
      ls >> e.name >> e.count;
      if (!ls || e.count < 0) throw std::runtime_error(label + ": bad element line: " + line);
      h.elements.push_back(e);
    } else if (word == "property") {
      if (h.elements.empty()) throw std::runtime_error(label + ": property before element");
      Property p;
      std::string t, item;
      ls >> t;
      if (t == "list") {
        std::string count_type;
        ls >> count_type >> item >> p.name;
        p.count_code = type_code(count_type);
        if (p.count_code == Type::none || p.count_code == Type::f32 || p.count_code == Type::f64)
          throw std::runtime_error(label + ": bad list count type '" + count_type + "'");
      } else {
        item = t;
        ls >> p.name;
      }
      p.code = type_code(item);
      if (p.code == Type::none) throw std::runtime_error(label + ": unknown property type '" + item + "'");
      h.elements.back().props.push_back(p);
    } else if (word == "end_header") {
      break;
    }
  }
  h.data_offset = pos;
  if (h.format != "ascii" && h.format != "binary_little_endian" && h.format != "binary_big_endian")
    throw std::runtime_error(label + ": unsupported PLY format '" + h.format + "'");
  return h;
}

// Bytes one record of e takes at least (binary: exactly, when it has no list).
size_t min_record_bytes(const Element& e, bool ascii, bool* fixed) {
  size_t n = 0;
  *fixed = true;
  for (const auto& p : e.props) {
    if (ascii) n += 2;
    else n += type_size(p.count_code != Type::none ? p.count_code : p.code);
    if (p.count_code != Type::none) *fixed = false;
  }
  return n;
}

class Reader {
 public:
  Reader(const std::string& bytes, size_t offset, bool ascii, bool swap, const std::string& label)
      : p_(bytes.data() + offset), end_(bytes.data() + bytes.size()), ascii_(ascii), swap_(swap), label_(label) {}
  size_t remaining() const { return static_cast<size_t>(end_ - p_); }
  double value(Type type) {
    if (!ascii_) {
      const size_t n = type_size(type);
      if (remaining() < n) throw truncated();
      const double v = decode(reinterpret_cast<const unsigned char*>(p_), type, swap_);
      p_ += n;
      return v;
    }
    while (p_ < end_ && std::isspace(static_cast<unsigned char>(*p_))) ++p_;
    const char* b = p_;
    while (p_ < end_ && !std::isspace(static_cast<unsigned char>(*p_))) ++p_;
    double v = 0;  // strtod, unlike operator>>, reads "nan" and "inf"
    if (b == p_ || !parse_real(std::string(b, p_), v)) throw truncated();
    return v;
  }
  std::runtime_error truncated() const { return std::runtime_error(label_ + " is truncated or malformed"); }

 private:
  const char* p_;
  const char* end_;
  bool ascii_, swap_;
  const std::string& label_;
};

PointTable read_ply(const std::string& bytes, const std::string& label, const FaceCallback* on_face) {
  Header h = parse_header(bytes, label);
  Element* vertex = nullptr;
  for (auto& e : h.elements)
    if (e.name == "vertex" && !vertex) vertex = &e;
  if (!vertex) throw std::runtime_error(label + " has no vertex element");
  const bool ascii = h.format == "ascii";
  const size_t data = bytes.size() - h.data_offset;
  for (const auto& e : h.elements) {
    bool fixed = false;
    const size_t rec = min_record_bytes(e, ascii, &fixed);
    // (+1: the last ASCII value may end the file without a newline)
    if (rec > 0 && static_cast<uint64_t>(e.count) > (data + (ascii ? 1 : 0)) / rec)
      throw std::runtime_error(label + ": element '" + e.name + "' declares " + std::to_string(e.count) +
                               " records of at least " + std::to_string(rec) + " bytes, but only " +
                               std::to_string(data) + " bytes follow the header (truncated?)");
  }

  PointTable table;
  table.count = vertex->count;
  for (auto& p : vertex->props)
    if (p.count_code == Type::none) {
      if (table.columns.count(p.name)) throw std::runtime_error(label + ": vertex property '" + p.name + "' twice");
      table.names.push_back(p.name);
      table.columns[p.name].reserve(static_cast<size_t>(vertex->count));
    }
  for (auto& e : h.elements)
    for (auto& p : e.props) {
      if (&e == vertex && p.count_code == Type::none) p.column = &table.columns[p.name];
      p.face_indices = on_face && e.name == "face" && (p.name == "vertex_indices" || p.name == "vertex_index");
    }

  Reader in(bytes, h.data_offset, ascii, (h.format == "binary_little_endian") != host_is_little_endian(), label);
  std::vector<int64_t> corners;
  bool vertex_done = false, faces_done = on_face == nullptr;
  for (const auto& e : h.elements) {
    const bool is_face = on_face && e.name == "face";
    for (int64_t r = 0; r < e.count && !e.props.empty(); ++r) {
      for (const auto& p : e.props) {
        if (p.count_code == Type::none) {
          const double v = in.value(p.code);
          if (p.column) p.column->push_back(v);
          continue;
        }
        const double cnt = in.value(p.count_code);
        if (!(cnt >= 0 && cnt <= static_cast<double>(in.remaining()))) throw in.truncated();
        const int64_t k = static_cast<int64_t>(cnt);
        corners.clear();
        for (int64_t j = 0; j < k; ++j) {
          const double v = in.value(p.code);
          if (!p.face_indices) continue;
          if (!(v == std::floor(v) && std::fabs(v) < 9.2e18))
            throw std::runtime_error(label + ": face " + std::to_string(r) + " has vertex index " +
                                     std::to_string(v) + ", not an integer");
          corners.push_back(static_cast<int64_t>(v));
        }
        if (p.face_indices) (*on_face)(corners.data(), corners.size(), r);
      }
    }
    vertex_done |= &e == vertex;
    faces_done |= is_face;
    if (vertex_done && faces_done) break;  // nothing further is needed
  }
  return table;
}

}  // namespace

PointTable read_ply_points(const std::string& path, const std::string& role) {
  const std::string label = file_label(role, path);
  try {
    return read_ply(read_input_file(path, role), label, nullptr);
  } catch (const std::bad_alloc&) {
    throw std::runtime_error(label + ": out of memory while reading it");
  }
}

PointTable read_ply_mesh(const std::string& path, const std::string& bytes, const FaceCallback& on_face) {
  return read_ply(bytes, file_label("mesh", path), &on_face);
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
