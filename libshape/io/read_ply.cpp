// Strict PLY reader (ASCII, binary little- and big-endian). The header is parsed first and every element
// count checked against the bytes after it (io/input_file.h) before anything is allocated, so a corrupt or
// truncated file is refused at once rather than read for minutes or handed to a third-party parser.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "libshape/core/error.h"
#include "libshape/io/input_file.h"
#include "libshape/io/mesh_text.h"
#include "libshape/io/read_mesh.h"

namespace shape {
namespace {

using mesh_text::split_whitespace;

enum class Scalar { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

bool scalar_of(std::string_view name, Scalar& s) {
  static const std::pair<const char*, Scalar> names[] = {
      {"char", Scalar::Int8},      {"int8", Scalar::Int8},       {"uchar", Scalar::UInt8},
      {"uint8", Scalar::UInt8},    {"short", Scalar::Int16},     {"int16", Scalar::Int16},
      {"ushort", Scalar::UInt16},  {"uint16", Scalar::UInt16},   {"int", Scalar::Int32},
      {"int32", Scalar::Int32},    {"uint", Scalar::UInt32},     {"uint32", Scalar::UInt32},
      {"float", Scalar::Float32},  {"float32", Scalar::Float32}, {"double", Scalar::Float64},
      {"float64", Scalar::Float64}};
  for (const auto& [n, t] : names)
    if (name == n) return s = t, true;
  return false;
}

std::size_t bytes_of(Scalar s) {
  switch (s) {
    case Scalar::Int8:
    case Scalar::UInt8:
      return 1;
    case Scalar::Int16:
    case Scalar::UInt16:
      return 2;
    case Scalar::Int32:
    case Scalar::UInt32:
    case Scalar::Float32:
      return 4;
    case Scalar::Float64:
      return 8;
  }
  return 0;
}

bool is_integer(Scalar s) { return s != Scalar::Float32 && s != Scalar::Float64; }

struct Property {
  std::string name;
  Scalar type = Scalar::Float32;
  bool list = false;
  Scalar count_type = Scalar::UInt8;  // for lists
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> props;
};

enum class Format { Ascii, BinaryLittle, BinaryBig };

// Reads values of the body, ASCII or binary, with every read bounds-checked.
class BodyReader {
 public:
  BodyReader(const std::string& file, std::string_view body, Format format)
      : file_(file), body_(body), format_(format) {}

  double number(Scalar type, const std::string& what) {
    if (format_ == Format::Ascii) {
      const std::string_view tok = token(what);
      if (is_integer(type)) {
        long long v = 0;
        if (!mesh_text::parse_int(tok, v)) fail(what + ": '" + std::string(tok) + "' is not an integer");
        return static_cast<double>(v);
      }
      double v = 0;
      if (!mesh_text::parse_double(tok, v)) fail(what + ": '" + std::string(tok) + "' is not a number");
      return v;
    }
    const std::size_t n = bytes_of(type);
    if (body_.size() - pos_ < n) fail("truncated: the data ends inside " + what);
    unsigned char b[8];
    std::memcpy(b, body_.data() + pos_, n);
    pos_ += n;
    if (format_ == Format::BinaryBig) std::reverse(b, b + n);  // the supported hosts are little-endian
    switch (type) {
      case Scalar::Int8:
        return static_cast<std::int8_t>(b[0]);
      case Scalar::UInt8:
        return b[0];
      case Scalar::Int16: {
        std::int16_t v;
        std::memcpy(&v, b, 2);
        return v;
      }
      case Scalar::UInt16: {
        std::uint16_t v;
        std::memcpy(&v, b, 2);
        return v;
      }
      case Scalar::Int32: {
        std::int32_t v;
        std::memcpy(&v, b, 4);
        return v;
      }
      case Scalar::UInt32: {
        std::uint32_t v;
        std::memcpy(&v, b, 4);
        return v;
      }
      case Scalar::Float32: {
        float v;
        std::memcpy(&v, b, 4);
        return v;
      }
      case Scalar::Float64: {
        double v;
        std::memcpy(&v, b, 8);
        return v;
      }
    }
    return 0;
  }

