#include "polychrome/cache.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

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

namespace {

/// hash_bytes(data, size) over bytes that arrive in pieces.
class StreamHash {
 public:
  void update(const char* p, size_t n) {
    size_ += n;
    while (n > 0 && fill_ > 0 && fill_ < 8) carry_[fill_++] = static_cast<unsigned char>(*p++), --n;
    if (fill_ == 8) word(carry_), fill_ = 0;
    for (; n >= 8; p += 8, n -= 8) word(reinterpret_cast<const unsigned char*>(p));
    while (n > 0) carry_[fill_++] = static_cast<unsigned char>(*p++), --n;
  }
  uint64_t finish() const {
    uint64_t h = h_;
    for (int i = 0; i < fill_; ++i) h = (h ^ carry_[i]) * 0x100000001b3ull;
    h ^= size_;
    h = (h ^ (h >> 30)) * 0xbf58476d1ce4e5b9ull;
    h = (h ^ (h >> 27)) * 0x94d049bb133111ebull;
    return h ^ (h >> 31);
  }
  uint64_t size() const { return size_; }

 private:
  void word(const unsigned char* p) {
    uint64_t w;
    std::memcpy(&w, p, 8);
    h_ = (h_ ^ w) * 0x100000001b3ull;
    h_ ^= h_ >> 29;
  }
  uint64_t h_ = 0x9e3779b97f4a7c15ull ^ 0xcbf29ce484222325ull;  // hash_bytes' default seed
  unsigned char carry_[8] = {};
  int fill_ = 0;
  uint64_t size_ = 0;
};

/// Unbuffered: every write goes to the file and into the hash.
class HashingWriter : public std::streambuf {
 public:
  explicit HashingWriter(std::ostream& file) : file_(file) {}
  const StreamHash& hash() const { return hash_; }

 protected:
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    hash_.update(s, static_cast<size_t>(n));
    file_.write(s, n);
    return file_ ? n : 0;
  }
  int_type overflow(int_type c) override {
    if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
    const char ch = traits_type::to_char_type(c);
    return xsputn(&ch, 1) == 1 ? c : traits_type::eof();
  }

 private:
  std::ostream& file_;
  StreamHash hash_;
};

/// At most `size` bytes of the file, through a 1 MiB buffer (large reads go straight to the
/// caller), every byte into the hash.
class HashingReader : public std::streambuf {
 public:
  HashingReader(std::istream& file, uint64_t size) : file_(file), left_(size), buf_(size_t(1) << 20) {}
  /// Reads what the consumer left (into the hash); false when the file ends early.
  bool drain() {
    setg(nullptr, nullptr, nullptr);
    while (left_ > 0)
      if (!fill()) return false;
    return true;
  }
  const StreamHash& hash() const { return hash_; }

 protected:
  int_type underflow() override {
    if (gptr() < egptr()) return traits_type::to_int_type(*gptr());
    return fill() ? traits_type::to_int_type(*gptr()) : traits_type::eof();
  }
  std::streamsize xsgetn(char* s, std::streamsize n) override {
    std::streamsize got = 0;
    while (got < n) {
      if (gptr() < egptr()) {
        const std::streamsize k = std::min<std::streamsize>(n - got, egptr() - gptr());
        std::memcpy(s + got, gptr(), static_cast<size_t>(k));
        gbump(static_cast<int>(k));
        got += k;
        continue;
      }
      const uint64_t want = std::min<uint64_t>(static_cast<uint64_t>(n - got), left_);
      if (want == 0) break;
      if (want < buf_.size()) {
        if (!fill()) break;
        continue;
      }
      if (!file_.read(s + got, static_cast<std::streamsize>(want))) break;
      hash_.update(s + got, want);
      left_ -= want;
      got += static_cast<std::streamsize>(want);
    }
    return got;
  }

