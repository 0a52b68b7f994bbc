// End-to-end runs of `polychrome render` and `polychrome analyze`.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "polychrome/io/read_mesh.h"
#include "polychrome/io/write_mesh.h"
#include "render_mesh.h"
#include "test_support.h"

using namespace polychrome;
namespace fs = std::filesystem;

using test::q;

namespace {

// A V groove along y at x = 5 (depth 0.3, half width 0.4) across a 10 × 2 plate: a valley.
double groove(double x, double) { return -0.3 * std::max(0.0, 1 - std::abs(x - 5) / 0.4); }

struct Fixture {
  std::string dir, sphere, gray_sphere, plate;
  Mesh sphere_mesh = test::icosphere(3);
  Mesh plate_mesh = test::height_field(80, 16, 10, 2, groove);
  Fixture() {
    dir = test::temp_dir();
    sphere = dir + "/sphere.ply";
    std::vector<Vec3> red(sphere_mesh.num_vertices(), Vec3(1, 0, 0));
    write_mesh(sphere, sphere_mesh, &red);
    gray_sphere = dir + "/gray.off";
    write_mesh(gray_sphere, sphere_mesh);
    plate = dir + "/plate.off";
    write_mesh(plate, plate_mesh);
  }
  ~Fixture() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  std::string bin() const { return test::binary() + " "; }
};

struct Png {
  std::vector<uint8_t> rgba;
  int w = 0, h = 0;
  explicit Png(const std::string& path) { rgba = read_png(path, &w, &h); }
  const uint8_t* at(int x, int y) const { return &rgba[(static_cast<size_t>(y) * w + x) * 4]; }
};

int count_lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

/// Runs `analyze` and reads the colored mesh back; fails the test when anything is off.
Mesh analyze(const Fixture& f, const std::string& mesh, const std::string& show, const std::string& extra = "") {
  const std::string out = f.dir + "/" + show + ".ply";
  std::string log;
  EXPECT_EQ(test::run(f.bin() + "analyze -q " + q(mesh) + " --show " + show + " -o " + q(out) + " " + extra, &log), 0)
      << log;
  Mesh m = read_mesh(out);
  EXPECT_TRUE(m.colors.has_value());
  if (!m.colors) m.colors = std::vector<Vec3>(m.num_vertices(), Vec3::Zero());
  for (const Vec3& c : *m.colors) EXPECT_TRUE(c.allFinite() && c.minCoeff() >= 0 && c.maxCoeff() <= 1);
  return m;
}

double luminance(const Vec3& c) { return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]; }

}  // namespace

TEST(RenderCli, WritesAPictureOfTheRequestedSize) {
  Fixture f;
  const std::string out = f.dir + "/out.png";
  std::string log;
  ASSERT_EQ(test::run(f.bin() + "render " + q(f.sphere) + " -o " + q(out) + " --size 120x90 --view iso", &log), 0) << log;
  Png p(out);
  ASSERT_EQ(p.w, 120);
  ASSERT_EQ(p.h, 90);
  EXPECT_GT(p.at(60, 45)[0], 100);
  EXPECT_LT(p.at(60, 45)[1], 20);
  for (auto [x, y] : {std::pair{0, 0}, {119, 89}}) EXPECT_EQ(p.at(x, y)[0] + p.at(x, y)[1] + p.at(x, y)[2], 3 * 255);
  // Nothing but the input meshes and the picture in the folder (no temporary left).
  int files = 0;
  for (auto& e : fs::directory_iterator(f.dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 4);
}

TEST(RenderCli, DefaultSizeBackgroundAnglesAndGrayWithoutColors) {
  Fixture f;
  const std::string out = f.dir + "/gray.png";
  std::string log;
  ASSERT_EQ(test::run(f.bin() + "render " + q(f.gray_sphere) + " -o " + q(out) +
                          " --background '#000000' --azimuth 30 --elevation -20",
                      &log),
            0)
      << log;
  Png p(out);
  EXPECT_EQ(p.w, 1024);
  EXPECT_EQ(p.h, 1024);
  EXPECT_EQ(p.at(0, 0)[0] + p.at(0, 0)[1] + p.at(0, 0)[2], 0);
  const uint8_t* c = p.at(512, 512);
  EXPECT_GT(c[0], 60);
  EXPECT_NEAR(c[0], c[1], 1);
  EXPECT_NEAR(c[1], c[2], 1);
}

TEST(RenderCli, DrawsScribblesOverTheMesh) {
  Fixture f;
  const std::string s = f.dir + "/s.json", out = f.dir + "/s.png";
  // A red stroke across the front of the gray sphere (from +z), left to right.
  test::write_text(s, R"({"format":"polychrome-scribbles","version":1,"strokes":[
    {"color":"#ff0000","points":[{"position":[-0.6,0,0.8]},{"position":[0,0,1]},{"position":[0.6,0,0.8]}]}]})");
  std::string log;
  ASSERT_EQ(test::run(f.bin() + "render " + q(f.gray_sphere) + " -s " + q(s) + " -o " + q(out) + " --size 100x100", &log), 0)
      << log;
  Png p(out);
  auto red = [&](int x, int y) { return p.at(x, y)[0] > p.at(x, y)[1] + 60; };
  EXPECT_TRUE(red(50, 50));
  EXPECT_TRUE(red(30, 50));
  EXPECT_FALSE(red(50, 25));  // gray above and below the stroke
  EXPECT_FALSE(red(50, 75));
  test::write_text(s, R"({"format":"polychrome-scribbles","version":1,"strokes":[{"color":"#ff0000","points":[{"vertex":100000}]}]})");
  std::error_code ec;
  fs::remove(out, ec);
  EXPECT_EQ(test::run(f.bin() + "render " + q(f.gray_sphere) + " -s " + q(s) + " -o " + q(out), &log), 1) << log;
  EXPECT_NE(log.find("s.json"), std::string::npos) << log;
  EXPECT_FALSE(test::file_exists(out));
}

