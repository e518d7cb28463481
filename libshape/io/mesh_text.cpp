#include "libshape/io/mesh_text.h"

#include <charconv>
#include <cmath>
#include <limits>
#include <utility>

#include "libshape/core/error.h"
#include "libshape/io/read_mesh.h"

namespace shape::mesh_text {

namespace {
bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }
}  // namespace

bool parse_double(std::string_view s, double& v) {
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  if (s.empty() || s[0] == '+') return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

bool parse_int(std::string_view s, long long& v) {
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  if (s.empty() || s[0] == '+') return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

std::vector<std::string_view> split_whitespace(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && is_space(s[i])) ++i;
    const std::size_t start = i;
    while (i < s.size() && !is_space(s[i])) ++i;
    if (i > start) out.push_back(s.substr(start, i - start));
  }
  return out;
}

std::size_t text_start(std::string_view text, const std::string& file) {
  const auto begins = [&](std::string_view mark) { return text.substr(0, mark.size()) == mark; };
  using namespace std::string_view_literals;
  // UTF-32 LE begins with UTF-16 LE's mark, so it is tested first.
  for (const auto& [mark, name] : {std::pair{"\xFF\xFE\0\0"sv, "UTF-32"}, std::pair{"\0\0\xFE\xFF"sv, "UTF-32"},
                                   std::pair{"\xFF\xFE"sv, "UTF-16"}, std::pair{"\xFE\xFF"sv, "UTF-16"}})
    if (begins(mark))
      throw Error("'" + file + "': " + name +
                  " text (it begins with a byte-order mark); save it as ASCII or UTF-8 to read it");
  return begins("\xEF\xBB\xBF"sv) ? 3 : 0;
}

bool LineReader::next(std::string_view& line) {
  if (pos_ >= text_.size()) return false;
  std::size_t end = pos_;
  while (end < text_.size() && text_[end] != '\n' && text_[end] != '\r') ++end;
  line = text_.substr(pos_, end - pos_);
  if (end < text_.size() && text_[end] == '\r') {
    ++end;
    if (end < text_.size() && text_[end] == '\n') ++end;
  } else if (end < text_.size()) {
    ++end;  // '\n'
  }
  pos_ = end;
  ++line_;
  return true;
}

void MeshBuilder::finish(const std::string& file, Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  V.resize(static_cast<Eigen::Index>(xyz.size() / 3), 3);
  for (std::size_t i = 0; i < xyz.size(); ++i)
    V(static_cast<Eigen::Index>(i / 3), static_cast<Eigen::Index>(i % 3)) = xyz[i];
  F.resize(static_cast<Eigen::Index>(tri.size() / 3), 3);
  for (std::size_t i = 0; i < tri.size(); ++i)
    F(static_cast<Eigen::Index>(i / 3), static_cast<Eigen::Index>(i % 3)) = tri[i];
  xyz.clear();
  tri.clear();
  validate_mesh_data(V, F, file);
}

}  // namespace shape::mesh_text
