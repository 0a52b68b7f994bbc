#include "polychrome/propagation/preprocess_cache.h"

#include <sstream>

#include "polychrome/cache.h"
#include "polychrome/error.h"

namespace polychrome {

namespace {
constexpr uint64_t kPipelineVersion = 2;  // bump when a stage's results change for the same options
}  // namespace

uint64_t preprocess_key(const Mesh& mesh, const ColorizerOptions& o) {
  return hash_combine(hash_combine(mesh_content_hash(mesh), kPipelineVersion), preprocess_options_hash(o));
}

Colorizer open_colorizer(const Mesh& mesh, const ColorizerOptions& options, const CacheOptions& cache,
                         CacheOutcome* outcome) {
  CacheOutcome local;
  CacheOutcome& out = outcome ? *outcome : local;
  if (!cache.enabled) return Colorizer(mesh, options);
  const std::string dir = cache.dir.empty() ? default_cache_dir() : cache.dir;
  const uint64_t key = preprocess_key(mesh, options);
  out.path = cache_entry_path(dir, key);
  if (auto blob = cache_load(out.path, key, &out.note)) {
    try {
      std::istringstream in(*blob);
      Colorizer c = Colorizer::load_preprocessed(mesh, in, options);
      out.hit = true;
      return c;
    } catch (const std::exception& e) {
      out.note = std::string("unusable entry: ") + e.what();  // rebuilt below
    }
  }
  Colorizer c(mesh, options);
  try {
    std::ostringstream os;
    c.save_preprocessed(os);
    cache_store(out.path, key, os.str());
    out.stored = true;
  } catch (const std::exception& e) {
    out.note = e.what();
  }
  return c;
}

}  // namespace polychrome
