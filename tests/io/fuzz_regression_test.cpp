// Inputs the fuzzers (fuzz/) found, kept as regression tests. Each must be either refused with
// an InputError naming the file, or read into a valid mesh that survives a write / read cycle.
#include <gtest/gtest.h>

#include "io_test_util.h"
#include "polychrome/io/read_mesh.h"
#include "polychrome/io/write_mesh.h"
#include "test_support.h"

using namespace polychrome;

namespace {

void expect_valid_round_trip(const std::string& bytes, const std::string& name) {
  Mesh m;
  try {
    m = read_mesh_from_memory(bytes, name);
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(name + ": ", 0), 0u) << e.what();
    return;
  }
  for (int id : m.face_vertices) ASSERT_TRUE(id >= 0 && id < m.num_vertices());
  for (const char* format : {"obj", "ply", "off"}) {
    const Mesh r = read_mesh_from_memory(write_mesh_to_string(format, m, nullptr), std::string("again.") + format);
    EXPECT_EQ(r.face_vertices, m.face_vertices) << format;
    ASSERT_EQ(r.num_vertices(), m.num_vertices()) << format;
    for (int v = 0; v < m.num_vertices(); ++v) EXPECT_EQ(r.positions[v], m.positions[v]) << format << " vertex " << v;
  }
}

}  // namespace

TEST(FuzzRegression, OffCoordinateBeyondFloatRangeSurvivesPly) {
  // fuzz_off: a z of 7.7e79 was written to PLY as a float (inf), which the PLY reader refused.
  const std::string input = "CNOFF 3 1 0\n0 0 0 0 0 1 0.5 0.5 0.5\n1 0 " + std::string(80, '7') +
                            "0 0 0 1 1.5 0.5 0.#\n1 1 0 0 0 1 0.5 0.5 0.5\n3 0 1 2\n";
  expect_valid_round_trip(input, "crash-c5fd7850.off");
  const Mesh m = read_mesh_from_memory(input, "crash.off");
  EXPECT_GT(m.positions[1].z(), 1e79);
}
