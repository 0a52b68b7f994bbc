#include "demo.h"

#include <cstdlib>
#include <filesystem>
#include <string>

#include <unistd.h>

#include "polychrome/error.h"

namespace polychrome::cli {

namespace fs = std::filesystem;

namespace {
constexpr const char* kArchive = "/usr/share/doc/libcgal-dev/data.tar.gz";
constexpr const char* kMember = "data/meshes/camel.off";
constexpr const char* kName = "camel";

fs::path cache_dir() {
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return fs::path(x) / "polychrome";
  if (const char* h = std::getenv("HOME"); h && *h) return fs::path(h) / ".cache" / "polychrome";
  return fs::temp_directory_path() / "polychrome";
}
}  // namespace

std::string default_demo_mesh() {
  fs::path dir = cache_dir() / "demo";
  fs::path target = dir / (std::string(kName) + ".off");
  if (fs::exists(target)) return target.string();
  if (!fs::exists(kArchive))
    throw InputError(kArchive, "", "missing: the demo mesh comes from Debian's libcgal-demo (run scripts/install-deps)");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw OutputError(dir.string() + ": cannot create: " + ec.message());
  fs::path tmp = dir / (std::string(kName) + ".off.tmp" + std::to_string(getpid()));
  std::string cmd = std::string("tar -xzOf ") + kArchive + " " + kMember + " > '" + tmp.string() + "' 2>/dev/null";
  if (std::system(cmd.c_str()) != 0 || !fs::exists(tmp) || fs::file_size(tmp) == 0) {
    fs::remove(tmp, ec);
    throw InputError(kArchive, kMember, "cannot extract the demo mesh");
  }
  fs::rename(tmp, target, ec);
  if (ec) throw OutputError(target.string() + ": cannot write: " + ec.message());
  return target.string();
}

std::string default_demo_scribbles() {
  // Beside the executable: <bin>/demo in the build tree (a link to the source tree's demo/),
  // <bin>/../share/polychrome/demo when installed.
  const std::string file = std::string(kName) + ".scribbles.json";
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw InputError("/proc/self/exe", "", "cannot locate the executable to find the demo scribbles");
  const fs::path bin = exe.parent_path();
  for (const fs::path& dir : {bin / "demo", bin / ".." / "share" / "polychrome" / "demo"})
    if (fs::is_regular_file(dir / file, ec)) return (dir / file).lexically_normal().string();
  throw InputError((bin / "demo" / file).string(), "",
                   "missing (nor in ../share/polychrome/demo): the demo scribbles ship with polychrome");
}

}  // namespace polychrome::cli
