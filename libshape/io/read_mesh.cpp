#include "libshape/io/read_mesh.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "libshape/core/error.h"
#include "libshape/io/mesh_files.h"
#include "libshape/io/mesh_text.h"

namespace shape {
namespace {

namespace fs = std::filesystem;

void require_readable(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error("'" + path.string() + "': no such file");
  if (fs::is_directory(path, ec)) throw Error("'" + path.string() + "': is a folder, not a mesh file");
  std::ifstream probe(path, std::ios::binary);
  if (!probe) throw Error("'" + path.string() + "': cannot be opened for reading");
}

}  // namespace

void validate_mesh_data(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const std::string& what) {
  if (V.rows() == 0) throw Error("'" + what + "': empty mesh (no vertices)");
  if (F.rows() == 0) throw Error("'" + what + "': empty mesh (no faces)");
  if (V.cols() != 3) throw Error("'" + what + "': vertices must have 3 coordinates");
  if (F.cols() != 3) throw Error("'" + what + "': faces must be triangles");
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(V(i, c)))
        throw Error("'" + what + "': vertex " + std::to_string(i + 1) +
                    " has a non-finite coordinate (NaN or inf)");
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      if (F(f, c) < 0 || F(f, c) >= V.rows())
        throw Error("'" + what + "': face " + std::to_string(f + 1) + " refers to vertex " +
                    std::to_string(F(f, c) + 1) + " but there are only " + std::to_string(V.rows()) +
                    " vertices");
  if ((V.colwise().maxCoeff() - V.colwise().minCoeff()).maxCoeff() == 0)
    throw Error("'" + what + "': degenerate mesh (all " + std::to_string(V.rows()) +
                " vertices at one point)");
  bool any_area = false;
  for (Eigen::Index f = 0; f < F.rows() && !any_area; ++f) {
    const Eigen::Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    any_area = (b - a).cross(c - a).squaredNorm() > 0;
  }
  if (!any_area)
    throw Error("'" + what + "': degenerate mesh (every one of its " + std::to_string(F.rows()) +
                " faces has zero area)");
}

void read_apollo_json(const fs::path& path, Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  require_readable(path);
  std::ifstream in(path);
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw Error("'" + path.string() + "': malformed JSON (" + std::string(e.what()) + ")");
  }
  if (!j.is_object() || !j.contains("vertices") || !j.contains("faces"))
    throw Error("'" + path.string() +
                "': not an ApolloCar3D model (needs the keys \"vertices\" and \"faces\")");
  const auto& jv = j["vertices"];
  const auto& jf = j["faces"];
  if (!jv.is_array() || !jf.is_array())
    throw Error("'" + path.string() + "': \"vertices\" and \"faces\" must be arrays");
  mesh_text::MeshBuilder mesh;
  std::vector<double>& xyz = mesh.xyz;
  xyz.reserve(jv.size() * 3);
  for (size_t i = 0; i < jv.size(); ++i) {
    const auto& p = jv[i];
    if (!p.is_array() || p.size() != 3)
      throw Error("'" + path.string() + "': vertex " + std::to_string(i + 1) + " is not [x, y, z]");
    for (const auto& c : p) {
      // JSON has no NaN literal; nlohmann reads "NaN" strings as strings and null as null.
      if (!c.is_number())
        throw Error("'" + path.string() + "': vertex " + std::to_string(i + 1) +
                    " has a non-numeric coordinate");
      xyz.push_back(c.get<double>());
    }
  }
  mesh.tri.reserve(jf.size() * 3);
  bool saw_zero = false;
  for (size_t f = 0; f < jf.size(); ++f) {
    const auto& face = jf[f];
    if (!face.is_array() || face.size() < 3)
      throw Error("'" + path.string() + "': face " + std::to_string(f + 1) +
                  " is not a list of 3 or more indices");
    std::vector<int> poly;
    for (const auto& c : face) {
      if (!c.is_number_integer())
        throw Error("'" + path.string() + "': face " + std::to_string(f + 1) + " has a non-integer index");
      const long long idx = c.get<long long>();
      if (idx == 0) saw_zero = true;
      if (idx < 1 || idx > static_cast<long long>(jv.size()))
        throw Error("'" + path.string() + "': face " + std::to_string(f + 1) + " index " +
                    std::to_string(idx) + " out of range 1.." + std::to_string(jv.size()) +
                    (saw_zero ? " (faces must be 1-based; this file looks 0-based)" : ""));
      poly.push_back(static_cast<int>(idx - 1));
    }
    mesh.add_polygon(poly.data(), poly.size());
  }
  mesh.finish(path.string(), V, F);
}

