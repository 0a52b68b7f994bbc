// polychrome — open a Colorizer through the preprocessing cache (cache.h): a mesh whose
// content and options were preprocessed before loads in a fraction of the time; a stale or
// corrupt entry is rebuilt, never trusted.
#pragma once

#include <cstdint>
#include <string>

#include "polychrome/propagation/colorizer.h"

namespace polychrome {

struct CacheOptions {
  bool enabled = true;   ///< false: always preprocess, never read or write the cache
  std::string dir;       ///< "" = default_cache_dir()
};

/// What happened when opening.
struct CacheOutcome {
  bool hit = false;        ///< loaded from the cache
  bool stored = false;     ///< a new entry was written
  std::string path;        ///< the entry file
  std::string note;        ///< why an entry was not used ("absent", "checksum mismatch", ...) or could not be written
};

/// Key of the entry: the mesh content and preprocess_options_hash (every option that shapes
/// the preprocessed state).
uint64_t preprocess_key(const Mesh& mesh, const ColorizerOptions& options);

/// Loads the preprocessed state from the cache when a valid entry exists; else preprocesses
/// and stores it. Cache failures never fail the call (they are reported in outcome->note).
Colorizer open_colorizer(const Mesh& mesh, const ColorizerOptions& options, const CacheOptions& cache,
                         CacheOutcome* outcome = nullptr);
/// The same, taking the mesh over (one copy in memory; read it back as Colorizer::mesh()).
Colorizer open_colorizer(Mesh&& mesh, const ColorizerOptions& options, const CacheOptions& cache,
                         CacheOutcome* outcome = nullptr);

}  // namespace polychrome
