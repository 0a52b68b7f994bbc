// End-to-end: `polychrome colorize --crisp` and `-o OUT.3mf`, read back as a client would: the
// 3MF by Python's zipfile + XML (tests/tools/read_3mf.py), and sliced by PrusaSlicer on the
// command line (skipped, saying so, when prusa-slicer is not installed).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "polychrome/io/read_mesh.h"
#include "polychrome/io/write_mesh.h"
#include "test_support.h"

using namespace polychrome;
namespace fs = std::filesystem;

using test::q;

namespace {

/// A closed cube [-1, 1]³, each side an n × n grid (welded vertices, outward CCW).
Mesh grid_cube(int n) {
  std::map<std::array<int, 3>, int> ids;
  Mesh m;
  const auto vid = [&](std::array<int, 3> g) {
    auto [it, inserted] = ids.emplace(g, m.num_vertices());
    if (inserted) m.positions.emplace_back(2.0 * g[0] / n - 1, 2.0 * g[1] / n - 1, 2.0 * g[2] / n - 1);
    return it->second;
  };
  std::vector<Tri> tris;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int u = (axis + 1) % 3, w = (axis + 2) % 3;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          std::array<int, 3> g[4];
          const int du[4] = {0, 1, 1, 0}, dw[4] = {0, 0, 1, 1};
          for (int c = 0; c < 4; ++c) {
            g[c][axis] = side * n;
            g[c][u] = i + du[c];
            g[c][w] = j + dw[c];
          }
          int v[4];
          for (int c = 0; c < 4; ++c) v[c] = vid(g[c]);
          // (u, w, axis) is right-handed: CCW seen from +axis on side 1, reversed on side 0.
          if (side == 1) tris.push_back({v[0], v[1], v[2]}), tris.push_back({v[0], v[2], v[3]});
          else tris.push_back({v[0], v[2], v[1]}), tris.push_back({v[0], v[3], v[2]});
        }
    }
  return Mesh::from_triangles(std::move(m.positions), std::move(tris));
}

struct CubeRun {
  std::string dir, mesh, scribbles;
  CubeRun() {
    dir = test::temp_dir();
    mesh = dir + "/cube.off";
    write_mesh(mesh, grid_cube(10));
    // Red on the bottom face, blue on the top face: the border runs around the sides.
    scribbles = dir + "/s.json";
    test::write_text(scribbles, R"({"format":"polychrome-scribbles","version":1,"strokes":[
      {"color":"#ff0000","points":[{"position":[-0.5,0.1,-1]},{"position":[0.5,0.1,-1]}]},
      {"color":"#0000ff","points":[{"position":[-0.5,0.1,1]},{"position":[0.5,0.1,1]}]}]})");
  }
  ~CubeRun() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  int colorize(const std::string& out, const std::string& extra, std::string* log = nullptr) const {
    return test::run(test::binary() + " colorize " + q(mesh) + " -s " + q(scribbles) + " -o " + q(out) +
                         " --no-cache -q --basic " + extra,
                     log);
  }
};

struct Read3mf {
  std::string unit, colors;
  int vertices = 0, triangles = 0;
  double extent = 0;
  std::vector<std::array<int, 3>> rows;  // p1, mmu_segmentation state, paint_color state
  std::vector<std::array<double, 2>> z;   // lowest, highest z above the model's bottom
};

Read3mf read_3mf(const std::string& path) {
  std::string out;
  Read3mf r;
  const int rc = test::run("python3 " + q(std::string(POLYCHROME_SOURCE_DIR) + "/tests/tools/read_3mf.py") + " " + q(path), &out);
  EXPECT_EQ(rc, 0) << out;
  std::istringstream in(out);
  std::string header;
  std::getline(in, header);
  std::istringstream h(header);
  std::string field;
  while (h >> field) {
    const auto eq = field.find('=');
    const std::string key = field.substr(0, eq), value = field.substr(eq + 1);
    if (key == "unit") r.unit = value;
    if (key == "vertices") r.vertices = std::stoi(value);
    if (key == "triangles") r.triangles = std::stoi(value);
    if (key == "extent") r.extent = std::stod(value);
    if (key == "colors") r.colors = value;
  }
  std::array<int, 3> row;
  std::array<double, 2> z;
  while (in >> row[0] >> row[1] >> row[2] >> z[0] >> z[1]) r.rows.push_back(row), r.z.push_back(z);
  return r;
}

}  // namespace