TEST(RenderCli, BadUsageExitsTwo) {
  Fixture f;
  const std::string out = f.dir + "/u.png";
  for (const std::string& args :
       {"render " + q(f.sphere), "render " + q(f.sphere) + " -o " + q(f.dir + "/u.jpg"),
        "render " + q(f.sphere) + " -o " + q(out) + " --size 0x10", "render " + q(f.sphere) + " -o " + q(out) + " --size big",
        "render " + q(f.sphere) + " -o " + q(out) + " --view sideways",
        "render " + q(f.sphere) + " -o " + q(out) + " --background red",
        "render " + q(f.sphere) + " -o " + q(out) + " --elevation 100",
        "analyze " + q(f.sphere) + " -o " + q(f.dir + "/a.ply") + " --show everything",
        "analyze " + q(f.sphere) + " -o " + q(f.dir + "/a.txt") + " --show curvature",
        "analyze " + q(f.sphere) + " --show curvature"}) {
    std::string log;
    EXPECT_EQ(test::run(f.bin() + args, &log), 2) << args << "\n" << log;
  }
  EXPECT_FALSE(test::file_exists(out));
  EXPECT_FALSE(test::file_exists(f.dir + "/a.ply"));
}

TEST(RenderCli, BadInputExitsOneWithOneLineAndNoOutput) {
  Fixture f;
  test::write_text(f.dir + "/bad.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n");  // truncated
  const std::string out = f.dir + "/o.png", ply = f.dir + "/o.ply";
  struct Case {
    std::string args, mentions, output;
  };
  for (const Case& c : std::vector<Case>{
           {"render " + q(f.dir + "/absent.ply") + " -o " + q(out), "absent.ply", out},
           {"render " + q(f.dir + "/bad.off") + " -o " + q(out), "bad.off", out},
           {"render " + q(f.sphere) + " -o " + q(f.dir + "/no/such/dir/o.png"), "o.png", f.dir + "/no/such/dir/o.png"},
           {"analyze " + q(f.dir + "/bad.off") + " --show curvature -o " + q(ply), "bad.off", ply},
           {"analyze " + q(f.dir + "/bad.off") + " --show valleys -o " + q(out), "bad.off", out},
           {"analyze " + q(f.plate) + " --show valleys -o " + q(ply) + " --scribbles " + q(f.dir + "/absent.json"),
            "absent.json", ply}}) {
    std::string log;
    EXPECT_EQ(test::run(f.bin() + c.args, &log), 1) << c.args << "\n" << log;
    EXPECT_EQ(count_lines(log), 1) << log;
    EXPECT_NE(log.find(c.mentions), std::string::npos) << log;
    EXPECT_EQ(log.rfind("polychrome: ", 0), 0u) << log;
    EXPECT_FALSE(test::file_exists(c.output)) << c.args;
  }
}

TEST(AnalyzeCli, CurvatureOfASphereIsUniformlyConvexRed) {
  Fixture f;
  Mesh m = analyze(f, f.sphere, "curvature");
  ASSERT_EQ(m.num_vertices(), f.sphere_mesh.num_vertices());
  ASSERT_EQ(m.num_faces(), f.sphere_mesh.num_faces());
  for (int v = 0; v < m.num_vertices(); ++v) {
    EXPECT_EQ(m.positions[v].cast<float>(), f.sphere_mesh.positions[v].cast<float>());
    const Vec3& c = (*m.colors)[v];
    // H = 1 > 0 everywhere: the red end of the map (dark red, #67001f).
    EXPECT_GT(c[0], 0.3) << v;
    EXPECT_GT(c[0], 2 * std::max(c[1], c[2])) << v;
  }
}

