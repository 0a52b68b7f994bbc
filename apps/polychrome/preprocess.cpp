// polychrome preprocess — compute what the geometry fixes once and store it in the cache.
#include <chrono>
#include <cstdio>
#include <iostream>

#include "command.h"
#include "polychrome/error.h"
#include "polychrome/io/read_mesh.h"
#include "polychrome/memory_budget.h"
#include "polychrome/propagation/preprocess_cache.h"

namespace polychrome::cli {
namespace {

struct PreprocessArgs {
  std::string mesh, cache_dir;
};

int run_preprocess(const PreprocessArgs& a) {
  ReadOptions ro;
  ro.max_memory_bytes = available_memory_bytes();
  Mesh mesh = read_mesh(a.mesh, ro);
  check_memory_budget(mesh, a.mesh);
  ColorizerOptions opt;
  opt.progress = stderr_progress(common().quiet);
  CacheOptions cache;
  cache.dir = a.cache_dir;
  CacheOutcome outcome;
  const auto t0 = std::chrono::steady_clock::now();
  Colorizer c = open_colorizer(mesh, opt, cache, &outcome);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (outcome.hit) {
    std::cout << a.mesh << ": already preprocessed: " << outcome.path << "\n";
    return kOk;
  }
  if (!outcome.stored) throw OutputError(outcome.path + ": cannot write the cache entry: " + outcome.note);
  if (!outcome.note.empty() && outcome.note != "absent") warn("the previous cache entry was rebuilt: " + outcome.note);
  std::printf("%s: preprocessed in %.2f s: %s\n", a.mesh.c_str(), seconds, outcome.path.c_str());
  return kOk;
}

Register reg{{"preprocess",
              "Preprocess a mesh once (curvature, descriptors, similarities, valleys, field) and store the result in "
              "the cache, keyed by the mesh content, so colorize and serve open it without preprocessing",
              [](CLI::App& sub) -> std::function<int()> {
                auto a = std::make_shared<PreprocessArgs>();
                sub.add_option("mesh", a->mesh, "Input mesh: .obj .ply .off .stl .gltf .glb")->required();
                sub.add_option("--cache-dir", a->cache_dir,
                               "Cache folder (default $POLYCHROME_CACHE_DIR, else $XDG_CACHE_HOME/polychrome/"
                               "preprocessed, else ~/.cache/polychrome/preprocessed)");
                sub.footer("A stale or corrupt entry is detected (format, key, size, checksum) and rebuilt. Exit "
                           "status: 0 success, 1 bad input or unwritable cache, 2 bad usage.");
                return [a]() { return run_preprocess(*a); };
              },
              15}};

}  // namespace
}  // namespace polychrome::cli
