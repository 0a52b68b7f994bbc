// `polychrome preprocess` and the cache behind colorize: hits, stale and corrupt entries.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "polychrome/io/read_mesh.h"
#include "polychrome/io/write_mesh.h"
#include "test_support.h"

using namespace polychrome;
namespace fs = std::filesystem;

using test::q;

TEST(Preprocess, SecondRunHitsCorruptEntryIsRebuiltAndColorsMatch) {
  const std::string dir = test::temp_dir(), cache = dir + "/cache", mesh = dir + "/t.off", s = dir + "/s.json";
  write_mesh(mesh, test::torus(1.0, 0.3, 48, 16));
  test::write_text(s, R"({"format":"polychrome-scribbles","version":1,"strokes":[
    {"color":"#ff0000","points":[{"vertex":0}]},{"color":"#00ff00","points":[{"vertex":400}]}]})");
  std::string out;
  ASSERT_EQ(test::run(test::binary() + " preprocess -q " + q(mesh) + " --cache-dir " + q(cache), &out), 0) << out;
  EXPECT_NE(out.find("preprocessed in"), std::string::npos) << out;
  ASSERT_EQ(test::run(test::binary() + " preprocess -q " + q(mesh) + " --cache-dir " + q(cache), &out), 0) << out;
  EXPECT_NE(out.find("already preprocessed"), std::string::npos) << out;

  // colorize through the cache gives the same colors as without it.
  ASSERT_EQ(test::run(test::binary() + " colorize -q " + q(mesh) + " -s " + q(s) + " -o " + q(dir + "/a.ply") +
                          " --cache-dir " + q(cache) + " --report " + q(dir + "/r.json")),
            0);
  EXPECT_NE(test::read_text(dir + "/r.json").find("\"preprocess_cached\": true"), std::string::npos);
  ASSERT_EQ(test::run(test::binary() + " colorize -q " + q(mesh) + " -s " + q(s) + " -o " + q(dir + "/b.ply") + " --no-cache"), 0);
  Mesh a = read_mesh(dir + "/a.ply"), b = read_mesh(dir + "/b.ply");
  ASSERT_TRUE(a.colors && b.colors);
  EXPECT_EQ(*a.colors, *b.colors);

  // Corrupt every entry: the next run notices, rebuilds, and succeeds.
  for (auto& e : fs::directory_iterator(cache)) {
    std::fstream f(e.path(), std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(200);
    f.put('\x7f');
  }
  ASSERT_EQ(test::run(test::binary() + " preprocess " + q(mesh) + " --cache-dir " + q(cache), &out), 0) << out;
  EXPECT_NE(out.find("rebuilt"), std::string::npos) << out;
  EXPECT_NE(out.find("checksum"), std::string::npos) << out;

  // A changed mesh (one vertex moved) is another key: preprocessed anew.
  Mesh m = read_mesh(mesh);
  m.positions[3].z() += 1e-3;
  write_mesh(mesh, m);
  ASSERT_EQ(test::run(test::binary() + " preprocess -q " + q(mesh) + " --cache-dir " + q(cache), &out), 0) << out;
  EXPECT_NE(out.find("preprocessed in"), std::string::npos) << out;
  fs::remove_all(dir);
}

TEST(Preprocess, UnwritableCacheIsAnError) {
  const std::string dir = test::temp_dir(), mesh = dir + "/t.off";
  write_mesh(mesh, test::icosphere(2));
  test::write_text(dir + "/file", "x");
  std::string out;
  EXPECT_EQ(test::run(test::binary() + " preprocess -q " + q(mesh) + " --cache-dir " + q(dir + "/file/sub"), &out), 1) << out;
  EXPECT_NE(out.find("file/sub"), std::string::npos) << out;
  fs::remove_all(dir);
}
