#include "polychrome/propagation/preprocess_cache.h"

#include <optional>
#include <type_traits>

#include "polychrome/cache.h"
#include "polychrome/error.h"

namespace polychrome {

namespace {
constexpr uint64_t kPipelineVersion = 2;  // bump when a stage's results change for the same options
}  // namespace

uint64_t preprocess_key(const Mesh& mesh, const ColorizerOptions& o) {
  return hash_combine(hash_combine(mesh_content_hash(mesh), kPipelineVersion), preprocess_options_hash(o));
}

namespace {

/// open_colorizer() for a mesh given by reference (copied into the session) or by value (taken over).
template <class M>
Colorizer open_cached(M&& mesh, const ColorizerOptions& options, const CacheOptions& cache, CacheOutcome* outcome) {
  CacheOutcome local;
  CacheOutcome& out = outcome ? *outcome : local;
  if (!cache.enabled) return Colorizer(std::forward<M>(mesh), options);
  const std::string dir = cache.dir.empty() ? default_cache_dir() : cache.dir;
  const uint64_t key = preprocess_key(mesh, options);
  out.path = cache_entry_path(dir, key);
  // Streamed from and to the file: a 6.4M-face state is ~3 GB, never held in memory as a copy
  // (its factorization is read straight into the session's factor). A mesh given by value goes
  // into the session; a load that throws gives it back.
  std::optional<Colorizer> loaded;
  try {
    if (cache_load(out.path, key,
                   [&](std::istream& in) { loaded.emplace(Colorizer::load_preprocessed(std::forward<M>(mesh), in, options)); },
                   &out.note)) {
      out.hit = true;
      return std::move(*loaded);
    }
  } catch (const std::exception& e) {
    out.note = std::string("unusable entry: ") + e.what();  // rebuilt below
  }
  // Loaded, but the entry failed its checksum: the session took the mesh; preprocess a copy of it.
  if constexpr (!std::is_lvalue_reference_v<M>)
    if (loaded) mesh = loaded->mesh();
  loaded.reset();
  Colorizer c(std::forward<M>(mesh), options);
  try {
    cache_store(out.path, key, [&c](std::ostream& os) { c.save_preprocessed(os); });
    out.stored = true;
  } catch (const std::exception& e) {
    out.note = e.what();
  }
  return c;
}

}  // namespace

Colorizer open_colorizer(const Mesh& mesh, const ColorizerOptions& options, const CacheOptions& cache,
                         CacheOutcome* outcome) {
  return open_cached(mesh, options, cache, outcome);
}

Colorizer open_colorizer(Mesh&& mesh, const ColorizerOptions& options, const CacheOptions& cache, CacheOutcome* outcome) {
  return open_cached(std::move(mesh), options, cache, outcome);
}

}  // namespace polychrome
