// The strict PLY, OFF and STL readers, the isolated assimp import, the one mesh-file listing, the mesh
// summary's welded counts and interior share, and each kind of bad input (issues 11 and 18).
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>

#include "libshape/core/error.h"
#include "libshape/io/mesh_files.h"
#include "libshape/io/read_mesh.h"
#include "libshape/io/write_mesh.h"
#include "libshape/mesh/interior_share.h"
#include "libshape/mesh/mesh_info.h"
#include "libshape/template/spherified_cube.h"
#include "test_support.h"

using namespace shape;
using shape::test::TempDir;
namespace fs = std::filesystem;

namespace {

void write(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

template <class T>
std::string raw(std::initializer_list<T> values, bool big_endian = false) {
  std::string out;
  for (T v : values) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (big_endian) std::reverse(b, b + sizeof(T));
    out.append(b, sizeof(T));
  }
  return out;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

std::string read_error(const fs::path& p) {
  return error_of([&] {
    Eigen::MatrixXd V;
    Eigen::MatrixXi F;
    read_mesh(p, V, F);
  });
}

struct Mesh {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
};

Mesh read(const fs::path& p) {
  Mesh m;
  read_mesh(p, m.V, m.F);
  return m;
}

// An axis-aligned cube of side `s` centred at the origin, 8 vertices, 12 outward triangles.
Mesh cube(double s) {
  Mesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i)
    m.V.row(i) << (i & 1 ? 0.5 : -0.5) * s, (i & 2 ? 0.5 : -0.5) * s, (i & 4 ? 0.5 : -0.5) * s;
  m.F.resize(12, 3);
  m.F << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3,
      7, 5;
  return m;
}

const char* kQuadAsciiPly =
    "ply\r\nformat ascii 1.0\r\ncomment CRLF, extra properties, an edge element, a quad\r\n"
    "element vertex 4\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\nproperty uchar red\r\n"
    "property float nx\r\nelement face 1\r\nproperty list uchar int vertex_indices\r\nproperty uchar "
    "flags\r\n"
    "element edge 1\r\nproperty int vertex1\r\nproperty int vertex2\r\nend_header\r\n"
    "0 0 0 255 1\r\n1 0 0 0 1\r\n1 1 0 0 1\r\n0 1 0 0 1\r\n4 0 1 2 3 7\r\n0 1\r\n";

}  // namespace

TEST(ReadPly, AsciiWithExtraPropertiesElementsAndCrlf) {
  TempDir tmp;
  write(tmp / "q.ply", kQuadAsciiPly);
  const Mesh m = read(tmp / "q.ply");
  ASSERT_EQ(m.V.rows(), 4);
  EXPECT_EQ(m.V.row(2), Eigen::RowVector3d(1, 1, 0));
  ASSERT_EQ(m.F.rows(), 2);  // the quad, fan-triangulated
  EXPECT_EQ(m.F.row(0), Eigen::RowVector3i(0, 1, 2));
  EXPECT_EQ(m.F.row(1), Eigen::RowVector3i(0, 2, 3));
}

TEST(ReadPly, BinaryRoundTripIsExact) {
  TempDir tmp;
  Mesh m;
  make_spherified_cube(4, m.V, m.F);
  m.V /= 3.0;
  write_ply(tmp / "t.ply", m.V, m.F);
  const Mesh r = read(tmp / "t.ply");
  EXPECT_EQ(r.V, m.V);  // our own reader keeps vertex order and bits
  EXPECT_EQ(r.F, m.F);
}

TEST(ReadPly, BinaryBigEndianAndOtherScalarTypes) {
  TempDir tmp;
  const std::string header =
      "ply\nformat binary_big_endian 1.0\nelement face 1\nproperty list ushort uint vertex_index\n"
      "element vertex 3\nproperty short id\nproperty double x\nproperty float y\nproperty int "
      "z\nend_header\n";
  std::string body = raw<std::uint16_t>({3}, true) + raw<std::uint32_t>({0, 1, 2}, true);
  for (int i = 0; i < 3; ++i)
    body += raw<std::int16_t>({static_cast<std::int16_t>(i)}, true) + raw<double>({0.5 * i}, true) +
            raw<float>({i == 2 ? 1.0f : 0.0f}, true) + raw<std::int32_t>({-i}, true);
  write(tmp / "be.ply", header + body);
  const Mesh m = read(tmp / "be.ply");  // faces before vertices is legal PLY
  ASSERT_EQ(m.V.rows(), 3);
  EXPECT_EQ(m.V.row(1), Eigen::RowVector3d(0.5, 0, -1));
  EXPECT_EQ(m.V.row(2), Eigen::RowVector3d(1, 1, -2));
  EXPECT_EQ(m.F.row(0), Eigen::RowVector3i(0, 1, 2));
}