void read_obj(const fs::path& path, Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  require_readable(path);
  std::ifstream in(path);
  mesh_text::MeshBuilder mesh;
  std::vector<double>& xyz = mesh.xyz;
  std::vector<std::vector<long long>> raw_faces;
  std::vector<size_t> face_lines;
  std::string line;
  size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line_no == 1) line.erase(0, mesh_text::text_start(line, path.string()));
    // A comment runs to the end of the line, also after a record (exporters and hand edits write them).
    if (const size_t hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    const size_t start = line.find_first_not_of(" \t\r");
    if (start == std::string::npos) continue;
    std::istringstream ls(line.substr(start));
    std::string tag;
    ls >> tag;
    if (tag == "v") {
      std::string tok[3];
      for (auto& t : tok) ls >> t;
      for (int c = 0; c < 3; ++c) {
        // strtod accepts "nan"/"inf", which we must catch explicitly below rather than fail to parse.
        char* end = nullptr;
        const double value = std::strtod(tok[c].c_str(), &end);
        if (tok[c].empty() || end == tok[c].c_str() || *end != '\0')
          throw Error("'" + path.string() + "': line " + std::to_string(line_no) + ": malformed vertex '" +
                      line + "'");
        if (!std::isfinite(value))
          throw Error("'" + path.string() + "': line " + std::to_string(line_no) +
                      ": vertex has a non-finite coordinate (NaN or inf)");
        xyz.push_back(value);
      }
    } else if (tag == "f") {
      std::vector<long long> poly;
      std::string tok;
      while (ls >> tok) {
        const std::string head = tok.substr(0, tok.find('/'));
        long long idx = 0;
        const auto res = std::from_chars(head.data(), head.data() + head.size(), idx);
        if (res.ec != std::errc() || res.ptr != head.data() + head.size())
          throw Error("'" + path.string() + "': line " + std::to_string(line_no) + ": malformed face '" +
                      line + "'");
        // Negative indices are relative to the vertices read so far.
        if (idx < 0) idx = static_cast<long long>(xyz.size() / 3) + idx + 1;
        poly.push_back(idx);
      }
      if (poly.size() < 3)
        throw Error("'" + path.string() + "': line " + std::to_string(line_no) +
                    ": face with fewer than 3 vertices");
      raw_faces.push_back(std::move(poly));
      face_lines.push_back(line_no);
    }
  }
  if (in.bad()) throw Error("'" + path.string() + "': read error");
  const long long n = static_cast<long long>(xyz.size() / 3);
  mesh.tri.reserve(raw_faces.size() * 3);
  for (size_t f = 0; f < raw_faces.size(); ++f) {
    std::vector<int> poly;
    for (long long idx : raw_faces[f]) {
      if (idx < 1 || idx > n)
        throw Error("'" + path.string() + "': line " + std::to_string(face_lines[f]) + ": face index " +
                    std::to_string(idx) + " out of range 1.." + std::to_string(n) +
                    (idx == 0 ? " (OBJ indices are 1-based; this file looks 0-based)" : ""));
      poly.push_back(static_cast<int>(idx - 1));
    }
    mesh.add_polygon(poly.data(), poly.size());
  }
  mesh.finish(path.string(), V, F);
}

void read_mesh(const fs::path& path, Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  switch (mesh_format_of(path)) {
    case MeshFormat::ApolloJson:
      return read_apollo_json(path, V, F);
    case MeshFormat::Obj:
      return read_obj(path, V, F);
    case MeshFormat::Ply:
      return read_ply(path, V, F);
    case MeshFormat::Off:
      return read_off(path, V, F);
    case MeshFormat::Stl:
      return read_stl(path, V, F);
    case MeshFormat::Assimp:
      return read_with_assimp(path, V, F);
    case MeshFormat::None:
      break;
  }
  require_readable(path);
  std::string known;
  for (const auto& e : mesh_file_extensions()) known += " " + e;
  throw Error("'" + path.string() + "': unreadable format '" + path.extension().string() +
              "' (mesh files are" + known + ")");
}

}  // namespace shape
