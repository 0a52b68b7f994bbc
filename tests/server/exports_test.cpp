// The region exports over HTTP: ?crisp=1 on the mesh downloads, /api/mesh.3mf (read back with
// Python's zipfile, as a slicer would) and /api/crisp-geometry for the app's crisp view.
#include <cstring>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "polychrome/io/read_mesh.h"
#include "server_fixture.h"

namespace polychrome::test {
namespace {

constexpr const char* kJson = "application/json";

struct CrispGeometry {
  uint32_t magic = 0, version = 0, V = 0, T = 0, K = 0;
  std::vector<float> positions;
  std::vector<uint32_t> triangles, faces;
  std::vector<int32_t> labels;
  std::vector<unsigned char> rgb;
};

CrispGeometry parse(const std::string& b) {
  CrispGeometry g;
  uint32_t h[6];
  EXPECT_GE(b.size(), sizeof h);
  std::memcpy(h, b.data(), sizeof h);
  g.magic = h[0], g.version = h[1], g.V = h[2], g.T = h[3], g.K = h[4];
  size_t at = sizeof h;
  const auto take = [&](auto& vec, size_t n) {
    vec.resize(n);
    const size_t bytes = n * sizeof(vec[0]);
    EXPECT_LE(at + bytes, b.size());
    if (bytes > 0 && at + bytes <= b.size()) std::memcpy(vec.data(), b.data() + at, bytes);
    at += bytes;
  };
  take(g.positions, 3 * size_t(g.V));
  take(g.triangles, 3 * size_t(g.T));
  take(g.faces, g.T);
  take(g.labels, g.T);
  take(g.rgb, 3 * size_t(g.K));
  EXPECT_EQ((at + 3) / 4 * 4, b.size());
  return g;
}

TEST(HttpExports, CrispGeometryCutsTheSphereIntoTwoRegions) {
  RunningServer srv;
  ASSERT_TRUE(srv.ready());
  auto c = srv.client();
  const Mesh m = server_mesh();
  auto put = c.Put("/api/scribbles", two_strokes_json(m), kJson);
  ASSERT_EQ(put->status, 200) << put->body;
  auto r = c.Get("/api/crisp-geometry");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/octet-stream");
  const CrispGeometry g = parse(r->body);
  EXPECT_EQ(g.magic, 0x4D4F4547u);
  EXPECT_EQ(g.version, 2u);
  EXPECT_EQ(g.K, 2u);
  ASSERT_GT(g.V, 642u);
  ASSERT_GT(g.T, 1280u);
  // The input's vertices come first, unchanged.
  for (int v = 0; v < 642; ++v)
    for (int k = 0; k < 3; ++k) ASSERT_EQ(g.positions[3 * v + k], static_cast<float>(m.positions[v][k]));
  EXPECT_EQ(std::vector<unsigned char>(g.rgb.begin(), g.rgb.end()), (std::vector<unsigned char>{255, 0, 0, 0, 0, 255}));
  // The stroked faces lie in their strokes' regions; every triangle's face is an input face.
  std::set<int> labels;
  for (uint32_t t = 0; t < g.T; ++t) {
    ASSERT_LT(g.faces[t], 1280u);
    labels.insert(g.labels[t]);
    if (g.faces[t] == 0u) {
      EXPECT_EQ(g.labels[t], 0);
    }
    if (g.faces[t] == static_cast<uint32_t>(far_face(m))) {
      EXPECT_EQ(g.labels[t], 1);
    }
  }
  EXPECT_EQ(labels, (std::set<int>{0, 1}));
}

TEST(HttpExports, CrispPlyHasFaceColorsAndThreeMfReadsBack) {
  RunningServer srv;
  ASSERT_TRUE(srv.ready());
  auto c = srv.client();
  ASSERT_EQ(c.Put("/api/scribbles", two_strokes_json(server_mesh()), kJson)->status, 200);
  auto ply = c.Get("/api/mesh.ply?crisp=1");
  ASSERT_EQ(ply->status, 200) << ply->body;
  EXPECT_NE(ply->get_header_value("Content-Disposition").find("sphere-crisp.ply"), std::string::npos);
  EXPECT_NE(ply->body.find("property uchar blue\nend_header"), std::string::npos);
  Mesh back = read_mesh_from_memory(ply->body, "crisp.ply");
  EXPECT_GT(back.num_vertices(), 642);
  // Without crisp=1 the download is the plain colored mesh as before.
  auto plain = c.Get("/api/mesh.ply");
  EXPECT_EQ(read_mesh_from_memory(plain->body, "plain.ply").num_vertices(), 642);
  EXPECT_EQ(plain->body.find("property uchar blue\nend_header"), std::string::npos);

  for (const std::string query : {"", "?crisp=1"}) {
    auto tmf = c.Get("/api/mesh.3mf" + query);
    ASSERT_EQ(tmf->status, 200) << tmf->body;
    EXPECT_EQ(tmf->get_header_value("Content-Type"), "model/3mf");
    const std::string path = srv.root + "/download.3mf";
    write_text(path, tmf->body);
    std::string out;
    ASSERT_EQ(run("python3 '" + std::string(POLYCHROME_SOURCE_DIR) + "/tests/tools/read_3mf.py' '" + path + "'", &out), 0)
        << out;
    std::istringstream in(out);
    std::string header;
    std::getline(in, header);
    EXPECT_NE(header.find("colors=#FF0000,#0000FF"), std::string::npos) << header;
    int p1, mmu, paint, count = 0;
    double z0, z1;
    std::set<int> states;
    while (in >> p1 >> mmu >> paint >> z0 >> z1) {
      EXPECT_EQ(mmu, p1 + 1);
      EXPECT_EQ(paint, p1 + 1);
      states.insert(mmu);
      ++count;
    }
    EXPECT_EQ(states, (std::set<int>{1, 2}));
    if (query.empty()) {
      EXPECT_EQ(count, 1280);
    } else {
      EXPECT_GT(count, 1280);
    }
  }
}

TEST(HttpExports, CrispBeforeAnyStrokeIsOneUncoloredRegion) {
  RunningServer srv;
  ASSERT_TRUE(srv.ready());
  auto c = srv.client();
  auto r = c.Get("/api/crisp-geometry");
  ASSERT_EQ(r->status, 200) << r->body;
  const CrispGeometry g = parse(r->body);
  EXPECT_EQ(g.V, 642u);
  EXPECT_EQ(g.T, 1280u);
  EXPECT_EQ(g.K, 0u);
  for (int32_t l : g.labels) ASSERT_EQ(l, -1);
}

}  // namespace
}  // namespace polychrome::test