TEST(ReadPly, BadFilesAreRefusedAtOnce) {
  TempDir tmp;
  const std::string tri_header =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
      "end_header\n";
  struct Case {
    std::string file, content, expect;
  };
  const std::vector<Case> cases = {
      // Issue 18: assimp hung on this header forever.
      {"hang.ply", "ply\nformat ascii 1.0\n", "no end_header"},
      // Issue 18: 200 bytes declaring 10 M vertices took assimp 60 s and then said "empty mesh".
      {"huge.ply",
       "ply\nformat ascii 1.0\nelement vertex 10000000\nproperty float x\nproperty float y\nproperty float "
       "z\n"
       "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
       "truncated"},
      {"range.ply", tri_header + "0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n", "refers to vertex 9"},
      {"neg.ply", tri_header + "0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n", "refers to vertex -1"},
      {"short.ply", tri_header + "0 0 0\n1 0 0\n0 1 0\n3 0 1\n", "truncated"},
      {"trail.ply", tri_header + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n", "after the last element"},
      {"nan.ply", tri_header + "0 0 0\n1 0 nan\n0 1 0\n3 0 1 2\n", "non-finite"},
      {"two.ply", tri_header + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "fewer than 3"},
      {"list.ply", tri_header + "0 0 0\n1 0 0\n0 1 0\n255 0 1 2\n", "truncated"},
      {"noxyz.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n0\n",
       "x, y or z"},
      {"noprops.ply", "ply\nformat ascii 1.0\nelement junk 999999999999\nend_header\n", "no properties"},
      {"fmt.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n", "unknown format"},
      {"binshort.ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
       "property float z\nend_header\n" +
           std::string(20, '\0'),
       "truncated"},
      {"nofaces.ply",
       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
       "end_header\n0 0 0\n1 0 0\n0 1 0\n",
       "no faces"},
  };
  for (const auto& c : cases) {
    write(tmp / c.file, c.content);
    const auto start = std::chrono::steady_clock::now();
    const std::string msg = read_error(tmp / c.file);
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 1.0) << c.file;
    EXPECT_NE(msg.find(c.expect), std::string::npos) << c.file << ": got '" << msg << "'";
    EXPECT_NE(msg.find(c.file), std::string::npos) << c.file << ": message does not name the file: " << msg;
  }
}

