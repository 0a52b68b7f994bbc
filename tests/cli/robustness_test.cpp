// Robustness of the CLI as a user meets it: every hostile input gets exit 1, one line naming
// the file, the place and the problem, and no output file; every awkward but valid mesh is
// colorized completely.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "polychrome/io/read_mesh.h"
#include "polychrome/io/write_mesh.h"
#include "test_support.h"

using namespace polychrome;
namespace fs = std::filesystem;

using test::q;

namespace {

const char* kTwoStrokes = R"({"format":"polychrome-scribbles","version":1,"strokes":[
  {"color":"#ff0000","points":[{"vertex":0}]},{"color":"#0000ff","points":[{"vertex":2}]}]})";

struct Refusal {
  std::string name;     // file name (extension picks the reader)
  std::string content;  // bytes
  std::string expect;   // a piece of the message (besides the file name)
};

std::string binary_ply_header(const std::string& fmt, long nv, long nf) {
  return "ply\nformat " + fmt + " 1.0\nelement vertex " + std::to_string(nv) +
         "\nproperty float x\nproperty float y\nproperty float z\nelement face " + std::to_string(nf) +
         "\nproperty list uchar int vertex_indices\nend_header\n";
}

class Workdir : public ::testing::Test {
 protected:
  void SetUp() override { dir = test::temp_dir(); }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  std::string dir;
};

}  // namespace

using RefuseMesh = Workdir;

