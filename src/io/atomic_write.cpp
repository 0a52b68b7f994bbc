// polychrome — atomic_write: write a temporary file beside the target, then rename it over.
//
// rename(2) within one directory is atomic, so readers of `path` see the old file or the
// whole new one, never a partial write. Any failure (the body throwing, a full disk, a
// missing directory) removes the temporary.
#include <atomic>
#include <cerrno>
#include <cstring>
#include <random>
#include <streambuf>
#include <vector>

#include <fcntl.h>
#include <unistd.h>

#include "polychrome/error.h"
#include "polychrome/io/write_mesh.h"

namespace polychrome {
namespace {

/// An output streambuf over a file descriptor that remembers the first errno it met.
class FdStreambuf : public std::streambuf {
 public:
  explicit FdStreambuf(int fd) : fd_(fd), buffer_(1 << 16) { setp(buffer_.data(), buffer_.data() + buffer_.size()); }
  int error() const { return error_; }
  /// Writes out what is buffered; false on failure (error() says why).
  bool flush_all() { return sync() == 0; }

 protected:
  int_type overflow(int_type ch) override {
    if (sync() != 0) return traits_type::eof();
    if (!traits_type::eq_int_type(ch, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(ch);
      pbump(1);
    }
    return traits_type::not_eof(ch);
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    if (n >= static_cast<std::streamsize>(buffer_.size())) {  // large blocks go straight through
      if (sync() != 0 || !write_all(s, static_cast<size_t>(n))) return 0;
      return n;
    }
    return std::streambuf::xsputn(s, n);
  }
  int sync() override {
    const size_t n = static_cast<size_t>(pptr() - pbase());
    if (n > 0 && !write_all(pbase(), n)) return -1;
    setp(buffer_.data(), buffer_.data() + buffer_.size());
    return error_ ? -1 : 0;
  }

 private:
  bool write_all(const char* p, size_t n) {
    if (error_) return false;
    while (n > 0) {
      const ssize_t w = ::write(fd_, p, n);
      if (w < 0) {
        if (errno == EINTR) continue;
        error_ = errno;
        return false;
      }
      p += w;
      n -= static_cast<size_t>(w);
    }
    return true;
  }

  int fd_;
  std::vector<char> buffer_;
  int error_ = 0;
};

[[noreturn]] void fail_write(const std::string& path, int err) {
  throw OutputError(path + ": cannot write: " + std::strerror(err));
}

std::string temp_name(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  static const unsigned salt = std::random_device{}();
  return path + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(salt % 100000) + "-" +
         std::to_string(counter.fetch_add(1));
}

}  // namespace

void atomic_write(const std::string& path, const std::function<void(std::ostream&)>& body) {
  std::string tmp;
  int fd = -1;
  for (int attempt = 0; attempt < 100 && fd < 0; ++attempt) {
    tmp = temp_name(path);
    fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0 && errno != EEXIST) fail_write(path, errno);
  }
  if (fd < 0) fail_write(path, EEXIST);
  const auto discard = [&] {
    if (fd >= 0) ::close(fd);
    fd = -1;
    ::unlink(tmp.c_str());
  };
  try {
    FdStreambuf buf(fd);
    std::ostream os(&buf);
    body(os);
    os.flush();
    if (!buf.flush_all() || !os) fail_write(path, buf.error() ? buf.error() : EIO);
    if (::fsync(fd) != 0 && errno != EINVAL && errno != EROFS) fail_write(path, errno);
    const int c = ::close(fd);
    fd = -1;
    if (c != 0) fail_write(path, errno);
    if (::rename(tmp.c_str(), path.c_str()) != 0) fail_write(path, errno);
  } catch (...) {
    discard();
    throw;
  }
}

}  // namespace polychrome
