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

TEST(Cache, StreamedEntriesMatchWholeBlobsAndAreChecked) {
  // Written in odd pieces (single characters, a few bytes, a large block: the checksum is taken
  // over 8-byte words across the pieces), 10,007 bytes in all.
  const std::string dir = test::temp_dir();
  const std::string path = cache_entry_path(dir, 7);
  std::string blob(10007, '\0');
  for (size_t i = 0; i < blob.size(); ++i) blob[i] = static_cast<char>(i * 13 + 5);
  cache_store(path, 7, [&](std::ostream& out) {
    out.put(blob[0]);
    out.write(blob.data() + 1, 3);
    out.put(blob[4]);
    out.write(blob.data() + 5, 6000);
    out.write(blob.data() + 6005, static_cast<std::streamsize>(blob.size() - 6005));
  });
  std::string why;
  auto whole = cache_load(path, 7, &why);
  ASSERT_TRUE(whole.has_value()) << why;
  EXPECT_EQ(*whole, blob);
  // Read back as a stream in pieces of other sizes, and only its first half: still checked whole.
  std::string got(blob.size(), '\0');
  EXPECT_TRUE(cache_load(path, 7, [&](std::istream& in) {
    in.read(got.data(), 2);
    in.read(got.data() + 2, static_cast<std::streamsize>(blob.size() - 2));
  }, &why)) << why;
  EXPECT_EQ(got, blob);
  std::string half(blob.size() / 2, '\0');
  EXPECT_TRUE(cache_load(path, 7, [&](std::istream& in) { in.read(half.data(), static_cast<std::streamsize>(half.size())); }, &why));
  EXPECT_EQ(half, blob.substr(0, half.size()));
  // A stored blob reads back as a stream; reading past its end fails the stream.
  cache_store(path, 7, blob);
  EXPECT_TRUE(cache_load(path, 7, [&](std::istream& in) {
    std::string all(blob.size() + 1, '\0');
    EXPECT_FALSE(in.read(all.data(), static_cast<std::streamsize>(all.size())));
    EXPECT_EQ(in.gcount(), static_cast<std::streamsize>(blob.size()));
  }, &why));
  // A flipped byte after the part that was read is caught; so is another key.
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(9000);
    f.put('\x02');
  }
  EXPECT_FALSE(cache_load(path, 7, [&](std::istream& in) { in.read(half.data(), 10); }, &why));
  EXPECT_NE(why.find("checksum"), std::string::npos);
  bool called = false;
  EXPECT_FALSE(cache_load(path, 8, [&](std::istream&) { called = true; }, &why));
  EXPECT_FALSE(called);
  // An exception from the writer leaves no entry behind.
  const std::string other = cache_entry_path(dir, 9);
  EXPECT_THROW(cache_store(other, 9, [](std::ostream& out) {
    out.write("abc", 3);
    throw std::runtime_error("writer failed");
  }), std::runtime_error);
  EXPECT_FALSE(fs::exists(other));
  fs::remove_all(dir);
}
