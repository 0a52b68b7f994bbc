#include "polychrome/cache.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include "polychrome/error.h"

namespace polychrome {

namespace fs = std::filesystem;

namespace {
constexpr char kMagic[8] = {'P', 'C', 'H', 'R', 'O', 'M', 'E', 'C'};
constexpr uint32_t kFormat = 1;

struct Header {
  char magic[8];
  uint32_t format;
  uint32_t reserved;
  uint64_t key;
  uint64_t size;
  uint64_t checksum;
};
}  // namespace

uint64_t hash_bytes(const void* data, size_t size, uint64_t seed) {
  // FNV-1a over 8-byte words, then a final avalanche (splitmix64): fast and good enough to key
  // a cache; the checksum guards against corruption, not against an adversary.
  const auto* p = static_cast<const unsigned char*>(data);
  uint64_t h = seed ^ 0xcbf29ce484222325ull;
  size_t i = 0;
  for (; i + 8 <= size; i += 8) {
    uint64_t w;
    std::memcpy(&w, p + i, 8);
    h = (h ^ w) * 0x100000001b3ull;
    h ^= h >> 29;
  }
  for (; i < size; ++i) h = (h ^ p[i]) * 0x100000001b3ull;
  h ^= size;
  h = (h ^ (h >> 30)) * 0xbf58476d1ce4e5b9ull;
  h = (h ^ (h >> 27)) * 0x94d049bb133111ebull;
  return h ^ (h >> 31);
}

uint64_t hash_combine(uint64_t h, uint64_t value) { return hash_bytes(&value, sizeof value, h); }

uint64_t mesh_content_hash(const Mesh& mesh) {
  uint64_t h = hash_bytes(mesh.positions.data(), mesh.positions.size() * sizeof(Vec3));
  h = hash_bytes(mesh.triangles.data(), mesh.triangles.size() * sizeof(Tri), h);
  return hash_combine(h, static_cast<uint64_t>(mesh.num_vertices()));
}

std::string default_cache_dir() {
  if (const char* d = std::getenv("POLYCHROME_CACHE_DIR"); d && *d) return d;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return (fs::path(x) / "polychrome" / "preprocessed").string();
  if (const char* h = std::getenv("HOME"); h && *h) return (fs::path(h) / ".cache" / "polychrome" / "preprocessed").string();
  return (fs::temp_directory_path() / "polychrome-preprocessed").string();
}

std::string cache_entry_path(const std::string& dir, uint64_t key) {
  char name[32];
  std::snprintf(name, sizeof name, "%016llx.pcache", static_cast<unsigned long long>(key));
  return (fs::path(dir) / name).string();
}

void cache_store(const std::string& path, uint64_t key, const std::string& blob) {
  std::error_code ec;
  fs::create_directories(fs::path(path).parent_path(), ec);
  if (ec) throw OutputError(fs::path(path).parent_path().string() + ": cannot create: " + ec.message());
  Header h{};
  std::memcpy(h.magic, kMagic, 8);
  h.format = kFormat;
  h.key = key;
  h.size = blob.size();
  h.checksum = hash_bytes(blob.data(), blob.size());
  const std::string tmp = path + ".tmp" + std::to_string(getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(&h), sizeof h);
    out.write(blob.data(), static_cast<std::streamsize>(blob.size()));
    out.flush();
    if (!out) {
      fs::remove(tmp, ec);
      throw OutputError(path + ": cannot write the cache entry");
    }
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw OutputError(path + ": cannot write the cache entry: " + ec.message());
  }
}

std::optional<std::string> cache_load(const std::string& path, uint64_t key, std::string* why) {
  auto fail = [&](const char* reason) -> std::optional<std::string> {
    if (why) *why = reason;
    return std::nullopt;
  };
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail("absent");
  Header h{};
  if (!in.read(reinterpret_cast<char*>(&h), sizeof h)) return fail("truncated header");
  if (std::memcmp(h.magic, kMagic, 8) != 0) return fail("not a polychrome cache file");
  if (h.format != kFormat) return fail("another cache format version");
  if (h.key != key) return fail("stale: made for another mesh or other options");
  std::error_code ec;
  const auto file_size = fs::file_size(path, ec);
  if (ec || file_size != sizeof h + h.size) return fail("truncated or oversized payload");
  std::string blob(h.size, '\0');
  if (!in.read(blob.data(), static_cast<std::streamsize>(h.size))) return fail("truncated payload");
  if (hash_bytes(blob.data(), blob.size()) != h.checksum) return fail("checksum mismatch (corrupt)");
  if (why) why->clear();
  return blob;
}

}  // namespace polychrome
