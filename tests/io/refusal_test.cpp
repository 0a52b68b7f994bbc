// Every malformed input is refused with one InputError line "<file>: <place>: <problem>".
#include <filesystem>

#include <gtest/gtest.h>

#include "io_test_util.h"
#include "polychrome/io/read_mesh.h"
#include "test_support.h"

using namespace polychrome;
using test::put;

namespace {

const std::string kPlyHead = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                             "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
const std::string kTri = "0 0 0\n1 0 0\n0 1 0\n";
// Long enough that a short face section still passes the count-versus-size check.
const std::string kLongTri = "0.0000 0.0000 0.0000\n1.0000 0.0000 0.0000\n0.0000 1.0000 0.0000\n";

std::string binary_ply_head(uint64_t nv, uint64_t nf, const std::string& format = "binary_little_endian") {
  return "ply\nformat " + format + " 1.0\nelement vertex " + std::to_string(nv) +
         "\nproperty float x\nproperty float y\nproperty float z\nelement face " + std::to_string(nf) +
         "\nproperty list uchar int vertex_indices\nend_header\n";
}

std::string binary_ply_triangle() {
  std::string s = binary_ply_head(3, 1);
  for (float f : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) put(s, f);
  put<uint8_t>(s, 3);
  for (int id : {0, 1, 2}) put<int32_t>(s, id);
  return s;
}

std::string binary_stl(uint32_t declared, size_t triangles, float value = 0.f) {
  std::string s(80, 'x');
  put<uint32_t>(s, declared);
  for (size_t t = 0; t < triangles; ++t) {
    for (int k = 0; k < 12; ++k) put<float>(s, k == 5 ? value : static_cast<float>(k % 3 == 0 ? t + k : k));
    put<uint16_t>(s, 0);
  }
  return s;
}

const std::string kGarbage = [] {
  std::string s;
  uint32_t x = 12345;
  for (int i = 0; i < 3000; ++i) {
    x = x * 1664525u + 1013904223u;
    s.push_back(static_cast<char>(x >> 24));
  }
  return s;
}();

}  // namespace

TEST(Refusal, EmptyFiles) {
  for (const char* name : {"e.obj", "e.ply", "e.off", "e.stl"}) EXPECT_REFUSED("", name, "header");
}

TEST(Refusal, UnknownExtension) {
  const std::string msg = test::read_error("v 0 0 0\n", "mesh.xyz");
  EXPECT_NE(msg.find("mesh.xyz: "), std::string::npos) << msg;
  EXPECT_NE(msg.find("unknown mesh format"), std::string::npos) << msg;
  EXPECT_FALSE(test::read_error("v 0 0 0\n", "no_extension").empty());
}

