// Strict STL reader. Binary STL is an 80-byte header, a triangle count n and 50 bytes per triangle, so a
// file of exactly 84 + 50 n bytes is binary whatever its header says (many binary writers start it with
// "solid"); otherwise a file starting with "solid" is ASCII, and anything else is a binary file of the wrong
// size. Vertices are kept as the file has them, three per triangle (STL has no shared vertices).
#include <cctype>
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

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i])))
      return false;
  return true;
}

void read_binary_stl(const std::string& file, const std::string& bytes, std::uint32_t n,
                     mesh_text::MeshBuilder& mesh) {
  mesh.xyz.reserve(9 * static_cast<std::size_t>(n));
  mesh.tri.reserve(3 * static_cast<std::size_t>(n));
  for (std::uint32_t t = 0; t < n; ++t) {
    const char* p = bytes.data() + 84 + 50 * static_cast<std::size_t>(t) + 12;  // past the normal
    for (int k = 0; k < 9; ++k) {
      float v;
      std::memcpy(&v, p + 4 * k, 4);  // little-endian, as the format and the supported hosts are
      mesh.xyz.push_back(v);
    }
    const int i0 = static_cast<int>(3 * t);
    const int idx[3] = {i0, i0 + 1, i0 + 2};
    mesh.add_polygon(idx, 3);
  }
}

// ASCII: solid NAME (facet normal x y z outer loop (vertex x y z)+ endloop endfacet)* endsolid [NAME],
// repeated for several solids. Keywords are case-insensitive.
void read_ascii_stl(const std::string& file, const std::string& bytes, std::size_t start,
                    mesh_text::MeshBuilder& mesh) {
  mesh_text::LineReader lines(bytes, start);
  std::string_view line;
  const auto fail = [&](const std::string& what) {
    return Error("'" + file + "': line " + std::to_string(lines.line_number()) + ": " + what);
  };
  enum class State { Outside, InSolid, InFacet, InLoop, LoopDone } state = State::Outside;
  std::vector<int> loop;
  bool any_solid = false;
  while (lines.next(line)) {
    const auto tok = mesh_text::split_whitespace(line);
    if (tok.empty()) continue;
    const std::string_view key = tok[0];
    const auto expect = [&](State s, const char* what) {
      if (state != s)
        throw fail(std::string("unexpected '") + std::string(key) + "' (expected " + what + ")");
    };
    if (iequals(key, "solid")) {
      expect(State::Outside, "'solid'");
      state = State::InSolid;
      any_solid = true;
    } else if (iequals(key, "endsolid")) {
      expect(State::InSolid, "'facet' or 'endsolid'");
      state = State::Outside;
    } else if (iequals(key, "facet")) {
      expect(State::InSolid, "'facet' or 'endsolid'");
      state = State::InFacet;
    } else if (iequals(key, "outer")) {
      expect(State::InFacet, "'outer loop'");
      if (tok.size() != 2 || !iequals(tok[1], "loop")) throw fail("expected 'outer loop'");
      state = State::InLoop;
      loop.clear();
    } else if (iequals(key, "vertex")) {
      expect(State::InLoop, "'vertex' inside 'outer loop'");
      if (tok.size() != 4) throw fail("expected 'vertex x y z'");
      for (int c = 1; c <= 3; ++c) {
        double v = 0;
        if (!mesh_text::parse_double(tok[c], v))
          throw fail("malformed coordinate '" + std::string(tok[c]) + "'");
        mesh.xyz.push_back(v);
      }
      loop.push_back(static_cast<int>(mesh.vertex_count() - 1));
    } else if (iequals(key, "endloop")) {
      expect(State::InLoop, "'vertex' or 'endloop'");
      if (loop.size() < 3) throw fail("a facet with fewer than 3 vertices");
      mesh.add_polygon(loop.data(), loop.size());
      state = State::LoopDone;
    } else if (iequals(key, "endfacet")) {
      expect(State::LoopDone, "'endloop'");
      state = State::InSolid;
    } else {
      throw fail("unknown keyword '" + std::string(key) + "'");
    }
  }
  if (!any_solid || state != State::Outside)
    throw Error("'" + file + "': truncated: the ASCII STL ends inside a solid (no 'endsolid')");
}

}  // namespace

void read_stl(const std::filesystem::path& path, Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  const std::string file = path.string();
  const std::string bytes = read_input_file(path);
  mesh_text::MeshBuilder mesh;
  std::uint32_t n = 0;
  if (bytes.size() >= 84) std::memcpy(&n, bytes.data() + 80, 4);
  const bool binary = bytes.size() >= 84 && bytes.size() - 84 == 50 * static_cast<std::uint64_t>(n);
  // A binary file's 80-byte header is arbitrary, so the byte-order mark is looked for only when the size
  // does not make the file binary.
  const std::size_t text = binary ? 0 : mesh_text::text_start(bytes, file);
  const auto head = mesh_text::split_whitespace(std::string_view(bytes).substr(text, 512));
  const std::string_view start = head.empty() ? std::string_view() : head[0];
  if (binary &&
      3 * static_cast<std::uint64_t>(n) > static_cast<std::uint64_t>(std::numeric_limits<int>::max()))
    throw Error("'" + file + "': too many triangles (" + std::to_string(n) + ")");
  if (binary) {
    read_binary_stl(file, bytes, n, mesh);
  } else if (iequals(start, "solid")) {
    read_ascii_stl(file, bytes, text, mesh);
  } else if (bytes.size() < 84) {
    throw Error("'" + file + "': cannot be read as STL: " + std::to_string(bytes.size()) +
                " bytes, shorter than a binary STL header, and not ASCII ('solid ...')");
  } else {
    throw Error("'" + file + "': truncated: a binary STL of " + std::to_string(n) +
                " triangles has 84 + 50 × " + std::to_string(n) + " bytes, but the file holds " +
                std::to_string(bytes.size()) + " (and it is not ASCII: it does not begin with 'solid')");
  }
  mesh.finish(file, V, F);
}

}  // namespace shape