TEST(CrispExport, PlyHasFaceColorsOfTheRegionsAndTheInputVerticesFirst) {
  CubeRun run;
  const std::string out = run.dir + "/crisp.ply", labels = run.dir + "/crisp.seg";
  std::string log;
  ASSERT_EQ(run.colorize(out, "--crisp --face-labels " + q(labels), &log), 0) << log;
  Mesh in = read_mesh(run.mesh), m = read_mesh(out);
  ASSERT_GT(m.num_vertices(), in.num_vertices());
  for (int v = 0; v < in.num_vertices(); ++v) ASSERT_LT((m.positions[v] - in.positions[v]).norm(), 1e-6);
  const std::vector<int> l = test::read_ints(labels);
  ASSERT_EQ(l.size(), static_cast<size_t>(m.num_faces()));
  // The face colors in the file: parse the binary PLY's face records (uchar n, 3 int, 3 uchar).
  const std::string bytes = test::read_text(out);
  const size_t body = bytes.find("end_header\n") + 11;
  ASSERT_NE(bytes.find("property uchar red\nproperty uchar green\nproperty uchar blue\nend_header"), std::string::npos);
  size_t at = body + static_cast<size_t>(m.num_vertices()) * (12 + 3);
  int red = 0, blue = 0;
  for (int f = 0; f < m.num_faces(); ++f) {
    ASSERT_EQ(static_cast<unsigned char>(bytes[at]), 3);
    const unsigned char r = bytes[at + 13], g = bytes[at + 14], b = bytes[at + 15];
    at += 16;
    EXPECT_EQ(g, 0);
    if (l[f] == 0) {
      EXPECT_TRUE(r == 255 && b == 0) << "face " << f;
    }
    if (l[f] == 1) {
      EXPECT_TRUE(r == 0 && b == 255) << "face " << f;
    }
    red += l[f] == 0, blue += l[f] == 1;
  }
  EXPECT_EQ(at, bytes.size());
  EXPECT_GT(red, 100);
  EXPECT_GT(blue, 100);
  // Crisp: every triangle of the bottom face is red, of the top face blue.
  for (int f = 0; f < m.num_faces(); ++f) {
    const Tri& t = m.triangles[f];
    const double z = (m.positions[t[0]].z() + m.positions[t[1]].z() + m.positions[t[2]].z()) / 3;
    if (z < -0.999) {
      EXPECT_EQ(l[f], 0);
    }
    if (z > 0.999) {
      EXPECT_EQ(l[f], 1);
    }
  }
}

TEST(CrispExport, ObjWritesOneMaterialPerRegionWithAnMtlBesideIt) {
  CubeRun run;
  const std::string out = run.dir + "/crisp.obj";
  ASSERT_EQ(run.colorize(out, "--crisp"), 0);
  const std::string obj = test::read_text(out), mtl = test::read_text(run.dir + "/crisp.mtl");
  EXPECT_NE(obj.find("mtllib crisp.mtl\n"), std::string::npos);
  const auto count = [&](const std::string& s, const std::string& what) {
    int n = 0;
    for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count(obj, "usemtl region_0\n"), 1);
  EXPECT_EQ(count(obj, "usemtl region_1\n"), 1);
  EXPECT_NE(mtl.find("newmtl region_0\nKd 1 0 0\n"), std::string::npos) << mtl;
  EXPECT_NE(mtl.find("newmtl region_1\nKd 0 0 1\n"), std::string::npos) << mtl;
  // Nothing else is left in the folder (no temporaries).
  int files = 0;
  for (const auto& e : fs::directory_iterator(run.dir)) files += e.path().extension() == ".obj" || e.path().extension() == ".mtl";
  EXPECT_EQ(files, 2);
}

TEST(CrispExport, ThreeMfReadsBackWithEveryTriangleOnItsLabelsExtruder) {
  CubeRun run;
  for (const std::string mode : {"", "--crisp"}) {
    const std::string out = run.dir + "/cube.3mf", labels = run.dir + "/labels.seg";
    std::string log;
    ASSERT_EQ(run.colorize(out, mode + " --scale-to 20 --face-labels " + q(labels), &log), 0) << log;
    const Read3mf r = read_3mf(out);
    EXPECT_EQ(r.unit, "millimeter");
    EXPECT_NEAR(r.extent, 20.0, 1e-4);
    EXPECT_EQ(r.colors, "#FF0000,#0000FF");
    const std::vector<int> l = test::read_ints(labels);
    ASSERT_EQ(r.rows.size(), l.size()) << mode;  // the cube's input faces are triangles
    std::set<int> states;
    for (size_t t = 0; t < l.size(); ++t) {
      ASSERT_GE(l[t], 0);
      EXPECT_EQ(r.rows[t][0], l[t]) << "p1 of triangle " << t;
      EXPECT_EQ(r.rows[t][1], l[t] + 1) << "mmu_segmentation of triangle " << t;
      EXPECT_EQ(r.rows[t][2], l[t] + 1) << "paint_color of triangle " << t;
      states.insert(r.rows[t][1]);
    }
    EXPECT_EQ(states, (std::set<int>{1, 2}));
    if (mode.empty()) {
      EXPECT_EQ(r.triangles, read_mesh(run.mesh).num_triangles());
    } else {
      EXPECT_GT(r.triangles, read_mesh(run.mesh).num_triangles());
    }
  }
}

