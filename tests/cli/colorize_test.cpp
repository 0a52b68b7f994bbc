// End-to-end runs of `polychrome colorize`: exit codes, outputs, atomicity, the report.
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "polychrome/io/read_mesh.h"
#include "polychrome/io/write_mesh.h"
#include "test_support.h"

using namespace polychrome;
namespace fs = std::filesystem;

using test::q;

namespace {

// Two strokes at the ends of a long grooved plate: red at x≈0.5, blue at x≈9.5.
struct Fixture {
  std::string dir, mesh, scribbles;
  Mesh m;
  Fixture() {
    dir = test::temp_dir();
    m = test::height_field(40, 8, 10, 2, [](double x, double) { return -0.3 * std::max(0.0, 1 - std::abs(x - 5) / 0.4); });
    mesh = dir + "/plate.off";
    write_mesh(mesh, m);
    scribbles = dir + "/s.json";
    test::write_text(scribbles, R"({"format":"polychrome-scribbles","version":1,"strokes":[
      {"color":"#ff0000","points":[{"position":[0.5,0.2,0]},{"position":[0.5,1.8,0]}]},
      {"color":"#0000ff","points":[{"position":[9.5,0.2,0]},{"position":[9.5,1.8,0]}]}]})");
  }
  ~Fixture() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

// A flat 10 x 2 plate of 20 x 4 cells, red strokes across x = 1 and blue across x = 9: nothing tells
// the labels apart but the distance, so the border is the tie at x = 5 (vertex column 10 of 21).
struct FlatPlate {
  std::string dir = test::temp_dir(), mesh = dir + "/plate.off", scribbles = dir + "/s.json";
  FlatPlate() {
    write_mesh(mesh, test::height_field(20, 4, 10.0, 2.0, [](double, double) { return 0.0; }));
    test::write_text(scribbles, R"({"format":"polychrome-scribbles","version":1,"strokes":[
      {"color":"#ff0000","points":[{"position":[1,0.2,0]},{"position":[1,1.8,0]}]},
      {"color":"#0000ff","points":[{"position":[9,0.2,0]},{"position":[9,1.8,0]}]}]})");
  }
  ~FlatPlate() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

}  // namespace

TEST(Cli, HelpListsSubcommandsAndExitsZero) {
  std::string out;
  EXPECT_EQ(test::run(test::binary() + " --help", &out), 0);
  EXPECT_NE(out.find("colorize"), std::string::npos);
  EXPECT_EQ(test::run(test::binary() + " colorize --help", &out), 0);
  for (const char* opt : {"--scribbles", "--output", "--face-labels", "--vertex-labels", "--basic", "--report"})
    EXPECT_NE(out.find(opt), std::string::npos) << opt;
}

TEST(Cli, BadUsageExitsTwo) {
  std::string out;
  EXPECT_EQ(test::run(test::binary(), &out), 2);
  EXPECT_EQ(test::run(test::binary() + " colorize x.off --scribbles s.json", &out), 2);  // no -o
  EXPECT_EQ(test::run(test::binary() + " colorize x.off --scribbles s.json -o out.xyz", &out), 2);
  EXPECT_EQ(test::run(test::binary() + " no-such-command", &out), 2);
}