 private:
  bool fill() {
    const uint64_t want = std::min<uint64_t>(buf_.size(), left_);
    if (want == 0 || !file_.read(buf_.data(), static_cast<std::streamsize>(want))) return false;
    hash_.update(buf_.data(), want);
    left_ -= want;
    setg(buf_.data(), buf_.data(), buf_.data() + want);
    return true;
  }
  std::istream& file_;
  uint64_t left_;
  std::vector<char> buf_;
  StreamHash hash_;
};

}  // namespace

void cache_store(const std::string& path, uint64_t key, const std::string& blob) {
  cache_store(path, key, [&blob](std::ostream& out) { out.write(blob.data(), static_cast<std::streamsize>(blob.size())); });
}

void cache_store(const std::string& path, uint64_t key, const std::function<void(std::ostream&)>& write) {
  std::error_code ec;
  fs::create_directories(fs::path(path).parent_path(), ec);
  if (ec) throw OutputError(fs::path(path).parent_path().string() + ": cannot create: " + ec.message());
  Header h{};
  std::memcpy(h.magic, kMagic, 8);
  h.format = kFormat;
  h.key = key;
  const std::string tmp = path + ".tmp" + std::to_string(getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(&h), sizeof h);  // size and checksum follow the payload
    bool ok = static_cast<bool>(out);
    if (ok) {
      HashingWriter writer(out);
      std::ostream payload(&writer);
      try {
        write(payload);
      } catch (...) {
        out.close();
        fs::remove(tmp, ec);
        throw;
      }
      ok = payload && out;
      h.size = writer.hash().size();
      h.checksum = writer.hash().finish();
      out.seekp(0);
      out.write(reinterpret_cast<const char*>(&h), sizeof h);
      out.flush();
      ok = ok && out;
    }
    if (!ok) {
      out.close();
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

/// Opens a cache file and checks its header against `key` and its size: nullptr when it can be
/// read (`in` positioned at the payload), else why not.
static const char* open_entry(const std::string& path, uint64_t key, std::ifstream& in, Header& h) {
  in.open(path, std::ios::binary);
  if (!in) return "absent";
  if (!in.read(reinterpret_cast<char*>(&h), sizeof h)) return "truncated header";
  if (std::memcmp(h.magic, kMagic, 8) != 0) return "not a polychrome cache file";
  if (h.format != kFormat) return "another cache format version";
  if (h.key != key) return "stale: made for another mesh or other options";
  std::error_code ec;
  const auto file_size = fs::file_size(path, ec);
  if (ec || file_size != sizeof h + h.size) return "truncated or oversized payload";
  return nullptr;
}

bool cache_load(const std::string& path, uint64_t key, const std::function<void(std::istream&)>& read,
                std::string* why) {
  auto fail = [&](const char* reason) {
    if (why) *why = reason;
    return false;
  };
  std::ifstream in;
  Header h{};
  if (const char* reason = open_entry(path, key, in, h)) return fail(reason);
  HashingReader reader(in, h.size);
  {
    std::istream payload(&reader);
    read(payload);
  }
  if (!reader.drain()) return fail("truncated payload");
  if (reader.hash().finish() != h.checksum) return fail("checksum mismatch (corrupt)");
  if (why) why->clear();
  return true;
}

std::optional<std::string> cache_load(const std::string& path, uint64_t key, std::string* why) {
  auto fail = [&](const char* reason) -> std::optional<std::string> {
    if (why) *why = reason;
    return std::nullopt;
  };
  std::ifstream in;
  Header h{};
  if (const char* reason = open_entry(path, key, in, h)) return fail(reason);
  std::string blob(h.size, '\0');
  if (!in.read(blob.data(), static_cast<std::streamsize>(h.size))) return fail("truncated payload");
  if (hash_bytes(blob.data(), blob.size()) != h.checksum) return fail("checksum mismatch (corrupt)");
  if (why) why->clear();
  return blob;
}

}  // namespace polychrome
