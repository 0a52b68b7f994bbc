// PNG in and out through libpng's simplified API (no setjmp/longjmp in C++ frames).
#include <png.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "polychrome/error.h"
#include "render_mesh.h"

namespace polychrome {

void write_png(const std::string& path, const std::vector<uint8_t>& rgba, int w, int h) {
  if (w < 1 || h < 1 || rgba.size() != static_cast<size_t>(w) * h * 4)
    throw InputError(path, "", "picture of " + std::to_string(rgba.size()) + " bytes is not " + std::to_string(w) +
                                   "x" + std::to_string(h) + " RGBA");
  // Opaque pictures are written as RGB: a quarter smaller.
  bool opaque = true;
  for (size_t i = 3; i < rgba.size() && opaque; i += 4) opaque = rgba[i] == 255;
  std::vector<uint8_t> rgb;
  if (opaque) {
    rgb.resize(static_cast<size_t>(w) * h * 3);
    for (size_t p = 0, n = static_cast<size_t>(w) * h; p < n; ++p)
      for (int k = 0; k < 3; ++k) rgb[3 * p + k] = rgba[4 * p + k];
  }

  // A temporary beside the target, renamed into place: readers never see half a picture.
  static std::atomic<int> counter{0};
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw OutputError(path + ": cannot write: " + std::strerror(errno));
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  image.width = static_cast<png_uint_32>(w);
  image.height = static_cast<png_uint_32>(h);
  image.format = opaque ? PNG_FORMAT_RGB : PNG_FORMAT_RGBA;
  const void* data = opaque ? static_cast<const void*>(rgb.data()) : static_cast<const void*>(rgba.data());
  int ok = png_image_write_to_stdio(&image, f, 0, data, 0, nullptr);
  std::string problem = ok ? "" : std::string("libpng: ") + image.message;
  png_image_free(&image);
  if (std::ferror(f) && problem.empty()) problem = std::strerror(errno);
  if (std::fclose(f) != 0 && problem.empty()) problem = std::strerror(errno);
  std::error_code ec;
  if (problem.empty()) {
    std::filesystem::rename(tmp, path, ec);
    if (ec) problem = ec.message();
  }
  if (!problem.empty()) {
    std::filesystem::remove(tmp, ec);
    throw OutputError(path + ": cannot write: " + problem);
  }
}

std::vector<uint8_t> read_png(const std::string& path, int* w, int* h) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path.c_str()))
    throw InputError(path, "", std::string("not a readable PNG: ") + image.message);
  image.format = PNG_FORMAT_RGBA;
  std::vector<uint8_t> out(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, out.data(), 0, nullptr)) {
    std::string message = image.message;
    png_image_free(&image);
    throw InputError(path, "", "bad PNG: " + message);
  }
  *w = static_cast<int>(image.width);
  *h = static_cast<int>(image.height);
  png_image_free(&image);
  return out;
}

}  // namespace polychrome
