#include "polychrome/memory_budget.h"

#include <sys/resource.h>

#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "polychrome/error.h"

namespace polychrome {

size_t available_memory_bytes() {
  size_t avail = std::numeric_limits<size_t>::max();
  std::ifstream mi("/proc/meminfo");
  std::string key;
  size_t kb;
  std::string unit;
  while (mi >> key >> kb >> unit) {
    if (key == "MemAvailable:") {
      avail = kb * 1024;
      break;
    }
  }
  struct rlimit rl {};
  if (getrlimit(RLIMIT_AS, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY) {
    size_t mapped = 0;
    std::ifstream st("/proc/self/statm");
    size_t pages = 0;
    if (st >> pages) mapped = pages * 4096;
    size_t lim = static_cast<size_t>(rl.rlim_cur);
    avail = std::min(avail, lim > mapped ? lim - mapped : 0);
  }
  return avail;
}

size_t estimated_pipeline_bytes(size_t vertices, size_t triangles, int labels) {
  // Measured with polychrome_bench (peak RSS of one session, full method, with its solves):
  // 1,675 bytes per triangle at 0.4M faces and 1,719 at 1.6M (639 and 2,621 MiB), where both
  // Cholesky factors (field and propagation, ~400 bytes per triangle each) are kept for
  // updates; above 1M vertices the field's solver is dropped after its solve and only the
  // propagation factor stays (src/propagation/colorizer.cpp): 1,012 bytes per triangle at 6.4M
  // faces (6,175 MiB). The factors grow like n log n: 10% more per triangle from 6.4M to 25.6M.
  // The label indicators add 8 bytes × labels per vertex in each of a few vectors. A 1.5× margin.
  const bool one_factor = vertices > 1000000;
  const double per_triangle = one_factor ? 1150.0 : 1750.0, per_vertex = 64.0 + 32.0 * labels;
  return static_cast<size_t>(1.5 * (per_triangle * static_cast<double>(triangles) + per_vertex * static_cast<double>(vertices)));
}

void check_memory_budget(const Mesh& mesh, const std::string& source, int labels) {
  const size_t need = estimated_pipeline_bytes(mesh.positions.size(), mesh.triangles.size(), labels);
  const size_t have = available_memory_bytes();
  if (need > have) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "%d faces need about %.1f GiB; this machine has %.1f GiB available", mesh.num_faces(),
                  need / double(1u << 30), have / double(1u << 30));
    throw InputError(source, "", buf);
  }
}

}  // namespace polychrome