TEST(Refusal, BinaryGarbage) {
  for (const char* name : {"g.obj", "g.ply", "g.off", "g.stl"}) {
    const std::string msg = test::read_error(kGarbage, name);
    EXPECT_EQ(msg.rfind(std::string(name) + ": ", 0), 0u) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

TEST(Refusal, NoFaces) {
  EXPECT_REFUSED("v 0 0 0\nv 1 0 0\n", "nf.obj", "header");
  EXPECT_REFUSED("# only a comment\n", "c.obj", "line 1");
  EXPECT_REFUSED("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                 "element face 0\nproperty list uchar int vertex_indices\nend_header\n" + kTri,
                 "nf.ply", "header");
  EXPECT_REFUSED("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                 "end_header\n" + kTri,
                 "cloud.ply", "header");
  EXPECT_REFUSED("OFF\n3 0 0\n" + kTri, "nf.off", "header");
  EXPECT_REFUSED("solid x\nendsolid x\n", "nf.stl", "header");
  EXPECT_REFUSED(binary_stl(0, 0), "nf.stl", "header");
}

// ---------------------------------------------------------------- OBJ
TEST(Refusal, ObjIndexZeroAndOutOfRange) {
  EXPECT_REFUSED("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "zero.obj", "line 4");
  EXPECT_REFUSED("v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 4\n", "big.obj", "line 5");
  EXPECT_REFUSED("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 1 2\n", "neg.obj", "line 4");
  EXPECT_REFUSED("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n", "huge.obj", "line 4");
  EXPECT_REFUSED("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -9223372036854775808 1 2\n", "int64min.obj", "line 4");
  EXPECT_REFUSED("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9223372036854775807\n", "int64max.obj", "line 4");
}

TEST(Refusal, ObjBadFaces) {
  EXPECT_REFUSED("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", "two.obj", "line 4");
  EXPECT_REFUSED("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 x 2\n", "x.obj", "line 4");
  EXPECT_REFUSED("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2.5 3\n", "frac.obj", "line 4");
}

TEST(Refusal, ObjNonFiniteAndTruncatedVertices) {
  EXPECT_REFUSED("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", "nan.obj", "line 2");
  EXPECT_REFUSED("v 0 0 0\nv 1 inf 0\nv 0 1 0\nf 1 2 3\n", "inf.obj", "line 2");
  EXPECT_REFUSED("v 0 0 0\nv 1 1e999 0\nv 0 1 0\nf 1 2 3\n", "overflow.obj", "line 2");
  EXPECT_REFUSED("v 0 0 0\nv 1 0 0\nv 0 1", "trunc.obj", "line 3");
  EXPECT_REFUSED("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2", "truncf.obj", "line 5");
}

// ---------------------------------------------------------------- PLY
TEST(Refusal, PlyHeader) {
  EXPECT_REFUSED("ply\nformat ascii 1.0\nelement vertex 3\n", "noend.ply", "header");
  EXPECT_REFUSED("plx\n", "magic.ply", "header");
  EXPECT_REFUSED("ply\nformat binary_middle_endian 1.0\nend_header\n", "fmt.ply", "header line 2");
  EXPECT_REFUSED("ply\nformat ascii 2.0\nend_header\n", "ver.ply", "header line 2");
  EXPECT_REFUSED("ply\nformat ascii 1.0\nelement vertex 3\nproperty float128 x\nend_header\n", "type.ply", "header line 4");
  EXPECT_REFUSED("ply\nformat ascii 1.0\nelement vertex 3\nproperty list uchar quux v\nend_header\n", "ltype.ply", "header line 4");
  EXPECT_REFUSED("ply\nformat ascii 1.0\nproperty float x\nend_header\n", "orphan.ply", "header line 3");
  EXPECT_REFUSED("ply\nformat ascii 1.0\nelement vertex -3\nend_header\n", "negc.ply", "header line 3");
  EXPECT_REFUSED("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nend_header\n" + kTri,
                 "noz.ply", "header line 3");
  EXPECT_REFUSED("ply\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n" + kTri,
                 "nofmt.ply", "header");
  EXPECT_REFUSED("ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n3 0 1 2\n",
                 "novert.ply", "header");
  EXPECT_REFUSED("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                 "element face 1\nproperty list uchar int corners\nend_header\n" + kTri + "3 0 1 2\n",
                 "nolist.ply", "header line 7");
  EXPECT_REFUSED("ply\nformat ascii 1.0\nbogus line\nend_header\n", "kw.ply", "header line 3");
  EXPECT_REFUSED("ply\nformat ascii 1.0\nelement vertex 0\nelement vertex 0\nend_header\n", "twice.ply", "header line 4");
}

TEST(Refusal, PlyCountsLargerThanTheFile) {
  // Billions of vertices in a file of a few hundred bytes: refused before any allocation.
  std::string s = binary_ply_head(4000000000ull, 1);
  s += std::string(64, '\0');
  EXPECT_REFUSED(s, "billions.ply", "header");
  EXPECT_REFUSED(binary_ply_head(2000000000ull, 1) + std::string(64, '\0'), "two-billion.ply", "header line 3");
  EXPECT_REFUSED(binary_ply_head(3, 1000000000ull) + std::string(64, '\0'), "faces.ply", "header line 7");
  EXPECT_REFUSED(binary_ply_head(18446744073709551615ull, 1) + std::string(64, '\0'), "max.ply", "header line 3");
  EXPECT_REFUSED("ply\nformat ascii 1.0\nelement vertex 3000000\nproperty float x\nproperty float y\nproperty float z\n"
                 "element face 1\nproperty list uchar int vertex_indices\nend_header\n" + kTri + "3 0 1 2\n",
                 "ascii-count.ply", "header line 3");
  // An unknown element's count is checked too.
  EXPECT_REFUSED("ply\nformat binary_little_endian 1.0\nelement junk 900000000000\nproperty double w\n"
                 "element vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n" + std::string(100, '\0'),
                 "junk.ply", "header line 3");
}

TEST(Refusal, PlyMemoryLimit) {
  const std::string s = binary_ply_triangle();
  ASSERT_NO_THROW(read_mesh_from_memory(s, "ok.ply"));
  ReadOptions tight;
  tight.max_memory_bytes = s.size() + 20;  // the file fits, the mesh does not
  const std::string msg = test::read_error(s, "tight.ply", tight);
  EXPECT_NE(msg.find("tight.ply: header: "), std::string::npos) << msg;
  EXPECT_NE(msg.find("memory limit"), std::string::npos) << msg;
  ReadOptions tiny;
  tiny.max_memory_bytes = 10;  // not even the file
  EXPECT_NE(test::read_error(s, "tiny.ply", tiny).find("tiny.ply: header: "), std::string::npos);
}

TEST(Refusal, PlyTruncated) {
  const std::string s = binary_ply_triangle();
  // Cut inside the face list and inside the vertices.
  EXPECT_REFUSED(s.substr(0, s.size() - 2), "cut-face.ply", "element 'face' 0");
  // Cut inside the vertices: the counts no longer fit the bytes, refused from the header.
  EXPECT_REFUSED(s.substr(0, s.size() - 13 - 4), "cut-vertex.ply", "header line 3");
  EXPECT_REFUSED(kPlyHead + "0.0000 0.0000 0.0000\n1.0000 0.0000 0.0000\n0.0000 1.0", "cut-ascii.ply", "element 'vertex' 2");
  EXPECT_REFUSED(kPlyHead + kTri + "3 0 1", "cut-ascii-face.ply", "element 'face' 0");
  // Big endian, cut.
  std::string be = binary_ply_head(3, 1, "binary_big_endian");
  for (float f : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f}) put(be, f, true);
  EXPECT_REFUSED(be, "cut-be.ply", "header line 3");
}

TEST(Refusal, PlyBadFaces) {
  EXPECT_REFUSED(kPlyHead + kTri + "2 0 1\n", "two.ply", "element 'face' 0");
  EXPECT_REFUSED(kPlyHead + kTri + "4 0 1 2 0\n", "four-of-three.ply", "element 'face' 0");
  EXPECT_REFUSED(kPlyHead + kTri + "3 0 1 3\n", "range.ply", "element 'face' 0");
  EXPECT_REFUSED(kPlyHead + kTri + "3 0 -1 2\n", "negative.ply", "element 'face' 0");
  EXPECT_REFUSED(kPlyHead + kTri + "3 0 1.5 2\n", "frac.ply", "element 'face' 0");
  EXPECT_REFUSED(kPlyHead + kTri + "3 0 nan 2\n", "nanidx.ply", "element 'face' 0");
  EXPECT_REFUSED(kPlyHead + kTri + "x 0 1 2\n", "word.ply", "element 'face' 0");
  // The 18th face (index 17) is the bad one.
  std::string many = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                     "element face 20\nproperty list uchar int vertex_indices\nend_header\n" + kTri;
  for (int f = 0; f < 20; ++f) many += f == 17 ? "3 0 1 7\n" : "3 0 1 2\n";
  EXPECT_REFUSED(many, "f17.ply", "element 'face' 17: ");
  // Binary: a list count larger than the vertex count.
  std::string b = binary_ply_head(3, 1);
  for (float f : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) put(b, f);
  put<uint8_t>(b, 200);
  EXPECT_REFUSED(b + std::string(800, '\0'), "count.ply", "element 'face' 0");
}

TEST(Refusal, PlyTristripIndices) {
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                           "element tristrips 1\nproperty list int int vertex_indices\nend_header\n" + kTri;
  EXPECT_REFUSED(head + "4 0 1 2 3\n", "strip-range.ply", "element 'tristrips' 0");
  EXPECT_REFUSED(head + "4 0 1 -2 2\n", "strip-neg.ply", "element 'tristrips' 0");
  EXPECT_REFUSED(head + "-4 0 1 2\n", "strip-count.ply", "element 'tristrips' 0");
  EXPECT_REFUSED(head + "5 0 1 2\n", "strip-cut.ply", "element 'tristrips' 0");
}

TEST(Refusal, PlyNonFiniteCoordinates) {
  EXPECT_REFUSED(kPlyHead + "0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n", "nan.ply", "element 'vertex' 1");
  EXPECT_REFUSED(kPlyHead + "0 0 0\n1 0 0\n0 -inf 0\n3 0 1 2\n", "inf.ply", "element 'vertex' 2");
  std::string s = binary_ply_head(3, 1);
  for (float f : {0.f, 0.f, 0.f, 1.f, std::numeric_limits<float>::quiet_NaN(), 0.f, 0.f, 1.f, 0.f}) put(s, f);
  put<uint8_t>(s, 3);
  for (int id : {0, 1, 2}) put<int32_t>(s, id);
  EXPECT_REFUSED(s, "nan-bin.ply", "element 'vertex' 1");
}

// ---------------------------------------------------------------- OFF
TEST(Refusal, Off) {
  const std::string v = "0.000000 0.000000 0.000000\n";
  EXPECT_REFUSED("OFF\n3 1 0\n" + v + v, "trunc-v.off", "line 4");
  EXPECT_REFUSED("OFF\n3 1 0\n" + kLongTri, "trunc-f.off", "line 5");
  EXPECT_REFUSED("OFF\n3 1 0\n" + kLongTri + "3 0 1", "trunc-face.off", "line 6");
  EXPECT_REFUSED("OFF\n3 1 0\n0 0 0\n1 0 0\n", "trunc-counts.off", "line 2");  // counts beyond the bytes
  EXPECT_REFUSED("OFF\n3000000000 1 0\n" + kTri + "3 0 1 2\n", "billions.off", "line 2");
  EXPECT_REFUSED("OFF\n3 99999999999 0\n" + kTri + "3 0 1 2\n", "faces.off", "line 2");
  EXPECT_REFUSED("OFF\n3 1 0\n" + kLongTri + "3 0 1 3\n", "range.off", "line 6");
  EXPECT_REFUSED("OFF\n3 1 0\n" + kLongTri + "3 0 -1 2\n", "neg.off", "line 6");
  EXPECT_REFUSED("OFF\n3 1 0\n" + kLongTri + "2 0 1\n", "two.off", "line 6");
  EXPECT_REFUSED("OFF\n3 1 0\n" + kLongTri + "4 0 1 2 0\n", "four.off", "line 6");
  EXPECT_REFUSED("OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n", "nan.off", "line 4");
  EXPECT_REFUSED("OFF\n3 1 0\n0.0000 0 0\n1.0000 0\n0.0000 1 0\n3 0 1 2\n", "short.off", "line 4");
  EXPECT_REFUSED("OFF\nx 1 0\n", "count.off", "line 2");
  EXPECT_REFUSED("OFF\n-3 1 0\n", "negc.off", "line 2");
  EXPECT_REFUSED("4OFF\n3 1 0\n", "dim.off", "line 1");
  EXPECT_REFUSED("OFF BINARY\n", "bin.off", "line 1");
  EXPECT_REFUSED("COFF\n3 1 0\n0 0 0 1 0\n1 0 0\n0 1 0\n3 0 1 2\n", "color.off", "line 3");
  EXPECT_REFUSED("PLY\n3 1 0\n", "kw.off", "header");
}

// ---------------------------------------------------------------- STL
TEST(Refusal, StlBinary) {
  // Declared 10 triangles, 9 present: the size does not match and it is not text.
  EXPECT_REFUSED(binary_stl(10, 9), "trunc.stl", "header");
  EXPECT_REFUSED(binary_stl(4000000000u, 2), "billions.stl", "header");
  EXPECT_REFUSED(std::string(40, '\x01'), "short.stl", "header");
  EXPECT_REFUSED(binary_stl(3, 3, std::numeric_limits<float>::infinity()), "inf.stl", "triangle 0");
  // A binary file whose header starts with "solid", truncated.
  std::string s = binary_stl(5, 4);
  s.replace(0, 5, "solid");
  EXPECT_REFUSED(s, "solid-trunc.stl", "header");
}

TEST(Refusal, StlAscii) {
  const std::string facet = "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n";
  EXPECT_REFUSED("solid x\n" + facet, "noend.stl", "line 8");
  EXPECT_REFUSED("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0", "cut.stl", "line 5");
  EXPECT_REFUSED("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid\n",
                 "two-corners.stl", "line 6");
  EXPECT_REFUSED("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 nan 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid\n",
                 "nan.stl", "line 5");
  EXPECT_REFUSED("solid x\nfacet normal 0 0 1\nvertex 0 0 0\n", "noloop.stl", "line 3");
  EXPECT_REFUSED("solid x\nhello\n", "kw.stl", "line 2");
}

TEST(Refusal, MemoryLimitInEveryFormat) {
  // Each file fits the limit by itself; the mesh it describes does not.
  const std::string obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  const std::string off = "OFF\n3 1 0\n" + kTri + "3 0 1 2\n";
  const std::string stl = "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
                          "endloop\nendfacet\nendsolid x\n";
  const std::string bstl = binary_stl(1, 1);
  for (const auto& [bytes, name] : {std::pair{obj, "m.obj"}, {off, "m.off"}, {stl, "m.stl"}, {bstl, "b.stl"}}) {
    ASSERT_NO_THROW(read_mesh_from_memory(bytes, name)) << name;
    ReadOptions tight;
    tight.max_memory_bytes = bytes.size() + 40;
    const std::string msg = test::read_error(bytes, name, tight);
    EXPECT_EQ(msg.rfind(std::string(name) + ": ", 0), 0u) << msg;
    EXPECT_NE(msg.find("memory limit"), std::string::npos) << msg;
  }
}

TEST(Refusal, MissingFileAndDirectory) {
  const std::string dir = test::temp_dir();
  try {
    read_mesh(dir + "/absent.ply");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), dir + "/absent.ply: cannot open: No such file or directory");
  }
  std::filesystem::create_directory(dir + "/d.obj");
  EXPECT_THROW(read_mesh(dir + "/d.obj"), InputError);
}
