#pragma once
// What the mesh readers share (read_mesh.cpp, read_ply.cpp, read_off.cpp, read_stl.cpp, read_assimp.cpp):
// whole-token number parsing, whitespace splitting, and assembling V and F from parsed coordinates and
// polygons. Not part of the library's API.
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace shape::mesh_text {

// The whole of `s` as a number; false on an empty token, trailing characters or a value out of range.
// parse_double accepts "nan" and "inf" (callers refuse non-finite coordinates with their own message).
bool parse_double(std::string_view s, double& v);
bool parse_int(std::string_view s, long long& v);

// The whitespace-separated tokens of `s` (spaces, tabs, CR, LF, vertical tab, form feed).
std::vector<std::string_view> split_whitespace(std::string_view s);

// Where the text of a text mesh file starts: after a UTF-8 byte-order mark (EF BB BF), which editors and
// Windows exporters write and which would otherwise glue itself to the first keyword, else 0. Throws
// shape::Error naming `file` when the text begins with a UTF-16 or UTF-32 byte-order mark: the readers
// parse ASCII (UTF-8) text only, and such a file would otherwise read as empty or as garbage.
std::size_t text_start(std::string_view text, const std::string& file);

// One line at a time, LF, CRLF or lone-CR terminated, counting lines from 1.
class LineReader {
 public:
  explicit LineReader(std::string_view text, std::size_t start = 0) : text_(text), pos_(start) {}
  bool next(std::string_view& line);  // false at the end of the text
  std::size_t line_number() const { return line_; }
  std::size_t position() const { return pos_; }  // byte offset just past the last line returned

 private:
  std::string_view text_;
  std::size_t pos_ = 0, line_ = 0;
};

// Coordinates and triangles as a reader collects them.
struct MeshBuilder {
  std::vector<double> xyz;  // 3 per vertex
  std::vector<int> tri;     // 3 per triangle, 0-based

  long long vertex_count() const { return static_cast<long long>(xyz.size() / 3); }
  // Fan-triangulates the polygon idx[0..n) (0-based indices, n ≥ 3).
  template <class Index>
  void add_polygon(const Index* idx, std::size_t n) {
    for (std::size_t k = 1; k + 1 < n; ++k) {
      tri.push_back(static_cast<int>(idx[0]));
      tri.push_back(static_cast<int>(idx[k]));
      tri.push_back(static_cast<int>(idx[k + 1]));
    }
  }
  // Moves the data into V (n×3) and F (m×3) and runs validate_mesh_data naming `file`.
  void finish(const std::string& file, Eigen::MatrixXd& V, Eigen::MatrixXi& F);
};

}  // namespace shape::mesh_text