TEST(ReadOff, HeaderVariantsCommentsColoursAndNgons) {
  TempDir tmp;
  write(
      tmp / "c.off",
      "COFF\r\n# a comment\r\n5 2 0\r\n0 0 0 255 0 0 255\r\n1 0 0 0 255 0\r\n1 1 0 0 0 255\r\n0 1 0 1 1 1\r\n"
      "0.5 2 0 1 1 1\r\n4 0 1 2 3 255 0 0 # a quad with a colour\r\n3 3 2 4\r\n");
  Mesh m = read(tmp / "c.off");
  EXPECT_EQ(m.V.rows(), 5);
  ASSERT_EQ(m.F.rows(), 3);
  EXPECT_EQ(m.F.row(2), Eigen::RowVector3i(3, 2, 4));
  write(tmp / "n.off", "NOFF 3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n");
  EXPECT_EQ(read(tmp / "n.off").F.rows(), 1);
  // Princeton ModelNet runs the counts into the keyword.
  write(tmp / "m.off", "OFF3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_EQ(read(tmp / "m.off").V.rows(), 3);
}

TEST(ReadOff, BadFilesAreRefused) {
  TempDir tmp;
  struct Case {
    std::string file, content, expect;
  };
  const std::vector<Case> cases = {
      // Issue 18: assimp aborted in TriangulateProcess on this file.
      {"abort.off", "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 9\n", "truncated"},
      {"range.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 9\n",
       "vertex index 9 out of range"},
      {"counts.off", "OFF\n4\n", "expected the counts"},
      {"huge.off", "OFF\n99999999 1 0\n0 0 0\n", "truncated"},
      {"binary.off", "OFF BINARY\n", "binary OFF"},
      {"4d.off", "4OFF\n1 0 0\n0 0 0 0\n", "not 3-D"},
      {"trail.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n", "content after"},
      {"inf.off", "OFF\n3 1 0\n0 0 0\n1 0 inf\n0 1 0\n3 0 1 2\n", "non-finite"},
      {"short.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n", "fewer than its 4"},
      {"nokey.off", "3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "cannot be read as OFF"},
  };
  for (const auto& c : cases) {
    write(tmp / c.file, c.content);
    const std::string msg = read_error(tmp / c.file);
    EXPECT_NE(msg.find(c.expect), std::string::npos) << c.file << ": got '" << msg << "'";
    EXPECT_NE(msg.find(c.file), std::string::npos) << c.file << ": message does not name the file: " << msg;
  }
}

TEST(ReadStl, BinaryEvenWithASolidHeaderAndAsciiWithSeveralSolids) {
  TempDir tmp;
  std::string bin = "solid but binary";
  bin.resize(80, ' ');
  bin += raw<std::uint32_t>({2});
  for (int t = 0; t < 2; ++t)
    bin += raw<float>({0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, static_cast<float>(t)}) + std::string(2, '\0');
  write(tmp / "b.stl", bin);
  const Mesh b = read(tmp / "b.stl");
  EXPECT_EQ(b.V.rows(), 6);  // three vertices per triangle, as STL stores them
  EXPECT_EQ(b.V.row(5), Eigen::RowVector3d(0, 1, 1));
  EXPECT_EQ(b.F.row(1), Eigen::RowVector3i(3, 4, 5));
  write(tmp / "a.stl",
        "solid one\r\n  facet normal 0 0 1\r\n    outer loop\r\n      vertex 0 0 0\r\n      vertex 1 0 0\r\n"
        "      vertex 1 1 0\r\n      vertex 0 1 0\r\n    endloop\r\n  endfacet\r\nendsolid one\r\n"
        "SOLID two\nFACET NORMAL 0 0 1\nOUTER LOOP\nVERTEX 0 0 1\nVERTEX 1 0 1\nVERTEX 0 1 "
        "1\nENDLOOP\nENDFACET\n"
        "ENDSOLID\n");
  const Mesh a = read(tmp / "a.stl");
  EXPECT_EQ(a.V.rows(), 7);
  EXPECT_EQ(a.F.rows(), 3);  // the 4-vertex loop fan-triangulated, and the second solid
}

TEST(ReadStl, BadFilesAreRefused) {
  TempDir tmp;
  std::string bin(80, ' ');
  bin += raw<std::uint32_t>({1000000}) + std::string(50, '\0');
  struct Case {
    std::string file, content, expect;
  };
  const std::vector<Case> cases = {
      {"size.stl", bin, "truncated"},
      {"open.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n", "truncated"},
      {"two.stl",
       "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid\n",
       "fewer than 3"},
      {"word.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvortex 0 0 0\n", "unknown keyword"},
      {"tiny.stl", "abc", "cannot be read as STL"},
      // ASCII with a comment before 'solid' (Online3DViewer's test files): taken for binary, and the
      // message says why it is not ASCII either.
      {"comment.stl", "# comment\n" + std::string(100, ' ') + "\nsolid x\nendsolid x\n",
       "it does not begin with 'solid'"},
      {"nan.stl",
       "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 nan "
       "0\nendloop\nendfacet\n"
       "endsolid\n",
       "non-finite"},
  };
  for (const auto& c : cases) {
    write(tmp / c.file, c.content);
    const std::string msg = read_error(tmp / c.file);
    EXPECT_NE(msg.find(c.expect), std::string::npos) << c.file << ": got '" << msg << "'";
    EXPECT_NE(msg.find(c.file), std::string::npos) << c.file << ": message does not name the file: " << msg;
  }
}

TEST(TextReaders, SkipAUtf8ByteOrderMarkAndRefuseUtf16) {
  TempDir tmp;
  const std::string bom = "\xEF\xBB\xBF";
  const std::vector<std::pair<std::string, std::string>> files = {
      {"t.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n"},
      {"t.ply",
       "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
       "element face 4\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
       "3 0 1 2\n3 0 1 3\n3 0 2 3\n3 1 2 3\n"},
      {"t.off", "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n3 0 2 3\n3 1 2 3\n"},
      {"t.stl",
       "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 0 1\nendloop\nendfacet\n"
       "endsolid t\n"},
  };
  for (const auto& [name, text] : files) {
    write(tmp / name, text);
    const Mesh plain = read(tmp / name);
    write(tmp / ("bom-" + name), bom + text);  // the first vertex (OBJ) or keyword must not be lost
    const Mesh with_bom = read(tmp / ("bom-" + name));
    EXPECT_EQ(with_bom.V, plain.V) << name;
    EXPECT_EQ(with_bom.F, plain.F) << name;
    const std::vector<std::pair<std::string, std::string>> marks = {{std::string("\xFF\xFE", 2), "UTF-16"},
                                                                    {std::string("\xFE\xFF", 2), "UTF-16"},
                                                                    {std::string("\xFF\xFE\0\0", 4), "UTF-32"}};
    for (std::size_t k = 0; k < marks.size(); ++k) {
      const auto& [mark, encoding] = marks[k];
      const std::string file = "mark" + std::to_string(k) + "-" + name;
      write(tmp / file, mark + text);
      const std::string msg = read_error(tmp / file);
      EXPECT_NE(msg.find(encoding + " text"), std::string::npos) << file << ": " << msg;
      EXPECT_NE(msg.find(file), std::string::npos) << file << ": " << msg;
    }
  }
}

// A glTF of one node and one primitive over the three corners (0,0,0), (1,0,0), (0,1,0); `primitive_mode`
// appended to the primitive (e.g. `,"mode":0`), empty for triangles.
std::string one_primitive_gltf(const std::string& primitive_mode = "") {
  return R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],
"meshes":[{"primitives":[{"attributes":{"POSITION":0})" +
         primitive_mode + R"(}]}],
"buffers":[{"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA","byteLength":36}],
"bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36}],
"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","max":[1,1,0],"min":[0,0,0]}]})";
}