TEST(Cli, ColorizeWritesMeshLabelsAndReport) {
  Fixture f;
  const std::string out = f.dir + "/out.ply", fl = f.dir + "/f.seg", vl = f.dir + "/v.seg", rep = f.dir + "/r.json";
  std::string log;
  ASSERT_EQ(test::run(test::binary() + " colorize -q " + q(f.mesh) + " --scribbles " + q(f.scribbles) + " -o " + q(out) +
                          " --face-labels " + q(fl) + " --vertex-labels " + q(vl) + " --report " + q(rep),
                      &log),
            0)
      << log;
  Mesh o = read_mesh(out);
  ASSERT_EQ(o.num_vertices(), f.m.num_vertices());
  ASSERT_EQ(o.num_faces(), f.m.num_faces());
  for (int v = 0; v < o.num_vertices(); ++v) EXPECT_EQ(o.positions[v].cast<float>(), f.m.positions[v].cast<float>());
  ASSERT_TRUE(o.colors.has_value());
  auto faces = test::read_ints(fl), verts = test::read_ints(vl);
  ASSERT_EQ(static_cast<int>(faces.size()), f.m.num_faces());
  ASSERT_EQ(static_cast<int>(verts.size()), f.m.num_vertices());
  // Left of the groove is red (label 0), right of it blue (label 1).
  for (int v = 0; v < o.num_vertices(); ++v) {
    double x = f.m.positions[v].x();
    if (x < 4) {
      EXPECT_EQ(verts[v], 0) << v;
      EXPECT_GT((*o.colors)[v].x(), 0.5);
    } else if (x > 6) {
      EXPECT_EQ(verts[v], 1) << v;
      EXPECT_GT((*o.colors)[v].z(), 0.5);
    }
  }
  auto r = nlohmann::json::parse(test::read_text(rep));
  EXPECT_EQ(r["vertices"], f.m.num_vertices());
  EXPECT_EQ(r["faces"], f.m.num_faces());
  EXPECT_EQ(r["labels"], 2);
  EXPECT_GE(r["constrained_vertices"].get<int>(), 4);
  EXPECT_TRUE(r.contains("preprocess_seconds"));
  EXPECT_TRUE(r.contains("solve_seconds"));
}

TEST(Cli, EveryOutputFormatKeepsOrder) {
  Fixture f;
  for (const char* ext : {".ply", ".obj", ".off", ".glb"}) {
    const std::string out = f.dir + "/out" + ext;
    std::string log;
    ASSERT_EQ(test::run(test::binary() + " colorize -q " + q(f.mesh) + " -s " + q(f.scribbles) + " -o " + q(out), &log), 0)
        << ext << ": " << log;
    if (std::string(ext) == ".glb") {
      EXPECT_GT(fs::file_size(out), 12u);
      continue;
    }
    Mesh o = read_mesh(out);
    ASSERT_EQ(o.num_vertices(), f.m.num_vertices()) << ext;
    ASSERT_EQ(o.face_vertices, f.m.face_vertices) << ext;
  }
}