  // A list's length, checked against what is left so that a corrupt count cannot make us loop or allocate.
  std::size_t list_length(const Property& p, const std::string& what) {
    const double n = number(p.count_type, what + " list length");
    if (n < 0) fail(what + ": negative list length");
    const std::uint64_t min_item = format_ == Format::Ascii ? 2 : bytes_of(p.type);
    const std::uint64_t slack = format_ == Format::Ascii ? 1 : 0;  // the file's last value may end it
    checked_bytes(static_cast<std::uint64_t>(n), min_item, remaining() + slack, file_, what + "'s list");
    return static_cast<std::size_t>(n);
  }

  std::uint64_t remaining() const { return body_.size() - pos_; }

  // Whatever follows the last element must be whitespace (ASCII) or nothing (binary).
  void expect_end() {
    if (format_ == Format::Ascii) {
      while (pos_ < body_.size() &&
             std::string_view(" \t\r\n\v\f").find(body_[pos_]) != std::string_view::npos)
        ++pos_;
    }
    if (pos_ != body_.size())
      fail(std::to_string(body_.size() - pos_) +
           " bytes after the last element its header declares (do the element counts match the data?)");
  }

  [[noreturn]] void fail(const std::string& what) const { throw Error("'" + file_ + "': " + what); }

 private:
  std::string_view token(const std::string& what) {
    while (pos_ < body_.size() && std::string_view(" \t\r\n\v\f").find(body_[pos_]) != std::string_view::npos)
      ++pos_;
    const std::size_t start = pos_;
    while (pos_ < body_.size() && std::string_view(" \t\r\n\v\f").find(body_[pos_]) == std::string_view::npos)
      ++pos_;
    if (pos_ == start) fail("truncated: the data ends before " + what);
    return body_.substr(start, pos_ - start);
  }