TEST(ReadAssimp, GltfIsReadInAChildProcess) {
  TempDir tmp;
  write(tmp / "t.gltf", one_primitive_gltf());
  const Mesh m = read(tmp / "t.gltf");
  ASSERT_EQ(m.V.rows(), 3);
  ASSERT_EQ(m.F.rows(), 1);
  EXPECT_EQ(m.V.row(1), Eigen::RowVector3d(1, 0, 0));
}

TEST(ReadAssimp, AGltfOfPointsOrLinesOnlyIsRefusedAsHavingNoFaces) {
  TempDir tmp;
  for (const int mode : {0, 1, 3}) {  // points, lines, a line strip
    const std::string file = "mode" + std::to_string(mode) + ".gltf";
    write(tmp / file, one_primitive_gltf(",\"mode\":" + std::to_string(mode)));
    const std::string msg = read_error(tmp / file);
    EXPECT_NE(msg.find("no faces"), std::string::npos) << file << ": " << msg;
    EXPECT_NE(msg.find("points or lines"), std::string::npos) << file << ": " << msg;
    EXPECT_NE(msg.find(file), std::string::npos) << file << ": " << msg;
  }
}

// How many faces of `m` have the corners `a`, `b`, `c` in this cyclic order (this orientation).
int count_faces(const Mesh& m, const Eigen::RowVector3d& a, const Eigen::RowVector3d& b,
                const Eigen::RowVector3d& c) {
  const auto near = [&](int v, const Eigen::RowVector3d& p) { return (m.V.row(v) - p).norm() < 1e-5; };
  int n = 0;
  for (int f = 0; f < m.F.rows(); ++f)
    for (int r = 0; r < 3; ++r)
      n += near(m.F(f, r), a) && near(m.F(f, (r + 1) % 3), b) && near(m.F(f, (r + 2) % 3), c);
  return n;
}

