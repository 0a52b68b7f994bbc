#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "polychrome/cache.h"
#include "test_support.h"

using namespace polychrome;
namespace fs = std::filesystem;

TEST(Cache, ContentHashSeesEveryChange) {
  Mesh a = test::icosphere(2), b = a;
  EXPECT_EQ(mesh_content_hash(a), mesh_content_hash(b));
  b.positions[17].x() = std::nextafter(b.positions[17].x(), 2.0);  // one ulp
  EXPECT_NE(mesh_content_hash(a), mesh_content_hash(b));
  Mesh c = a;
  std::swap(c.triangles[0][1], c.triangles[0][2]);
  EXPECT_NE(mesh_content_hash(a), mesh_content_hash(c));
}

TEST(Cache, StoreLoadAndRejectStaleOrCorrupt) {
  const std::string dir = test::temp_dir();
  const std::string path = cache_entry_path(dir, 42);
  std::string blob(10000, 'x');
  for (size_t i = 0; i < blob.size(); ++i) blob[i] = static_cast<char>(i * 7);
  cache_store(path, 42, blob);
  std::string why;
  auto got = cache_load(path, 42, &why);
  ASSERT_TRUE(got.has_value()) << why;
  EXPECT_EQ(*got, blob);
  EXPECT_FALSE(cache_load(path, 43, &why).has_value());  // another key: stale
  EXPECT_NE(why.find("stale"), std::string::npos);
  // Flip one payload byte: the checksum catches it.
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(100);
    f.put('\x01');
  }
  EXPECT_FALSE(cache_load(path, 42, &why).has_value());
  EXPECT_NE(why.find("checksum"), std::string::npos);
  // Truncate.
  cache_store(path, 42, blob);
  fs::resize_file(path, fs::file_size(path) - 1);
  EXPECT_FALSE(cache_load(path, 42, &why).has_value());
  EXPECT_FALSE(cache_load(dir + "/absent.pcache", 42, &why).has_value());
  fs::remove_all(dir);
}