  const std::string& file_;
  std::string_view body_;
  Format format_;
  std::size_t pos_ = 0;
};

}  // namespace

void read_ply(const std::filesystem::path& path, Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  const std::string file = path.string();
  const std::string bytes = read_input_file(path);
  const auto fail = [&](const std::string& what) -> Error { return Error("'" + file + "': " + what); };
  const auto not_ply = [&](const std::string& why) { return fail("cannot be read as PLY: " + why); };

  mesh_text::LineReader lines(bytes, mesh_text::text_start(bytes, file));
  std::string_view line;
  if (!lines.next(line) || split_whitespace(line) != std::vector<std::string_view>{"ply"})
    throw not_ply("the first line is not 'ply'");
  Format format = Format::Ascii;
  bool have_format = false, ended = false;
  std::vector<Element> elements;
  while (lines.next(line)) {
    const auto tok = split_whitespace(line);
    const std::string where = "header line " + std::to_string(lines.line_number());
    if (tok.empty()) continue;
    const std::string_view key = tok[0];
    if (key == "end_header") {
      ended = true;
      break;
    }
    if (key == "comment" || key == "obj_info") continue;
    if (key == "format") {
      if (tok.size() != 3 || tok[2] != "1.0") throw not_ply(where + ": expected 'format <type> 1.0'");
      if (tok[1] == "ascii")
        format = Format::Ascii;
      else if (tok[1] == "binary_little_endian")
        format = Format::BinaryLittle;
      else if (tok[1] == "binary_big_endian")
        format = Format::BinaryBig;
      else
        throw not_ply(where + ": unknown format '" + std::string(tok[1]) + "'");
      have_format = true;
    } else if (key == "element") {
      long long count = -1;
      if (tok.size() != 3 || !mesh_text::parse_int(tok[2], count) || count < 0)
        throw not_ply(where + ": expected 'element <name> <count ≥ 0>'");
      elements.push_back({std::string(tok[1]), static_cast<std::uint64_t>(count), {}});
    } else if (key == "property") {
      if (elements.empty()) throw not_ply(where + ": a property before any element");
      Property p;
      bool ok = false;
      if (tok.size() == 5 && tok[1] == "list") {
        p.list = true;
        p.name = tok[4];
        ok = scalar_of(tok[2], p.count_type) && scalar_of(tok[3], p.type) && is_integer(p.count_type);
      } else if (tok.size() == 3) {
        p.name = tok[2];
        ok = scalar_of(tok[1], p.type);
      }
      if (!ok)
        throw not_ply(where +
                      ": expected 'property <type> <name>' or 'property list <int type> <type> <name>'");
      elements.back().props.push_back(p);
    } else {
      throw not_ply(where + ": unknown keyword '" + std::string(key) + "'");
    }
  }
  if (!ended) throw not_ply("the header has no end_header line");
  if (!have_format) throw not_ply("the header has no format line");

  const std::string_view body = std::string_view(bytes).substr(lines.position());
  // Each element needs at least its fixed-size properties (binary), or one character and one separator per
  // value (ASCII; the last value of the file may lack its separator).
  std::uint64_t left = body.size() + (format == Format::Ascii ? 1 : 0);
  for (const Element& e : elements) {
    // An element without properties takes no bytes, so nothing would bound its count.
    if (e.props.empty() && e.count > 0) throw not_ply("element '" + e.name + "' has no properties");
    std::uint64_t min_bytes = 0;
    for (const Property& p : e.props)
      min_bytes += format == Format::Ascii ? 2 : bytes_of(p.list ? p.count_type : p.type);
    left -= checked_bytes(e.count, min_bytes, left, file, "element '" + e.name + "'");
  }

  const Element* vertex_el = nullptr;
  for (const Element& e : elements)
    if (e.name == "vertex") {
      if (vertex_el) throw not_ply("two vertex elements");
      vertex_el = &e;
    }
  const std::uint64_t num_vertices = vertex_el ? vertex_el->count : 0;
  if (num_vertices > static_cast<std::uint64_t>(std::numeric_limits<int>::max()))
    throw fail("too many vertices (" + std::to_string(num_vertices) + ")");

  mesh_text::MeshBuilder mesh;
  BodyReader in(file, body, format);
  std::vector<long long> poly;
  for (const Element& e : elements) {
    const bool is_vertex = &e == vertex_el, is_face = e.name == "face";
    int coord[3] = {-1, -1, -1}, indices = -1;
    for (int k = 0; k < static_cast<int>(e.props.size()); ++k) {
      const Property& p = e.props[k];
      if (is_vertex && !p.list && p.name.size() == 1 && p.name[0] >= 'x' && p.name[0] <= 'z')
        coord[p.name[0] - 'x'] = k;
      if (is_face && p.list && (p.name == "vertex_indices" || p.name == "vertex_index")) indices = k;
    }
    if (is_vertex && (coord[0] < 0 || coord[1] < 0 || coord[2] < 0))
      throw fail("the vertex element lacks an x, y or z property");
    if (is_face && indices < 0) throw fail("the face element has no 'vertex_indices' list");
    if (is_vertex) mesh.xyz.reserve(3 * e.count);
    for (std::uint64_t i = 0; i < e.count; ++i) {
      const std::string what = e.name + " " + std::to_string(i + 1);
      double xyz[3] = {0, 0, 0};
      for (int k = 0; k < static_cast<int>(e.props.size()); ++k) {
        const Property& p = e.props[k];
        if (!p.list) {
          const double v = in.number(p.type, what);
          for (int c = 0; c < 3; ++c)
            if (coord[c] == k) xyz[c] = v;
          continue;
        }
        const std::size_t n = in.list_length(p, what);
        if (k != indices) {
          for (std::size_t j = 0; j < n; ++j) in.number(p.type, what);
          continue;
        }
        if (n < 3) throw fail("face " + std::to_string(i + 1) + " has fewer than 3 vertices");
        if (!is_integer(p.type)) throw fail("face indices must be integers");
        poly.resize(n);
        for (std::size_t j = 0; j < n; ++j) {
          const double idx = in.number(p.type, what);
          if (idx < 0 || idx >= static_cast<double>(num_vertices))
            throw fail("face " + std::to_string(i + 1) + " refers to vertex " +
                       std::to_string(static_cast<long long>(idx)) + " (0-based) but there are only " +
                       std::to_string(num_vertices) + " vertices");
          poly[j] = static_cast<long long>(idx);
        }
        mesh.add_polygon(poly.data(), n);
      }
      if (is_vertex) mesh.xyz.insert(mesh.xyz.end(), xyz, xyz + 3);
    }
  }
  in.expect_end();
  mesh.finish(file, V, F);
}

}  // namespace shape