TEST(CrispExport, MoreThanSixteenLabelsAreRefusedForThreeMf) {
  CubeRun run;
  std::string strokes;
  for (int k = 0; k < 17; ++k) {
    char color[8];
    std::snprintf(color, sizeof color, "#%02x%02x%02x", 10 * k, 255 - 10 * k, 7 * k);
    const double x = -0.9 + 0.1 * k;
    strokes += std::string(k ? "," : "") + R"({"color":")" + color + R"(","points":[{"position":[)" +
               std::to_string(x) + ",0,-1]}]}";
  }
  test::write_text(run.scribbles, R"({"format":"polychrome-scribbles","version":1,"strokes":[)" + strokes + "]}");
  std::string log;
  EXPECT_EQ(run.colorize(run.dir + "/many.3mf", "", &log), 1);
  EXPECT_NE(log.find("at most 16"), std::string::npos) << log;
  EXPECT_FALSE(test::file_exists(run.dir + "/many.3mf"));
  // Other formats take them.
  EXPECT_EQ(run.colorize(run.dir + "/many.ply", "--crisp", &log), 0) << log;
}

TEST(CrispExport, PrusaSlicerPrintsEachRegionWithItsExtruder) {
  if (test::run("command -v prusa-slicer >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "prusa-slicer is not installed (scripts/install-deps installs it): skipping the slicer check";
  CubeRun run;
  const std::string out = run.dir + "/cube.3mf", gcode = run.dir + "/cube.gcode";
  ASSERT_EQ(run.colorize(out, "--crisp --scale-to 20"), 0);
  // The height of the border in print coordinates (the slicer puts the lowest point on the bed):
  // red triangles reach up to z_red_top, blue ones down to z_blue_bottom.
  const Read3mf r = read_3mf(out);
  double red_top = -1e9, blue_bottom = 1e9;
  for (size_t t = 0; t < r.rows.size(); ++t) {
    if (r.rows[t][1] == 1) red_top = std::max(red_top, r.z[t][1]);
    if (r.rows[t][1] == 2) blue_bottom = std::min(blue_bottom, r.z[t][0]);
  }
  std::string log;
  ASSERT_GT(blue_bottom, 3.0);
  ASSERT_LT(red_top, 17.0);
  // Two extruders, no wipe tower: every extrusion move is the object's.
  const std::string cmd = "prusa-slicer --export-gcode " + q(out) +
                          " --nozzle-diameter 0.4,0.4 --layer-height 0.3 --first-layer-height 0.3 "
                          "--no-wipe-tower --skirts 0 --brim-width 0 -o " + q(gcode);
  ASSERT_EQ(test::run("timeout 600 " + cmd, &log), 0) << log;
  std::ifstream in(gcode);
  ASSERT_TRUE(in) << gcode;
  std::string line, type;
  int tool = 0;
  double z = 0, e = 0;
  bool relative = false;
  std::map<double, std::set<int>> tools_at;  // layer z → tools that extruded there
  while (std::getline(in, line)) {
    if (line.rfind(";TYPE:", 0) == 0) type = line.substr(6);
    else if (line.rfind(";Z:", 0) == 0) z = std::stod(line.substr(3));
    else if (line.size() >= 2 && line[0] == 'T' && std::isdigit(static_cast<unsigned char>(line[1]))) tool = std::stoi(line.substr(1));
    else if (line.rfind("M83", 0) == 0) relative = true;
    else if (line.rfind("M82", 0) == 0) relative = false;
    else if (line.rfind("G92", 0) == 0 && line.find(" E") != std::string::npos) e = std::stod(line.substr(line.find(" E") + 2));
    else if (line.rfind("G1 ", 0) == 0 && line.find(" E") != std::string::npos &&
             (line.find(" X") != std::string::npos || line.find(" Y") != std::string::npos)) {
      const double value = std::stod(line.substr(line.find(" E") + 2));
      const double delta = relative ? value : value - e;
      if (!relative) e = value;
      if (delta > 0 && type != "Custom" && type != "Wipe tower" && type != "Skirt/Brim") tools_at[z].insert(tool);
    }
  }
  ASSERT_GT(tools_at.size(), 30u) << "too few layers in " << gcode;
  std::set<int> used;
  int low_layers = 0, high_layers = 0;
  for (const auto& [layer_z, tools] : tools_at) {
    used.insert(tools.begin(), tools.end());
    if (layer_z < blue_bottom - 1.0) {  // only red exists at this height
      EXPECT_EQ(tools, std::set<int>{0}) << "layer z = " << layer_z;
      ++low_layers;
    }
    if (layer_z > red_top + 1.0) {  // only blue
      EXPECT_EQ(tools, std::set<int>{1}) << "layer z = " << layer_z;
      ++high_layers;
    }
  }
  EXPECT_EQ(used, (std::set<int>{0, 1}));
  EXPECT_GT(low_layers, 5);
  EXPECT_GT(high_layers, 5);
}