// A multi-node glTF: a parent that translates by (10, 0, 0) and scales by 2, and under it one triangle
// mesh instanced three times, rotated 90 degrees about z, translated by (0, 0, 5), and mirrored in x; a
// second mesh no node references. Each instance must land where the accumulated transform puts it, the
// mirrored one with its winding reversed (so its normal stays +z), and the unreferenced mesh must not
// appear.
TEST(ReadAssimp, GltfNodeTransformsAreApplied) {
  TempDir tmp;
  write(tmp / "scene.gltf",
        R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],
"nodes":[{"translation":[10,0,0],"scale":[2,2,2],"children":[1,2,3]},
 {"mesh":0,"rotation":[0,0,0.7071067811865476,0.7071067811865476]},
 {"mesh":0,"translation":[0,0,5]},
 {"mesh":0,"scale":[-1,1,1]}],
"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]},{"primitives":[{"attributes":{"POSITION":0}}]}],
"buffers":[{"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA","byteLength":36}],
"bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36}],
"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","max":[1,1,0],"min":[0,0,0]}]})");
  const Mesh m = read(tmp / "scene.gltf");
  ASSERT_EQ(m.F.rows(), 3);
  ASSERT_EQ(m.V.rows(), 9);
  using P = Eigen::RowVector3d;
  // (0,0,0), (1,0,0), (0,1,0) under T(10,0,0) S(2) and each child's own transform. The rotated and the
  // mirrored instance cover the same triangle, both facing +z.
  EXPECT_EQ(count_faces(m, P(10, 0, 0), P(10, 2, 0), P(8, 0, 0)), 2) << m.V << "\n" << m.F;
  EXPECT_EQ(count_faces(m, P(10, 0, 10), P(12, 0, 10), P(10, 2, 10)), 1) << m.V << "\n" << m.F;
}

// A glTF whose buffer is a separate .bin, read through a symbolic link from another folder (as a CAD folder of
// links to the published files is): the .bin is found beside the file the link points to.
TEST(ReadAssimp, GltfThroughASymbolicLinkFindsItsBuffer) {
  TempDir tmp;
  fs::create_directories(tmp / "published");
  fs::create_directories(tmp / "cad");
  write(tmp / "published" / "tri.bin", raw<float>({0, 0, 0, 1, 0, 0, 0, 1, 0}));
  write(tmp / "published" / "tri.gltf",
        R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],
"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
"buffers":[{"uri":"tri.bin","byteLength":36}],"bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36}],
"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","max":[1,1,0],"min":[0,0,0]}]})");
  fs::create_symlink(tmp / "published" / "tri.gltf", tmp / "cad" / "car.gltf");
  const Mesh m = read(tmp / "cad" / "car.gltf");
  ASSERT_EQ(m.F.rows(), 1);
  EXPECT_EQ(m.V.row(2), Eigen::RowVector3d(0, 1, 0));
}

// COLLADA states its up axis and unit; assimp puts their conversion into the root node, which the reader
// applies: a triangle drawn in centimetres with z up, under a node translated 50 cm up, comes back in
// metres with y up.
TEST(ReadAssimp, ColladaUpAxisAndUnitAreApplied) {
  TempDir tmp;
  write(tmp / "zup.dae", R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
<asset><unit name="centimeter" meter="0.01"/><up_axis>Z_UP</up_axis></asset>
<library_geometries><geometry id="tri"><mesh>
<source id="p"><float_array id="pa" count="9">0 0 0 100 0 0 0 0 100</float_array>
<technique_common><accessor source="#pa" count="3" stride="3"><param name="X" type="float"/>
<param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source>
<vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
<triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 2</p></triangles>
</mesh></geometry></library_geometries>
<library_visual_scenes><visual_scene id="s">
<node id="n"><translate>0 0 50</translate><instance_geometry url="#tri"/></node>
</visual_scene></library_visual_scenes>
<scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
)");
  const Mesh m = read(tmp / "zup.dae");
  ASSERT_EQ(m.F.rows(), 1);
  using P = Eigen::RowVector3d;
  EXPECT_EQ(count_faces(m, P(0, 0.5, 0), P(1, 0.5, 0), P(0, 1.5, 0)), 1) << m.V;
}