TEST(Cli, BadInputExitsOneNamesTheFileAndLeavesNoOutput) {
  Fixture f;
  const std::string out = f.dir + "/out.ply", labels = f.dir + "/l.seg";
  struct Case {
    std::string mesh, scribbles, expect;
  } cases[] = {
      {f.dir + "/missing.off", f.scribbles, "missing.off"},
      {f.mesh, f.dir + "/missing.json", "missing.json"},
  };
  test::write_text(f.dir + "/bad.json", "{\"format\": \"polychrome-scribbles\", \"version\": 1, \"strokes\": [");
  test::write_text(f.dir + "/empty.json", R"({"format":"polychrome-scribbles","version":1,"strokes":[]})");
  test::write_text(f.dir + "/range.json",
                   R"({"format":"polychrome-scribbles","version":1,"strokes":[{"color":"#ff0000","points":[{"vertex":99999}]}]})");
  test::write_text(f.dir + "/empty.off", "");
  std::vector<Case> all(std::begin(cases), std::end(cases));
  all.push_back({f.mesh, f.dir + "/bad.json", "bad.json"});
  all.push_back({f.mesh, f.dir + "/empty.json", "empty.json"});
  all.push_back({f.mesh, f.dir + "/range.json", "range.json"});
  all.push_back({f.dir + "/empty.off", f.scribbles, "empty.off"});
  for (const Case& c : all) {
    std::string log;
    EXPECT_EQ(test::run(test::binary() + " colorize " + q(c.mesh) + " -s " + q(c.scribbles) + " -o " + q(out) +
                            " --face-labels " + q(labels),
                        &log),
              1)
        << c.expect << ": " << log;
    EXPECT_NE(log.find(c.expect), std::string::npos) << log;
    EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << "one line: " << log;
    EXPECT_FALSE(fs::exists(out)) << c.expect;
    EXPECT_FALSE(fs::exists(labels)) << c.expect;
  }
  // No temporary files either.
  for (auto& e : fs::directory_iterator(f.dir)) EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
}

TEST(Cli, UnwritableOutputExitsOneWithoutPartialFiles) {
  Fixture f;
  std::string log;
  // The mesh is written first; the labels then fail: the mesh must go too.
  const std::string out = f.dir + "/o.ply";
  EXPECT_EQ(test::run(test::binary() + " colorize -q " + q(f.mesh) + " -s " + q(f.scribbles) + " -o " + q(out) +
                          " --face-labels " + q(f.dir + "/no/such/dir/l.seg"),
                      &log),
            1)
      << log;
  EXPECT_NE(log.find("no/such/dir"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, SolverFailureIsAnInternalErrorExitThreeWithoutOutput) {
  // Eq. 4 taken literally (--weights literal) makes Levin's system singular on the demo camel:
  // a numerical failure on valid input is exit 3 ("internal error"), never 1 (bad input).
  const std::string dir = test::temp_dir(), out = dir + "/o.ply";
  std::string log;
  const int code = test::run(test::binary() + " colorize --weights literal -o " + q(out), &log);
  if (code == 1 && log.find("demo") != std::string::npos) GTEST_SKIP() << "no demo mesh: " << log;
  EXPECT_EQ(code, 3) << log;
  EXPECT_NE(log.find("polychrome: internal error: "), std::string::npos) << log;
  EXPECT_NE(log.find("singular"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(out));
  std::error_code ec;
  fs::remove_all(dir, ec);
}

TEST(Cli, ComponentWithoutScribbleWarnsOnceAndKeepsLabelMinusOne) {
  Fixture f;
  // A second, disconnected plate far away gets no stroke.
  Mesh two = f.m;
  const int n = two.num_vertices();
  for (int v = 0; v < n; ++v) two.positions.push_back(f.m.positions[v] + Vec3(0, 0, 50));
  for (int t = 0; t < f.m.num_faces(); ++t) {
    Tri tri = f.m.triangles[t];
    two.add_face({tri[0] + n, tri[1] + n, tri[2] + n});
  }
  const std::string mesh = f.dir + "/two.off", out = f.dir + "/o.ply", vl = f.dir + "/v.seg";
  write_mesh(mesh, two);
  std::string log;
  ASSERT_EQ(test::run(test::binary() + " colorize " + q(mesh) + " -s " + q(f.scribbles) + " -o " + q(out) +
                          " --vertex-labels " + q(vl),
                      &log),
            0)
      << log;
  EXPECT_NE(log.find(std::to_string(n) + " vertices"), std::string::npos) << log;
  auto labels = test::read_ints(vl);
  for (int v = n; v < 2 * n; ++v) EXPECT_EQ(labels[v], -1);
  Mesh o = read_mesh(out);
  for (int v = n; v < 2 * n; ++v) EXPECT_NEAR((*o.colors)[v].x(), 128 / 255.0, 1e-6);
}

TEST(Cli, RealMeshEndToEnd) {
  POLYCHROME_REQUIRE_SHARED(path, "meshes/fandisk.obj");
  Mesh m = read_mesh(path);
  const std::string dir = test::temp_dir(), s = dir + "/s.json", out = dir + "/o.obj", fl = dir + "/f.seg";
  // Three strokes given by vertex ids of the input.
  test::write_text(s, R"({"format":"polychrome-scribbles","version":1,"strokes":[
    {"color":"#ff0000","points":[{"vertex":0},{"vertex":10}]},
    {"color":"#00ff00","points":[{"vertex":3000}]},
    {"color":"#0000ff","points":[{"vertex":6000},{"vertex":6001}]}]})");
  std::string log;
  ASSERT_EQ(test::run(test::binary() + " colorize -q " + q(path) + " -s " + q(s) + " -o " + q(out) + " --face-labels " + q(fl), &log), 0)
      << log;
  Mesh o = read_mesh(out);
  EXPECT_EQ(o.num_vertices(), m.num_vertices());
  EXPECT_EQ(o.face_vertices, m.face_vertices);
  auto labels = test::read_ints(fl);
  ASSERT_EQ(static_cast<int>(labels.size()), m.num_faces());
  for (int l : labels) EXPECT_TRUE(l >= 0 && l < 3);
  // Constrained vertices keep their stroke colors exactly (within 8-bit rounding).
  EXPECT_NEAR((*o.colors)[0].x(), 1.0, 1e-6);
  EXPECT_NEAR((*o.colors)[3000].y(), 1.0, 1e-6);
  EXPECT_NEAR((*o.colors)[6000].z(), 1.0, 1e-6);
  fs::remove_all(dir);
}

// `--concavity S --concavity-convex-eta E` reach Lai et al.'s factor (ConcavityOptions): on a
// plate with a shallow concave crease at x = 3.5 and a convex one of the same angle at x = 6.5
// (slope 0.03), strokes at x = 1 (red) and x = 9 (blue), the basic method without the other part
// cues puts the border between the creases (x ≈ 5.5: both creases weaken the similarity alike);
// with the concave crease made a barrier and the convex one not (η = 0), the border moves to the
// concave crease, so everything between the creases is blue (Lai's η = 0.2 leaves it at 5.5 here:
// both creases' factors are then at the weights' floor).
TEST(Cli, ConcavityFlagsMoveTheBorderToTheConcaveCrease) {
  const std::string dir = test::temp_dir(), mesh = dir + "/creases.off", scribbles = dir + "/s.json";
  const double slope = 0.03;
  // One diagonal direction in every cell (test::height_field alternates them; there the basic
  // similarity alone already holds both creases at the weights' floor, and no factor moves them).
  std::vector<Vec3> p;
  std::vector<Tri> t;
  for (int j = 0; j <= 12; ++j)
    for (int i = 0; i <= 60; ++i) {
      const double x = 10.0 * i / 60;
      p.push_back({x, 2.0 * j / 12, x < 5 ? slope * std::abs(x - 3.5) : 3 * slope - slope * std::abs(x - 6.5)});
    }
  for (int j = 0; j < 12; ++j)
    for (int i = 0; i < 60; ++i) {
      const int a = j * 61 + i, b = a + 1, c = a + 61, d = c + 1;
      t.push_back({a, b, d});
      t.push_back({a, d, c});
    }
  write_mesh(mesh, Mesh::from_triangles(std::move(p), std::move(t)));
  test::write_text(scribbles, R"({"format":"polychrome-scribbles","version":1,"strokes":[
      {"color":"#ff0000","points":[{"position":[1,0.2,0.075]},{"position":[1,1.8,0.075]}]},
      {"color":"#0000ff","points":[{"position":[9,0.2,0.015]},{"position":[9,1.8,0.015]}]}]})");
  auto blue_between = [&](const std::string& extra) {
    const std::string vl = dir + "/v.seg";
    std::string log;
    EXPECT_EQ(test::run(test::binary() + " colorize -q --no-cache " + q(mesh) + " -s " + q(scribbles) + " -o " +
                            q(dir + "/o.ply") + " --vertex-labels " + q(vl) +
                            " --basic --minima-rule 0 --shape-diameter 0 --no-refinement " + extra,
                        &log),
              0)
        << log;
    const std::vector<int> labels = test::read_ints(vl);
    int n = 0, blue = 0;
    for (int j = 0; j <= 12; ++j)
      for (int i = 0; i <= 60; ++i) {
        const double x = 10.0 * i / 60;
        if (x <= 3.7 || x >= 6.3) continue;
        ++n;
        blue += labels.at(size_t(j) * 61 + i) == 1;
      }
    return double(blue) / n;
  };
  EXPECT_LT(blue_between(""), 0.6);
  EXPECT_GT(blue_between("--concavity 5 --concavity-convex-eta 0"), 0.95);
  std::string out;
  EXPECT_EQ(test::run(test::binary() + " colorize " + q(mesh) + " -s " + q(scribbles) + " -o " + q(dir + "/o.ply") +
                          " --concavity -1",
                      &out),
            2);
  std::error_code ec;
  fs::remove_all(dir, ec);
}

