// polychrome — a minimal zip archive writer (internal; for the 3MF package). Entries are
// deflated with zlib (raw deflate, method 8) and the archive is written in one pass: local
// headers, data, central directory, end record. No zip64: an archive over 4 GiB is refused.
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace polychrome::io_detail {

class ZipWriter {
 public:
  explicit ZipWriter(std::ostream& os) : os_(os) {}
  /// Adds one file (name with '/' separators, e.g. "3D/3dmodel.model").
  void add(const std::string& name, const std::string& data);
  /// Writes the central directory; call once after the last add().
  void finish();

 private:
  struct Entry {
    std::string name;
    uint32_t crc, compressed, size, offset;
  };
  std::ostream& os_;
  std::vector<Entry> entries_;
  uint64_t written_ = 0;
  void bytes(const std::string& b);
};

/// Raw deflate (no zlib header) of data at the default level.
std::string deflate_raw(const std::string& data);

}  // namespace polychrome::io_detail