// The files that hung and aborted assimp (issue 18), given to assimp itself: the isolation turns the hang
// into a time-out and the abort into an error, both naming the file, and the test process survives.
TEST(ReadAssimp, HangAndAbortInsideAssimpBecomeErrors) {
  TempDir tmp;
  write(tmp / "hang.ply", "ply\nformat ascii 1.0\n");
  AssimpLimits limits;
  limits.seconds = 1;
  const auto start = std::chrono::steady_clock::now();
  const std::string hang = error_of([&] {
    Eigen::MatrixXd V;
    Eigen::MatrixXi F;
    read_with_assimp(tmp / "hang.ply", V, F, limits);
  });
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 5.0);
  EXPECT_NE(hang.find("did not finish within"), std::string::npos) << hang;
  EXPECT_NE(hang.find("hang.ply"), std::string::npos) << hang;

  write(tmp / "abort.off", "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 9\n");
  const std::string abort = error_of([&] {
    Eigen::MatrixXd V;
    Eigen::MatrixXi F;
    read_with_assimp(tmp / "abort.off", V, F, limits);
  });
  EXPECT_NE(abort.find("abort.off"), std::string::npos) << abort;
  EXPECT_EQ(abort.find('\n'), std::string::npos) << abort;

  write(tmp / "junk.glb", std::string(300, '\x7f'));
  EXPECT_NE(read_error(tmp / "junk.glb").find("cannot be read as a mesh"), std::string::npos);
}

TEST(MeshFiles, OneDecisionForEveryCommand) {
  for (const char* f :
       {"a.json", "a.OBJ", "a.ply", "a.Off", "a.stl", "a.gltf", "a.glb", "a.fbx", "a.dae", "a.3ds"})
    EXPECT_TRUE(is_mesh_file(f)) << f;
  for (const char* f : {"a.txt", "a.csv", "a.npy", "a.xml", "a.bvh", "a", "a.mtl", "a.png"})
    EXPECT_FALSE(is_mesh_file(f)) << f;
  EXPECT_TRUE(is_mesh_file("a.ply", MeshRole::Converted));
  EXPECT_FALSE(is_mesh_file("a.json", MeshRole::Converted));  // deform's records beside the meshes
  EXPECT_EQ(mesh_format_of("x.STL"), MeshFormat::Stl);
  EXPECT_EQ(mesh_format_of("x.glb"), MeshFormat::Assimp);
}

TEST(MeshFiles, ListsFoldersAndFilesAndRefusesCollisions) {
  TempDir tmp;
  fs::create_directories(tmp / "a");
  fs::create_directories(tmp / "b");
  fs::create_directories(tmp / "empty");
  for (const char* f :
       {"a/z.ply", "a/m.off", "a/c.stl", "a/notes.txt", "a/.hidden.obj", "b/car.obj", "b/x.gltf"})
    write(tmp / f, "");
  const auto files = list_mesh_files({tmp / "a", tmp / "b" / "car.obj"});
  ASSERT_EQ(files.size(), 4u);
  EXPECT_EQ(files[0].filename(), "c.stl");
  EXPECT_EQ(files[2].filename(), "z.ply");
  EXPECT_EQ(files[3].filename(), "car.obj");

  write(tmp / "a" / "car.json", "");
  const std::string both = error_of([&] { list_mesh_files({tmp / "a", tmp / "b"}); });
  EXPECT_NE(both.find("a/car.json"), std::string::npos) << both;
  EXPECT_NE(both.find("b/car.obj"), std::string::npos) << both;
  write(tmp / "a" / "Z.PLY", "");
  write(tmp / "a" / "z.obj", "");
  EXPECT_NE(error_of([&] { list_mesh_files({tmp / "a"}); }).find("duplicate mesh name 'z'"),
            std::string::npos);
  EXPECT_EQ(list_mesh_files({tmp / "a" / "z.obj", tmp / "b" / "../a/z.ply"}, MeshRole::Cad, false).size(),
            2u);

  EXPECT_NE(error_of([&] { list_mesh_files({tmp / "empty"}); }).find("holds no mesh file"),
            std::string::npos);
  EXPECT_NE(error_of([&] { list_mesh_files({tmp / "a" / "notes.txt"}); }).find("unreadable format"),
            std::string::npos);
  EXPECT_NE(error_of([&] { list_mesh_files({tmp / "nothere"}); }).find("no such file"), std::string::npos);

  EXPECT_NE(error_of([&] {
              check_output_folder(tmp / "a", {tmp / "a"}, {}, {".obj"}, "--out");
            }).find("is the input folder"),
            std::string::npos);
  // An input file that an output would replace: CAD a/m.obj and --out a writes a/m.obj.
  EXPECT_NE(error_of([&] {
              check_output_folder(tmp / "a", {tmp / "a" / "z.obj"}, {tmp / "a" / "z.obj"}, {".obj", ".json"},
                                  "--out");
            }).find("would overwrite the input"),
            std::string::npos);
  EXPECT_NO_THROW(check_output_folder(tmp / "out", {tmp / "a"}, {tmp / "a" / "z.obj"}, {".obj"}, "--out"));
}