TEST(AnalyzeCli, CurvatureOfAGrooveIsBlueInTheGrooveAndWhiteOnTheFlat) {
  Fixture f;
  Mesh m = analyze(f, f.plate, "curvature");
  ASSERT_EQ(m.num_vertices(), f.plate_mesh.num_vertices());
  int groove_bottom = 0;
  for (int v = 0; v < m.num_vertices(); ++v) {
    const Vec3& p = f.plate_mesh.positions[v], c = (*m.colors)[v];
    const bool inner = p.y() > 0.3 && p.y() < 1.7;  // away from the plate's border
    if (inner && std::abs(p.x() - 5) < 1e-9) {
      EXPECT_GT(c[2], 2 * c[0] + 0.1) << "groove bottom " << v;  // concave: blue
      ++groove_bottom;
    }
    if (inner && std::abs(p.x() - 5) > 1.5 && p.x() > 1 && p.x() < 9) {
      EXPECT_GT(c.minCoeff(), 0.85) << "flat " << v;
    }
  }
  EXPECT_GT(groove_bottom, 5);
}

TEST(AnalyzeCli, ValleysFollowTheGroove) {
  Fixture f;
  Mesh m = analyze(f, f.plate, "valleys");
  ASSERT_EQ(m.num_vertices(), f.plate_mesh.num_vertices());
  auto red = [](const Vec3& c) { return c[0] > c[1] + 0.3; };
  int near = 0, far = 0;
  for (int v = 0; v < m.num_vertices(); ++v) {
    const double d = std::abs(f.plate_mesh.positions[v].x() - 5);
    if (red((*m.colors)[v]) && d < 0.5) ++near;
    if (red((*m.colors)[v]) && d > 1.5) ++far;
  }
  EXPECT_GT(near, 0);
  EXPECT_EQ(far, 0);
}

TEST(AnalyzeCli, FeatureLinesFromScribblesCountAsValleys) {
  Fixture f;
  const std::string s = f.dir + "/lines.json";
  test::write_text(s, R"({"format":"polychrome-scribbles","version":1,"strokes":[],
    "feature_lines":[{"points":[{"position":[2,0.1,0]},{"position":[2,1.9,0]}]}]})");
  Mesh m = analyze(f, f.plate, "valleys", "--scribbles " + q(s));
  int at_line = 0;
  for (int v = 0; v < m.num_vertices(); ++v)
    if ((*m.colors)[v][0] > (*m.colors)[v][1] + 0.3 && std::abs(f.plate_mesh.positions[v].x() - 2) < 0.3) ++at_line;
  EXPECT_GT(at_line, 5);
}

TEST(AnalyzeCli, SimilarityIsDarkerAcrossTheGroove) {
  Fixture f;
  Mesh m = analyze(f, f.plate, "similarity");
  ASSERT_EQ(m.num_vertices(), f.plate_mesh.num_vertices());
  double groove_sum = 0, flat_sum = 0;
  int groove_n = 0, flat_n = 0;
  for (int v = 0; v < m.num_vertices(); ++v) {
    const double d = std::abs(f.plate_mesh.positions[v].x() - 5);
    const double l = luminance((*m.colors)[v]);
    if (d < 0.45) groove_sum += l, ++groove_n;
    if (d > 2.5) flat_sum += l, ++flat_n;
  }
  ASSERT_GT(groove_n, 0);
  ASSERT_GT(flat_n, 0);
  EXPECT_LT(groove_sum / groove_n, flat_sum / flat_n - 0.1);
}

TEST(AnalyzeCli, FieldWritesEveryVertexAndAPicture) {
  Fixture f;
  Mesh m = analyze(f, f.plate, "field");
  ASSERT_EQ(m.num_vertices(), f.plate_mesh.num_vertices());
  ASSERT_EQ(m.num_faces(), f.plate_mesh.num_faces());
  // Some vertex has a defined direction (not the undefined gray) near the valley.
  bool any = false;
  for (int v = 0; v < m.num_vertices(); ++v)
    any |= ((*m.colors)[v] - Vec3(0.5, 0.5, 0.5)).norm() > 0.1;
  EXPECT_TRUE(any);
  const std::string png = f.dir + "/field.png";
  std::string log;
  ASSERT_EQ(test::run(f.bin() + "analyze -q " + q(f.plate) + " --show field -o " + q(png) + " --size 64x48 --view front", &log), 0)
      << log;
  Png p(png);
  EXPECT_EQ(p.w, 64);
  EXPECT_EQ(p.h, 48);
}
