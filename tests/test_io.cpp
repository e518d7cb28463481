// Mesh readers and writers: round trips, the real CAD set, and every kind of bad input.
#include <fstream>

#include "libshape/core/error.h"
#include "libshape/io/atomic_write.h"
#include "libshape/io/car_models.h"
#include "libshape/io/read_mesh.h"
#include "libshape/io/write_mesh.h"
#include "libshape/template/spherified_cube.h"
#include "test_support.h"

using namespace shape;
using shape::test::TempDir;

namespace {

void write(const std::filesystem::path& p, const std::string& s) { std::ofstream(p) << s; }

std::string error_of(const std::filesystem::path& p) {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  try {
    read_mesh(p, V, F);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ReadMesh, ObjRoundTripIsExact) {
  TempDir tmp;
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  make_spherified_cube(15, V, F);
  V *= 1.0 / 3.0;  // values with long decimal expansions
  write_obj(tmp / "t.obj", V, F);
  Eigen::MatrixXd V2;
  Eigen::MatrixXi F2;
  read_mesh(tmp / "t.obj", V2, F2);
  EXPECT_EQ(V, V2);  // %.17g round-trips doubles bit for bit
  EXPECT_EQ(F, F2);
}

TEST(ReadMesh, PlyRoundTrip) {
  TempDir tmp;
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  make_spherified_cube(4, V, F);
  write_ply(tmp / "t.ply", V, F);
  Eigen::MatrixXd V2;
  Eigen::MatrixXi F2;
  read_mesh(tmp / "t.ply", V2, F2);
  ASSERT_EQ(F2.rows(), F.rows());
  // Compare the triangles' corner positions (a reader may split vertices per face).
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR((V.row(F(f, k)) - V2.row(F2(f, k))).norm(), 0.0, 1e-6);
}

TEST(ReadMesh, OffAndStl) {
  TempDir tmp;
  write(tmp / "quad.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n");
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  read_mesh(tmp / "quad.off", V, F);
  EXPECT_EQ(F.rows(), 2);  // the quad is triangulated
  write(tmp / "tri.stl",
        "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 "
        "0\nendloop\nendfacet\nendsolid t\n");
  read_mesh(tmp / "tri.stl", V, F);
  EXPECT_EQ(F.rows(), 1);
}

TEST(ReadMesh, ObjPolygonsAndSlashesAndNegativeIndicesAndInlineComments) {
  TempDir tmp;
  write(tmp / "q.obj",
        "# quad\nv 0 0 0 # origin\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nusemtl Red # inline\n"
        "f 1/1 2/1 3/1 4/1 # inline comment\nf -4 -3 -2#no space\n");
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  read_mesh(tmp / "q.obj", V, F);
  EXPECT_EQ(V.rows(), 4);
  ASSERT_EQ(F.rows(), 3);
  EXPECT_EQ(F.row(2), Eigen::RowVector3i(0, 1, 2));
}

TEST(ReadMesh, ApolloJsonOneBased) {
  TempDir tmp;
  write(tmp / "c.json", R"({"car_type":"2x","vertices":[[0,0,0],[1,0,0],[0,1,0]],"faces":[[1,2,3]]})");
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  read_mesh(tmp / "c.json", V, F);
  EXPECT_EQ(F.row(0), Eigen::RowVector3i(0, 1, 2));
}

TEST(ReadMeshErrors, EachBadInputNamesFileAndProblem) {
  TempDir tmp;
  struct Case {
    std::string file, content, expect;
  };
  const std::vector<Case> cases = {
      {"missing.obj", "", "no such file"},
      {"trunc.json", R"({"vertices":[[0,0,0],[1,0,0)", "malformed JSON"},
      {"nokeys.json", R"({"points":[]})", "not an ApolloCar3D model"},
      {"zero.json", R"({"vertices":[[0,0,0],[1,0,0],[0,1,0]],"faces":[[0,1,2]]})", "looks 0-based"},
      {"range.json", R"({"vertices":[[0,0,0],[1,0,0],[0,1,0]],"faces":[[1,2,4]]})", "out of range"},
      {"nan.json", R"({"vertices":[[0,0,0],[1,0,0],[0,null,0]],"faces":[[1,2,3]]})", "non-numeric"},
      {"empty.json", R"({"vertices":[],"faces":[]})", "empty mesh"},
      {"nan.obj", "v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n", "non-finite"},
      {"inf.obj", "v 0 0 0\nv 1 0 inf\nv 0 1 0\nf 1 2 3\n", "non-finite"},
      {"bad.obj", "v 0 0\nf 1 2 3\n", "malformed vertex"},
      {"zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "looks 0-based"},
      {"range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "out of range"},
      {"garbage.obj", "v 0 0 0\nf a b c\n", "malformed face"},
      {"empty.obj", "# nothing\n", "empty mesh"},
      {"novface.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no faces"},
      {"garbage.ply", "this is not a ply file", "cannot be read"},
  };
  for (const auto& c : cases) {
    if (!c.content.empty()) write(tmp / c.file, c.content);
    const std::string msg = error_of(tmp / c.file);
    EXPECT_NE(msg.find(c.expect), std::string::npos) << c.file << ": got '" << msg << "'";
    EXPECT_NE(msg.find(c.file), std::string::npos) << c.file << ": message does not name the file: " << msg;
  }
  EXPECT_NE(error_of(tmp.path()).find("is a folder"), std::string::npos);
}

TEST(AtomicWrite, FailureLeavesNoFileAndNoTemporary) {
  TempDir tmp;
  EXPECT_THROW(write_file_atomically(tmp / "x.txt",
                                     [](std::ostream& o) {
                                       o << "partial";
                                       throw Error("interrupted");
                                     }),
               Error);
  EXPECT_TRUE(std::filesystem::is_empty(tmp.path()));
  write_text_atomically(tmp / "sub" / "y.txt", "done");
  std::ifstream in(tmp / "sub" / "y.txt");
  std::string s;
  in >> s;
  EXPECT_EQ(s, "done");
}

TEST(AtomicWrite, UnwritableFolderIsAClearError) {
  if (::geteuid() == 0) {
    // root ignores permission bits; a path through a regular file is unwritable for everyone.
    TempDir tmp;
    write(tmp / "file", "x");
    try {
      write_text_atomically(tmp / "file" / "out.txt", "x");
      FAIL() << "expected an error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("out.txt"), std::string::npos) << e.what();
    }
    return;
  }
  EXPECT_THROW(write_text_atomically("/proc/shapekit-no/out.txt", "x"), Error);
}

TEST(CarModels, ReadsTableAndRefusesDuplicates) {
  TempDir tmp;
  write(tmp / "m.csv", "id,name,category,category_id\n0,a,2x,0\n1,b,SUV,2\n");
  const auto models = read_car_models(tmp / "m.csv");
  ASSERT_EQ(models.size(), 2u);
  EXPECT_EQ(find_car_model(models, 1)->name, "b");
  EXPECT_EQ(find_car_model(models, std::string("a"))->id, 0);
  write(tmp / "d.csv", "id,name\n0,a\n0,b\n");
  EXPECT_THROW(read_car_models(tmp / "d.csv"), Error);
  write(tmp / "h.csv", "x,y\n0,a\n");
  EXPECT_THROW(read_car_models(tmp / "h.csv"), Error);
}

// RFC 4180 quoting (issue #18 §1.8): quoted names are unquoted, may hold commas and "" quotes; an
// unterminated quote is refused naming the line.
TEST(CarModels, QuotedFields) {
  TempDir tmp;
  write(tmp / "q.csv", "\"id\",\"name\",category\n0,\"a\",2x\n1, \"b, the \"\"second\"\"\" ,SUV\r\n");
  const auto models = read_car_models(tmp / "q.csv");
  ASSERT_EQ(models.size(), 2u);
  EXPECT_EQ(models[0].name, "a");
  EXPECT_EQ(models[1].name, "b, the \"second\"");
  EXPECT_EQ(models[1].category, "SUV");
  write(tmp / "u.csv", "id,name\n0,\"a\n");
  try {
    read_car_models(tmp / "u.csv");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("line 2: unterminated quoted field"), std::string::npos) << e.what();
  }
  write(tmp / "t.csv", "id,name\n0,\"a\"b\n");
  EXPECT_THROW(read_car_models(tmp / "t.csv"), Error);
}

TEST(RealData, All79CadModelsLoad) {
  SHAPEKIT_REQUIRE_SHARED();
  const auto models = read_car_models(shape::test::apollo_dir() / "car_models.csv");
  ASSERT_EQ(models.size(), 79u);
  for (const auto& m : models) {
    Eigen::MatrixXd V;
    Eigen::MatrixXi F;
    read_mesh(shape::test::apollo_dir() / "car_models_json" / (m.name + ".json"), V, F);
    EXPECT_GE(V.rows(), 2957) << m.name;
    EXPECT_LE(V.rows(), 5750) << m.name;
    EXPECT_TRUE(F.rows() == 4999 || F.rows() == 5000) << m.name;
  }
}
