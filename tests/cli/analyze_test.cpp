// End-to-end runs of `polychrome analyze --show uncertainty`: where the propagation is least sure.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "polychrome/io/read_mesh.h"
#include "polychrome/io/write_mesh.h"
#include "test_support.h"

using namespace polychrome;
namespace fs = std::filesystem;

TEST(CliAnalyze, UncertaintyIsDarkestHalfwayBetweenTwoStrokes) {
  // A flat 10 × 2 plate, red stroke across x = 0.5, blue across x = 9.5: the margin between the
  // two labels is smallest halfway (x = 5), and the largest uncertain region is centred there.
  const std::string dir = test::temp_dir();
  Mesh m = test::height_field(40, 8, 10, 2, [](double, double) { return 0.0; });
  write_mesh(dir + "/plate.off", m);
  test::write_text(dir + "/s.json", R"({"format":"polychrome-scribbles","version":1,"strokes":[
      {"color":"#ff0000","points":[{"position":[0.5,0.2,0]},{"position":[0.5,1.8,0]}]},
      {"color":"#0000ff","points":[{"position":[9.5,0.2,0]},{"position":[9.5,1.8,0]}]}]})");
  std::string out;
  ASSERT_EQ(test::run(test::binary() + " analyze '" + dir + "/plate.off' --scribbles '" + dir +
                          "/s.json' --show uncertainty -o '" + dir + "/u.ply'",
                      &out),
            0)
      << out;
  Mesh u = read_mesh(dir + "/u.ply");
  ASSERT_TRUE(u.colors.has_value());
  // viridis: brightness (r + g + b) rises with the margin; the darkest vertex is near x = 5.
  int darkest = 0;
  double lo = INFINITY;
  for (int v = 0; v < u.num_vertices(); ++v) {
    const double b = (*u.colors)[v].sum();
    if (b < lo) lo = b, darkest = v;
  }
  EXPECT_NEAR(u.positions[darkest].x(), 5.0, 0.5);
  const int left = 2;  // x = 0.5, on the red stroke: sure
  EXPECT_GT((*u.colors)[left].sum(), lo + 1.0);
  // The first region's line reads "... center (x, y, z) ..." (no std::regex: GCC 12 warns
  // inside it under the sanitizers, and the build treats warnings as errors).
  const size_t at = out.find("center (");
  ASSERT_NE(at, std::string::npos) << out;
  EXPECT_NEAR(std::stod(out.substr(at + 8)), 5.0, 0.5) << out;
  std::error_code ec;
  fs::remove_all(dir, ec);
}

TEST(CliAnalyze, UncertaintyWithoutStrokesIsBadInput) {
  const std::string dir = test::temp_dir();
  write_mesh(dir + "/strip.off", test::strip(4));
  test::write_text(dir + "/s.json", R"({"format":"polychrome-scribbles","version":1,"strokes":[]})");
  std::string out;
  EXPECT_EQ(test::run(test::binary() + " analyze '" + dir + "/strip.off' --scribbles '" + dir +
                          "/s.json' --show uncertainty -o '" + dir + "/u.ply'",
                      &out),
            1)
      << out;
  EXPECT_FALSE(test::file_exists(dir + "/u.ply"));
  std::error_code ec;
  fs::remove_all(dir, ec);
}
