// polychrome — the preprocessing cache: what the geometry fixes, stored under a key made of
// the mesh's content and the options, so opening the same scan again skips preprocessing.
// A stale or corrupt entry is detected (magic, format version, key, size, checksum) and
// never trusted: the caller rebuilds it.
#pragma once

#include <cstdint>
#include <functional>
#include <istream>
#include <optional>
#include <ostream>
#include <string>

#include "polychrome/mesh.h"

namespace polychrome {

/// 64-bit hash of the positions (exact bit patterns) and the triangles, in order.
uint64_t mesh_content_hash(const Mesh& mesh);
/// Mixes another value into a hash (for options).
uint64_t hash_combine(uint64_t h, uint64_t value);
uint64_t hash_bytes(const void* data, size_t size, uint64_t seed = 0x9e3779b97f4a7c15ull);

/// $POLYCHROME_CACHE_DIR, else $XDG_CACHE_HOME/polychrome/preprocessed, else ~/.cache/polychrome/preprocessed.
std::string default_cache_dir();
/// The entry file for a key inside dir ("<16 hex digits>.pcache").
std::string cache_entry_path(const std::string& dir, uint64_t key);

/// Writes blob under key, atomically (temporary + rename); creates dir.
void cache_store(const std::string& path, uint64_t key, const std::string& blob);
/// The same with the payload written by `write` straight to the file (checksummed on the way):
/// no copy of it in memory (a 6.4M-face state is ~3 GB).
void cache_store(const std::string& path, uint64_t key, const std::function<void(std::ostream&)>& write);
/// The blob stored under key at path, or nullopt when the file is absent, from another key or
/// format version, truncated, or fails its checksum. *why (optional) says which.
std::optional<std::string> cache_load(const std::string& path, uint64_t key, std::string* why = nullptr);
/// The same, streaming: `read` reads the payload from the file (checksummed on the way; what it
/// leaves unread is checked too). False, *why saying why, when the entry is unusable (read is
/// then not called) or its checksum fails after read returned (discard what read built);
/// exceptions from read pass through.
bool cache_load(const std::string& path, uint64_t key, const std::function<void(std::istream&)>& read,
                std::string* why = nullptr);

}  // namespace polychrome