// Issue 11's bad-input list: each a one-line error naming the file.
TEST(BadInput, EachKindIsAOneLineErrorNamingTheFile) {
  TempDir tmp;
  struct Case {
    std::string file, content, expect;
  };
  std::string nan_stl(80, ' ');
  nan_stl +=
      raw<std::uint32_t>({1}) + raw<float>({0, 0, 1, 0, 0, 0, 1, 0, 0, 0, NAN, 0}) + std::string(2, '\0');
  const std::vector<Case> cases = {
      {"empty.ply", "ply\nformat ascii 1.0\nend_header\n", "empty mesh"},
      {"empty.off", "OFF\n0 0 0\n", "empty mesh"},
      {"empty.stl", "solid x\nendsolid x\n", "empty mesh"},
      {"point.obj", "v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n", "all 3 vertices at one point"},
      {"point.off", "OFF\n3 1 0\n2 2 2\n2 2 2\n2 2 2\n3 0 1 2\n", "at one point"},
      {"line.obj", "v 0 0 0\nv 1 1 1\nv 2 2 2\nf 1 2 3\nf 3 2 1\n", "zero area"},
      {"nan.stl", nan_stl, "non-finite"},
      {"inf.ply",
       "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\n"
       "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 inf 0\n3 0 1 2\n",
       "non-finite"},
      {"notes.txt", "hello", "unreadable format"},
      {"model.xyz", "1 2 3", "unreadable format"},
  };
  for (const auto& c : cases) {
    write(tmp / c.file, c.content);
    const std::string msg = read_error(tmp / c.file);
    EXPECT_NE(msg.find(c.expect), std::string::npos) << c.file << ": got '" << msg << "'";
    EXPECT_NE(msg.find(c.file), std::string::npos) << c.file << ": message does not name the file: " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << c.file << ": not one line: " << msg;
  }
}

TEST(MeshInfo, WeldedCountsPartsAndBackToBackFaces) {
  // A cube split per face as STL stores it: 36 vertices, 28 of them welded; one part of 12 components.
  const Mesh c = cube(2);
  Mesh soup;
  soup.V.resize(36, 3);
  soup.F.resize(12, 3);
  for (int f = 0; f < 12; ++f)
    for (int k = 0; k < 3; ++k) {
      soup.V.row(3 * f + k) = c.V.row(c.F(f, k));
      soup.F(f, k) = 3 * f + k;
    }
  MeshInfo m = mesh_info(soup.V, soup.F);
  EXPECT_EQ(m.welded_vertices, 28);
  EXPECT_EQ(m.components, 12);
  EXPECT_EQ(m.parts, 1);
  EXPECT_EQ(m.coincident_faces, 0);
  // One face duplicated back to back and one duplicated as it is, through split vertices.
  Mesh d = soup;
  d.V.conservativeResize(42, 3);
  d.F.conservativeResize(14, 3);
  d.V.middleRows(36, 3) = soup.V.middleRows(0, 3);
  d.V.middleRows(39, 3) = soup.V.middleRows(3, 3);
  d.F.row(12) << 36, 38, 37;  // face 0 reversed
  d.F.row(13) << 40, 41, 39;  // face 1 rotated, same orientation
  m = mesh_info(d.V, d.F);
  EXPECT_EQ(m.duplicate_faces, 0);  // different vertex ids
  EXPECT_EQ(m.coincident_faces, 2);
  EXPECT_EQ(m.back_to_back_faces, 1);
  // A second, separate cube is a second part.
  Mesh two = c;
  two.V.conservativeResize(16, 3);
  two.F.conservativeResize(24, 3);
  two.V.bottomRows(8) = c.V.rowwise() + Eigen::RowVector3d(5, 0, 0);
  two.F.bottomRows(12) = c.F.array() + 8;
  EXPECT_EQ(mesh_info(two.V, two.F).parts, 2);
}

