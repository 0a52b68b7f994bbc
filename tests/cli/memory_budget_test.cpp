// The memory estimate that refuses meshes (core/memory_budget) against the peak resident set of
// a real `polychrome colorize` run: it must not promise less than the program takes.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "polychrome/io/read_mesh.h"
#include "polychrome/memory_budget.h"
#include "test_support.h"

using namespace polychrome;
namespace fs = std::filesystem;

namespace {

/// Runs argv (argv[0] the program) in a child, returns its peak resident set in bytes, or 0
/// when it did not exit with status 0.
size_t peak_rss_of(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    execv(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  struct rusage ru {};
  if (pid < 0 || wait4(pid, &status, 0, &ru) != pid) return 0;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) return 0;
  return static_cast<size_t>(ru.ru_maxrss) * 1024;
}

}  // namespace

#if defined(__SANITIZE_ADDRESS__)
#define POLYCHROME_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define POLYCHROME_TEST_ASAN 1
#endif
#endif

TEST(MemoryBudget, EstimateCoversThePeakOfAFullColorization) {
#ifdef POLYCHROME_TEST_ASAN
  GTEST_SKIP() << "an AddressSanitizer build's peak is its shadow memory and quarantine, not what the estimate models";
#endif
  POLYCHROME_REQUIRE_SHARED(path, "meshes/nefertiti.obj");
  const Mesh mesh = read_mesh(path);
  const std::string dir = test::temp_dir();
  // Two strokes of single vertices, far apart (first and last vertex), two labels.
  auto point = [&](int v) {
    const Vec3& p = mesh.positions[v];
    return "{\"position\":[" + std::to_string(p.x()) + "," + std::to_string(p.y()) + "," + std::to_string(p.z()) + "]}";
  };
  const std::string scribbles = dir + "/s.json";
  test::write_text(scribbles, "{\"format\":\"polychrome-scribbles\",\"version\":1,\"strokes\":[{\"color\":\"#ff0000\",\"points\":[" +
                                  point(0) + "]},{\"color\":\"#0000ff\",\"points\":[" + point(mesh.num_vertices() - 1) +
                                  "]}]}");
  const size_t peak = peak_rss_of({test::binary(), "colorize", "-q", path, "--scribbles", scribbles, "-o",
                                   dir + "/out.ply", "--no-cache"});
  ASSERT_GT(peak, 0u) << "polychrome colorize failed";
  const size_t estimate = estimated_pipeline_bytes(mesh.positions.size(), mesh.triangles.size(), 2);
  EXPECT_GE(estimate, peak) << "estimate " << estimate / 1048576 << " MiB, measured peak " << peak / 1048576 << " MiB";
  std::error_code ec;
  fs::remove_all(dir, ec);
}
