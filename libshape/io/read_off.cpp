// Strict OFF reader (Geomview's Object File Format, ASCII): the keyword line `[ST][C][N]OFF`, optionally
// followed on the same line by the counts, then `nv nf [ne]`, one vertex per line (x y z first; normals,
// colours and texture coordinates after them ignored) and one face per line (`n i1 .. in`, a colour after the
// indices ignored). `#` starts a comment. Counts are checked against the file's size before anything is
// allocated.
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

// The non-empty, comment-stripped lines of the file, with their line numbers.
class OffLines {
 public:
  OffLines(std::string_view text, std::size_t start) : lines_(text, start) {}
  bool next(std::vector<std::string_view>& tokens) {
    std::string_view line;
    while (lines_.next(line)) {
      const std::size_t hash = line.find('#');
      tokens = mesh_text::split_whitespace(hash == std::string_view::npos ? line : line.substr(0, hash));
      if (!tokens.empty()) return true;
    }
    return false;
  }
  std::size_t line_number() const { return lines_.line_number(); }
  std::size_t position() const { return lines_.position(); }

 private:
  mesh_text::LineReader lines_;
};

// True when `tok` is an OFF keyword [ST][C][N]OFF; `rest` is what follows "OFF" in the same token (Princeton's
// ModelNet files run the counts into the keyword: "OFF490 518 0").
bool off_keyword(std::string_view tok, std::string_view& rest, std::string& unsupported) {
  std::size_t i = 0;
  if (tok.substr(i, 2) == "ST") i += 2;
  if (tok.substr(i, 1) == "C") i += 1;
  if (tok.substr(i, 1) == "N") i += 1;
  if (tok.substr(i, 1) == "4" || tok.substr(i, 1) == "n") {
    unsupported = std::string(tok.substr(0, i + 1)) + "OFF (not 3-D)";
    i += 1;
  }
  if (tok.substr(i, 3) != "OFF") return false;
  rest = tok.substr(i + 3);
  return true;
}

}  // namespace

void read_off(const std::filesystem::path& path, Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  const std::string file = path.string();
  const std::string bytes = read_input_file(path);
  const auto fail = [&](std::size_t line, const std::string& what) {
    return Error("'" + file + "': line " + std::to_string(line) + ": " + what);
  };

  OffLines lines(bytes, mesh_text::text_start(bytes, file));
  std::vector<std::string_view> tok;
  if (!lines.next(tok)) throw Error("'" + file + "': cannot be read as OFF: empty file");
  std::string_view rest;
  std::string unsupported;
  if (!off_keyword(tok[0], rest, unsupported))
    throw Error("'" + file +
                "': cannot be read as OFF: the first line is not an OFF keyword ([ST][C][N]OFF)");
  if (!unsupported.empty()) throw Error("'" + file + "': unsupported OFF variant " + unsupported);
  std::vector<std::string_view> counts(tok.begin() + 1, tok.end());
  if (!rest.empty()) counts.insert(counts.begin(), rest);
  if (!counts.empty() && counts[0] == "BINARY") throw Error("'" + file + "': binary OFF is not supported");
  std::size_t counts_line = lines.line_number();
  if (counts.empty()) {
    if (!lines.next(counts)) throw Error("'" + file + "': truncated: no vertex and face counts");
    counts_line = lines.line_number();
  }
  long long nv = -1, nf = -1;
  if (counts.size() < 2 || counts.size() > 3 || !mesh_text::parse_int(counts[0], nv) ||
      !mesh_text::parse_int(counts[1], nf) || nv < 0 || nf < 0)
    throw fail(counts_line, "expected the counts 'vertices faces [edges]'");
  if (nv > std::numeric_limits<int>::max()) throw fail(counts_line, "too many vertices");
  // A vertex line holds at least "x y z" (5 characters and a newline), a face line "3 a b c".
  const std::uint64_t left = bytes.size() - lines.position() + 1;
  const std::uint64_t vertex_bytes =
      checked_bytes(static_cast<std::uint64_t>(nv), 6, left, file, "the vertex count");
  checked_bytes(static_cast<std::uint64_t>(nf), 8, left - vertex_bytes, file, "the face count");

  mesh_text::MeshBuilder mesh;
  mesh.xyz.reserve(3 * static_cast<std::size_t>(nv));
  for (long long i = 0; i < nv; ++i) {
    if (!lines.next(tok))
      throw Error("'" + file + "': truncated: the file ends after " + std::to_string(i) + " of " +
                  std::to_string(nv) + " vertices");
    if (tok.size() < 3) throw fail(lines.line_number(), "a vertex needs 3 coordinates");
    for (int c = 0; c < 3; ++c) {
      double v = 0;
      if (!mesh_text::parse_double(tok[c], v))
        throw fail(lines.line_number(), "malformed coordinate '" + std::string(tok[c]) + "'");
      mesh.xyz.push_back(v);
    }
  }
  std::vector<long long> poly;
  for (long long f = 0; f < nf; ++f) {
    if (!lines.next(tok))
      throw Error("'" + file + "': truncated: the file ends after " + std::to_string(f) + " of " +
                  std::to_string(nf) + " faces");
    long long n = 0;
    if (!mesh_text::parse_int(tok[0], n) || n < 3)
      throw fail(lines.line_number(), "a face starts with its vertex count, at least 3");
    if (static_cast<long long>(tok.size()) - 1 < n)
      throw fail(lines.line_number(), "the face lists fewer than its " + std::to_string(n) + " vertices");
    poly.resize(static_cast<std::size_t>(n));
    for (long long k = 0; k < n; ++k) {
      long long idx = -1;
      if (!mesh_text::parse_int(tok[k + 1], idx))
        throw fail(lines.line_number(), "malformed vertex index '" + std::string(tok[k + 1]) + "'");
      if (idx < 0 || idx >= nv)
        throw fail(lines.line_number(), "vertex index " + std::to_string(idx) + " out of range 0.." +
                                            std::to_string(nv - 1) + " (OFF indices are 0-based)");
      poly[static_cast<std::size_t>(k)] = idx;
    }
    mesh.add_polygon(poly.data(), poly.size());
  }
  if (lines.next(tok))
    throw fail(lines.line_number(), "content after the " + std::to_string(nf) +
                                        " faces the header declares (do the counts match the data?)");
  mesh.finish(file, V, F);
}

}  // namespace shape