// `--bottleneck-band T` reaches BottleneckOptions (propagation/bottleneck_labels): on a plate with
// two strokes it runs and labels each half as its stroke, a band outside [0, 1] is bad usage (exit 2).
TEST(Cli, CorrectionsKeepTheirPropagatedBordersInTheCut) {
  // The demo camel draws its body in 4 strokes of one color, its head in 2 (one on either side)
  // and each leg in one: parts drawn in several strokes, not corrections (correction_strokes.h),
  // so the cut moves as many faces with --cut-keep-corrections 2 (the default) as with 0 (session
  // 9's drawing-order rule kept the body's, head's and legs' borders: the cut moved 14 faces
  // instead of 179). A body-colored stroke added on a hind leg, below the body's border, is a
  // correction: with 2 the cut then moves fewer faces than with 0 (its region keeps its borders).
  const std::string dir = test::temp_dir();
  const std::string base = test::binary() + " colorize -q --no-cache -o " + q(dir + "/o.ply");
  std::string text = test::read_text(std::string(POLYCHROME_SOURCE_DIR) + "/demo/camel.scribbles.json");
  const size_t last = text.rfind(']');
  ASSERT_NE(last, std::string::npos);
  const std::string corrected = dir + "/corrected.json";
  test::write_text(corrected, text.substr(0, last) + R"(,{"color":"#d2a866","points":[{"position":[0.091,-0.08,-0.45]},{"position":[0.091,-0.1,-0.45]}]}]})");
  auto moved = [&](const std::string& args, const std::string& name) {
    std::string log;
    EXPECT_EQ(test::run(base + args + " --no-refinement --face-labels " + q(dir + "/" + name + "-none.seg"), &log), 0) << log;
    int out[2] = {0, 0};
    for (int k : {0, 2}) {
      const std::string seg = dir + "/" + name + std::to_string(k) + ".seg";
      EXPECT_EQ(test::run(base + args + " --cut-keep-corrections " + std::to_string(k) + " --face-labels " + q(seg), &log), 0)
          << log;
      const std::vector<int> none = test::read_ints(dir + "/" + name + "-none.seg"), cut = test::read_ints(seg);
      EXPECT_EQ(cut.size(), none.size());
      for (size_t f = 0; f < std::min(cut.size(), none.size()); ++f) out[k / 2] += cut[f] != none[f];
    }
    return std::pair<int, int>(out[0], out[1]);
  };
  const auto [camel0, camel2] = moved("", "camel");
  EXPECT_GT(camel0, 0);
  EXPECT_EQ(camel2, camel0);  // no stroke of the camel is a correction
  const auto [fixed0, fixed2] = moved(" -s " + q(corrected), "fixed");
  EXPECT_GT(fixed0, 0);
  EXPECT_LT(fixed2, fixed0);  // the added stroke is one
  std::string log;
  EXPECT_EQ(test::run(base + " --cut-keep-corrections 3", &log), 2);
  std::error_code ec;
  fs::remove_all(dir, ec);
}

TEST(Cli, BottleneckBandRunsAndRejectsOutOfRange) {
  const FlatPlate plate;
  const std::string &dir = plate.dir, &mesh = plate.mesh, &scribbles = plate.scribbles;
  const std::string base = test::binary() + " colorize -q --no-cache " + q(mesh) + " -s " + q(scribbles) + " -o " +
                           q(dir + "/o.ply") + " --vertex-labels " + q(dir + "/v.seg");
  std::string log;
  ASSERT_EQ(test::run(base + " --bottleneck-band 0.5 --bottleneck-without-cotan --bottleneck-leading-two", &log), 0)
      << log;
  const std::vector<int> labels = test::read_ints(dir + "/v.seg");
  ASSERT_EQ(labels.size(), size_t(21 * 5));
  for (size_t v = 0; v < labels.size(); ++v)  // the border at x = 5 (column 10) is a tie
    if (v % 21 != 10) {
      EXPECT_EQ(labels[v], v % 21 < 10 ? 0 : 1) << "vertex " << v;
    }
  EXPECT_EQ(test::run(base + " --bottleneck-band 1.5", &log), 2);
}

// `--border-choice G[,G...]` reaches BorderChoiceOptions (propagation/border_cost): on the demo
// camel the plain reading's borders are cheaper than those of distance compensation 1, so
// `--distance-compensation 1 --border-choice 0` gives the plain labels, unlike
// `--distance-compensation 1` alone; a negative strength is bad usage (exit 2).
TEST(Cli, BorderChoiceKeepsTheCheaperReading) {
  const std::string dir = test::temp_dir();
  const std::string base = test::binary() + " colorize -q --no-cache -o " + q(dir + "/o.ply");
  std::string log;
  ASSERT_EQ(test::run(base + " --face-labels " + q(dir + "/plain.seg"), &log), 0) << log;
  ASSERT_EQ(test::run(base + " --distance-compensation 1 --face-labels " + q(dir + "/g1.seg"), &log), 0) << log;
  ASSERT_EQ(test::run(base + " --distance-compensation 1 --border-choice 0.5,0 --face-labels " + q(dir + "/chosen.seg"),
                      &log),
            0)
      << log;
  const std::vector<int> plain = test::read_ints(dir + "/plain.seg"), g1 = test::read_ints(dir + "/g1.seg"),
                         chosen = test::read_ints(dir + "/chosen.seg");
  ASSERT_EQ(g1.size(), plain.size());
  EXPECT_NE(g1, plain);
  EXPECT_EQ(chosen, plain);
  EXPECT_EQ(test::run(base + " --border-choice -1", &log), 2);
  std::error_code ec;
  fs::remove_all(dir, ec);
}

TEST(Cli, PriorFlagsReachTheSolveAndRejectOutOfRange) {
  // On the flat plate no feature tells the labels apart (no ray hits: the shape diameter is
  // constant, the curvature 0), so the prior pulls every vertex towards both labels alike: the
  // colors move towards the mix (the file changes), the labels stay but for the tie at the middle.
  const FlatPlate plate;
  const std::string &dir = plate.dir, &mesh = plate.mesh, &scribbles = plate.scribbles;
  const std::string base = test::binary() + " colorize -q --no-cache " + q(mesh) + " -s " + q(scribbles) +
                           " --vertex-labels " + q(dir + "/v.seg");
  std::string log;
  ASSERT_EQ(test::run(base + " -o " + q(dir + "/without.ply"), &log), 0) << log;
  const std::vector<int> without = test::read_ints(dir + "/v.seg");
  ASSERT_EQ(test::run(base + " -o " + q(dir + "/with.ply") + " --prior 0.1 --prior-gate 0 --prior-confident 0", &log), 0)
      << log;
  const std::vector<int> with = test::read_ints(dir + "/v.seg");
  ASSERT_EQ(with.size(), without.size());
  for (size_t v = 0; v < with.size(); ++v)  // the border at x = 5 (column 10) is a tie
    if (v % 21 != 10) {
      EXPECT_EQ(with[v], without[v]) << "vertex " << v;
    }
  EXPECT_NE(test::read_text(dir + "/with.ply"), test::read_text(dir + "/without.ply"));
  EXPECT_EQ(test::run(base + " -o " + q(dir + "/bad.ply") + " --prior 0.1 --prior-confident 1.5", &log), 2);
  EXPECT_EQ(test::run(base + " -o " + q(dir + "/bad.ply") + " --prior -1", &log), 2);
}