TEST(MeshInfo, InteriorShareOfABoxInsideABox) {
  // A cube of side 2 (area 24) around a cube of side 0.5 (area 1.5): the inner one is hidden.
  const Mesh outer = cube(2), inner = cube(0.5);
  Mesh m;
  m.V.resize(16, 3);
  m.V << outer.V, inner.V;
  m.F.resize(24, 3);
  m.F << outer.F, (inner.F.array() + 8).matrix();
  const double share = interior_share(m.V, m.F);
  EXPECT_NEAR(share, 1.5 / 25.5, 0.01);
  EXPECT_NEAR(interior_share(outer.V, outer.F), 0.0, 0.005);
  EXPECT_EQ(share, interior_share(m.V, m.F));  // deterministic
}

TEST(CliInfo, FoldersAndTheNewCounts) {
  TempDir tmp;
  const Mesh c = cube(2);
  write_ply(tmp / "box.ply", c.V, c.F);
  write(tmp / "tri.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  write(tmp / "notes.txt", "not a mesh");
  const auto r = shape::test::run_cli("info --json '" + tmp.path().string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("\"parts\": 1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"interior_share\""), std::string::npos);
  EXPECT_NE(r.output.find("tri.off"), std::string::npos);
  EXPECT_EQ(r.output.find("notes.txt"), std::string::npos);
  const auto bad = shape::test::run_cli("info '" + (tmp / "notes.txt").string() + "'");
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find("unreadable format"), std::string::npos) << bad.output;
  fs::create_directories(tmp / "none");
  const auto none = shape::test::run_cli("info '" + (tmp / "none").string() + "'");
  EXPECT_NE(none.status, 0);
  EXPECT_NE(none.output.find("holds no mesh file"), std::string::npos) << none.output;
}

// Issue 18 §1.3 and issue 11: deform refuses, before converting anything, an output folder that is its
// input folder, and two inputs with one stem; it converts every format in a folder.
TEST(CliDeform, RefusesOutputOverInputsAndStemCollisions) {
  TempDir tmp;
  fs::create_directories(tmp / "D");
  const std::string json =
      R"({"vertices":[[0,0,0],[1,0,0],[0,1,0],[0,0,1]],"faces":[[1,3,2],[1,2,4],[1,4,3],[2,3,4]]})";
  write(tmp / "D" / "car.json", json);
  auto r = shape::test::run_cli("deform --cad '" + (tmp / "D").string() + "' --out '" + (tmp / "D").string() +
                                "'");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("is the input folder"), std::string::npos) << r.output;
  std::ifstream in(tmp / "D" / "car.json");
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), json);  // the CAD file is intact

  fs::create_directories(tmp / "E");
  const Mesh c = cube(1);
  write_obj(tmp / "E" / "car.obj", c.V, c.F);
  r = shape::test::run_cli("deform --cad '" + (tmp / "D" / "car.json").string() + "' '" +
                           (tmp / "E" / "car.obj").string() + "' --out '" + (tmp / "out").string() + "'");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("D/car.json"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("E/car.obj"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(tmp / "out" / "car.obj"));
}

TEST(CliDeform, ConvertsEveryFormatInAFolderAndWritesNothingForABadFile) {
  TempDir tmp;
  fs::create_directories(tmp / "cad");
  const Mesh c = cube(1);
  write_ply(tmp / "cad" / "a.ply", c.V, c.F);
  std::string off = "OFF\n8 12 0\n";
  for (int i = 0; i < 8; ++i)
    off +=
        std::to_string(c.V(i, 0)) + " " + std::to_string(c.V(i, 1)) + " " + std::to_string(c.V(i, 2)) + "\n";
  for (int f = 0; f < 12; ++f)
    off += "3 " + std::to_string(c.F(f, 0)) + " " + std::to_string(c.F(f, 1)) + " " +
           std::to_string(c.F(f, 2)) + "\n";
  write(tmp / "cad" / "b.off", off);
  write(tmp / "cad" / "bad.stl", "solid x\nendsolid x\n");
  const auto r =
      shape::test::run_cli("deform --cad '" + (tmp / "cad").string() + "' --out '" + (tmp / "out").string() +
                           "' --schedule 16:1e-4:3 --views 2 --threads 1");
  EXPECT_NE(r.status, 0);  // bad.stl failed
  EXPECT_NE(r.output.find("converted 2 of 3"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("bad.stl"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(tmp / "out" / "a.obj"));
  EXPECT_TRUE(fs::exists(tmp / "out" / "b.obj"));
  EXPECT_FALSE(fs::exists(tmp / "out" / "bad.obj"));
  EXPECT_FALSE(fs::exists(tmp / "out" / "bad.json"));
}