TEST_F(RefuseMesh, HostileMeshFilesExitOneWithOneLineAndNoOutput) {
  std::string three_floats(12, '\0');
  const std::vector<Refusal> cases = {
      {"empty.off", "", "empty"},
      {"empty.ply", "", "empty"},
      {"truncated.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n", ""},
      {"truncated-binary.ply", binary_ply_header("binary_little_endian", 3, 1) + three_floats, ""},
      {"billions.ply", binary_ply_header("binary_little_endian", 4000000000L, 1) + three_floats, ""},
      {"billions.off", "OFF\n3000000000 1 0\n0 0 0\n", ""},
      {"unknown-format.ply", binary_ply_header("binary_middle_endian", 3, 1), ""},
      {"unknown-type.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty quad x\nend_header\n", ""},
      {"long-face.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n7 0 1 2 0 1 2 0\n", ""},
      {"index-zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "line 4"},
      {"index-beyond.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "line 4"},
      {"nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", "line 2"},
      {"inf.off", "OFF\n3 1 0\n0 0 0\n1e999 0 0\n0 1 0\n3 0 1 2\n", ""},
      {"no-faces.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", "face"},
      {"garbage.ply", std::string("\x89\x01\xff\xfe garbage \x00\x13", 15), ""},
      {"garbage.stl", std::string(83, '\x07'), ""},
  };
  const std::string s = dir + "/s.json", out = dir + "/out.ply", labels = dir + "/l.seg";
  test::write_text(s, kTwoStrokes);
  for (const Refusal& c : cases) {
    const std::string mesh = dir + "/" + c.name;
    test::write_text(mesh, c.content);
    std::string log;
    EXPECT_EQ(test::run(test::binary() + " colorize " + q(mesh) + " -s " + q(s) + " -o " + q(out) + " --face-labels " +
                            q(labels),
                        &log),
              1)
        << c.name << ": " << log;
    EXPECT_EQ(log.rfind("polychrome: " + mesh + ":", 0), 0u) << c.name << ": " << log;
    EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << c.name << ": " << log;
    if (!c.expect.empty()) {
      EXPECT_NE(log.find(c.expect), std::string::npos) << c.name << ": " << log;
    }
    EXPECT_FALSE(fs::exists(out)) << c.name;
    EXPECT_FALSE(fs::exists(labels)) << c.name;
  }
  for (auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
}

using RefuseScribbles = Workdir;

TEST_F(RefuseScribbles, HostileScribbleFilesExitOneWithThePlace) {
  const std::string mesh = dir + "/m.off", out = dir + "/out.ply";
  write_mesh(mesh, test::icosphere(1));
  auto stroke = [](const std::string& point, const std::string& color = "#ff0000") {
    return R"({"format":"polychrome-scribbles","version":1,"strokes":[{"color":")" + color + R"(","points":[)" + point +
           "]}]}";
  };
  const std::vector<Refusal> cases = {
      {"invalid.json", "{\"format\": ", "line 1"},
      {"format.json", R"({"format":"something-else","version":1,"strokes":[]})", "format"},
      {"version.json", R"({"format":"polychrome-scribbles","version":2,"strokes":[]})", "version"},
      {"nostrokes.json", R"({"format":"polychrome-scribbles","version":1,"strokes":[]})", "strokes"},
      {"face.json", stroke(R"({"face":80,"bary":[0.2,0.3,0.5]})"), "strokes[0].points[0]"},
      {"vertex.json", stroke(R"({"vertex":42})"), "strokes[0].points[0]"},
      {"negative.json", stroke(R"({"face":1,"bary":[-0.2,0.7,0.5]})"), "bary"},
      {"sum.json", stroke(R"({"face":1,"bary":[0.2,0.2,0.2]})"), "bary"},
      {"nan.json", stroke(R"({"face":1,"bary":[1e999,0,0]})"), ""},
      {"color.json", stroke(R"({"vertex":1})", "red"), "color"},
      {"color3.json", stroke(R"({"vertex":1})", "#f00"), "color"},
      {"position.json", stroke(R"({"position":[0,"x",0]})"), "position"},
  };
  for (const Refusal& c : cases) {
    const std::string s = dir + "/" + c.name;
    test::write_text(s, c.content);
    std::string log;
    EXPECT_EQ(test::run(test::binary() + " colorize " + q(mesh) + " -s " + q(s) + " -o " + q(out), &log), 1)
        << c.name << ": " << log;
    EXPECT_NE(log.find(s), std::string::npos) << c.name << ": " << log;
    EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << c.name << ": " << log;
    if (!c.expect.empty()) {
      EXPECT_NE(log.find(c.expect), std::string::npos) << c.name << ": " << log;
    }
    EXPECT_FALSE(fs::exists(out)) << c.name;
  }
}

using AwkwardMeshes = Workdir;

TEST_F(AwkwardMeshes, ValidButAwkwardMeshesAreColorizedCompletely) {
  const std::string s = dir + "/s.json";
  test::write_text(s, kTwoStrokes);
  // A small grid (vertices 0..) plus awkward additions.
  auto grid_obj = [](const std::string& eol) {
    std::string t;
    for (int j = 0; j <= 4; ++j)
      for (int i = 0; i <= 4; ++i) t += "v " + std::to_string(i) + " " + std::to_string(j) + " " + std::to_string((i * j) % 3 * 0.1) + eol;
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i) {
        int a = j * 5 + i + 1;
        t += "f " + std::to_string(a) + " " + std::to_string(a + 1) + " " + std::to_string(a + 6) + " " + std::to_string(a + 5) + eol;
      }
    return t;
  };
  const std::vector<std::pair<std::string, std::string>> meshes = {
      {"crlf-quads.obj", grid_obj("\r\n")},
      {"negative-indices.obj", grid_obj("\n") + "v 9 9 0\nv 10 9 0\nv 9 10 0\nf -3 -2 -1\n"},
      {"duplicate-and-zero-area.obj", grid_obj("\n") + "f 1 2 7\nf 1 2 7\nf 1 1 2\nf 3 3 3\n"},
      {"isolated-vertex.obj", grid_obj("\n") + "v 50 50 50\n"},
      {"non-manifold.obj", grid_obj("\n") + "v 0.5 0.5 3\nv 0.5 -1 1\nf 1 2 26\nf 2 1 27\n"},
      {"two-components.obj", grid_obj("\n") + "v 20 0 0\nv 21 0 0\nv 20 1 0\nf 26 27 28\n"},
  };
  for (const auto& [name, text] : meshes) {
    const std::string mesh = dir + "/" + name, out = dir + "/" + name + ".ply", fl = dir + "/" + name + ".seg";
    test::write_text(mesh, text);
    std::string log;
    ASSERT_EQ(test::run(test::binary() + " colorize -q " + q(mesh) + " -s " + q(s) + " -o " + q(out) + " --face-labels " + q(fl), &log), 0)
        << name << ": " << log;
    Mesh in = read_mesh(mesh), o = read_mesh(out);
    EXPECT_EQ(o.num_vertices(), in.num_vertices()) << name;
    EXPECT_EQ(o.face_vertices, in.face_vertices) << name;
    std::ifstream lf(fl);
    int n = 0, x;
    while (lf >> x) {
      EXPECT_GE(x, -1) << name;
      EXPECT_LE(x, 1) << name;
      ++n;
    }
    EXPECT_EQ(n, in.num_faces()) << name;
    for (const Vec3& c : *o.colors) EXPECT_TRUE(c.allFinite()) << name;
  }
}

TEST_F(AwkwardMeshes, ScalingByOneMillionOrOneMillionthChangesNothing) {
  Mesh base = test::torus(1.0, 0.35, 64, 24);
  for (Vec3& p : base.positions) p.z() *= 1.0 + 0.2 * std::sin(3 * p.x());  // some relief
  const std::string s = dir + "/s.json";
  test::write_text(s, R"({"format":"polychrome-scribbles","version":1,"strokes":[
    {"color":"#ff0000","points":[{"vertex":0},{"vertex":5}]},{"color":"#0000ff","points":[{"vertex":800},{"vertex":805}]}]})");
  std::vector<std::vector<int>> labels;
  for (double scale : {1.0, 1048576.0, 1.0 / 1048576.0, 1e6, 1e-6}) {
    Mesh m = base;
    for (Vec3& p : m.positions) p *= scale;
    const std::string mesh = dir + "/t.obj", fl = dir + "/t.seg";
    write_mesh(mesh, m);
    std::string log;
    ASSERT_EQ(test::run(test::binary() + " colorize -q --no-cache " + q(mesh) + " -s " + q(s) + " -o " + q(dir + "/o.ply") +
                            " --vertex-labels " + q(fl),
                        &log),
              0)
        << scale << ": " << log;
    std::ifstream in(fl);
    std::vector<int> l;
    int x;
    while (in >> x) l.push_back(x);
    labels.push_back(l);
  }
  auto differ = [&](int k) {
    int d = 0;
    for (size_t v = 0; v < labels[0].size(); ++v) d += labels[0][v] != labels[k][v];
    return d;
  };
  // Scaling by a power of two is exact in floating point: the labels are identical.
  EXPECT_EQ(differ(1), 0);
  EXPECT_EQ(differ(2), 0);
  // By 1e±6 the coordinates round differently, and a vertex lying exactly on a spin-image bin
  // border may change bins: at most 1% of the labels (all on the color border) may move.
  const int n = static_cast<int>(labels[0].size());
  EXPECT_LE(differ(3), n / 100);
  EXPECT_LE(differ(4), n / 100);
  std::printf("labels changed by scaling: 2^20 %d, 2^-20 %d, 1e6 %d, 1e-6 %d of %d\n", differ(1), differ(2), differ(3),
              differ(4), n);
}
