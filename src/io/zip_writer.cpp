// polychrome — ZipWriter: PKWARE APPNOTE 6.3 §4.3 layout, version 2.0 entries, no data
// descriptors (sizes and CRC are known before each local header is written).
#include "zip_writer.h"

#include <limits>

#include <zlib.h>

#include "polychrome/error.h"

namespace polychrome::io_detail {
namespace {

void le16(std::string& b, uint32_t v) {
  b.push_back(static_cast<char>(v & 0xff));
  b.push_back(static_cast<char>((v >> 8) & 0xff));
}
void le32(std::string& b, uint32_t v) {
  le16(b, v & 0xffff);
  le16(b, v >> 16);
}

constexpr uint32_t kDosTime = 0;                      // 00:00:00
constexpr uint32_t kDosDate = (1 << 5) | 1;           // 1980-01-01: reproducible archives

}  // namespace

std::string deflate_raw(const std::string& data) {
  z_stream z{};
  if (deflateInit2(&z, Z_DEFAULT_COMPRESSION, Z_DEFLATED, -15, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    throw OutputError("zip: deflateInit2 failed");
  std::string out(deflateBound(&z, static_cast<uLong>(data.size())), '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  z.avail_in = static_cast<uInt>(data.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  const int rc = deflate(&z, Z_FINISH);
  const size_t n = z.total_out;
  deflateEnd(&z);
  if (rc != Z_STREAM_END) throw OutputError("zip: deflate failed");
  out.resize(n);
  return out;
}

void ZipWriter::bytes(const std::string& b) {
  os_.write(b.data(), static_cast<std::streamsize>(b.size()));
  written_ += b.size();
}

void ZipWriter::add(const std::string& name, const std::string& data) {
  constexpr uint64_t kMax = std::numeric_limits<uint32_t>::max();
  if (data.size() >= kMax) throw InputError("3MF", name, "larger than 4 GiB (zip64 is not supported)");
  const std::string packed = deflate_raw(data);
  Entry e{name, static_cast<uint32_t>(crc32(0L, reinterpret_cast<const Bytef*>(data.data()), static_cast<uInt>(data.size()))),
          static_cast<uint32_t>(packed.size()), static_cast<uint32_t>(data.size()), static_cast<uint32_t>(written_)};
  if (written_ + packed.size() + 64 + name.size() >= kMax) throw InputError("3MF", name, "archive larger than 4 GiB");
  std::string h;
  le32(h, 0x04034b50);
  le16(h, 20);  // version needed: 2.0 (deflate)
  le16(h, 0);   // flags
  le16(h, 8);   // deflate
  le16(h, kDosTime);
  le16(h, kDosDate);
  le32(h, e.crc);
  le32(h, e.compressed);
  le32(h, e.size);
  le16(h, static_cast<uint32_t>(name.size()));
  le16(h, 0);
  h += name;
  bytes(h);
  bytes(packed);
  entries_.push_back(e);
}

void ZipWriter::finish() {
  const uint64_t dir_start = written_;
  std::string d;
  for (const Entry& e : entries_) {
    le32(d, 0x02014b50);
    le16(d, 20);  // made by: 2.0, MS-DOS attributes
    le16(d, 20);
    le16(d, 0);
    le16(d, 8);
    le16(d, kDosTime);
    le16(d, kDosDate);
    le32(d, e.crc);
    le32(d, e.compressed);
    le32(d, e.size);
    le16(d, static_cast<uint32_t>(e.name.size()));
    le16(d, 0);  // extra
    le16(d, 0);  // comment
    le16(d, 0);  // disk
    le16(d, 0);  // internal attributes
    le32(d, 0);  // external attributes
    le32(d, e.offset);
    d += e.name;
  }
  if (dir_start + d.size() >= std::numeric_limits<uint32_t>::max()) throw InputError("3MF", "zip", "archive larger than 4 GiB");
  le32(d, 0x06054b50);
  le16(d, 0);
  le16(d, 0);
  le16(d, static_cast<uint32_t>(entries_.size()));
  le16(d, static_cast<uint32_t>(entries_.size()));
  le32(d, static_cast<uint32_t>(d.size() - 0));  // placeholder, fixed below
  le32(d, static_cast<uint32_t>(dir_start));
  le16(d, 0);
  // Central directory size: everything before the 22-byte end record.
  const uint32_t dir_size = static_cast<uint32_t>(d.size() - 22);
  std::string sz;
  le32(sz, dir_size);
  d.replace(d.size() - 22 + 12, 4, sz);
  bytes(d);
}

}  // namespace polychrome::io_detail
