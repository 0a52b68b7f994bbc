// polychrome CLI — the default demo mesh and scribbles the project ships.
#pragma once

#include <string>

namespace polychrome::cli {

/// Path of the default demo mesh. The mesh comes from Debian's libcgal-demo data archive
/// (installed by scripts/install-deps); it is extracted once into the user's cache folder
/// ($XDG_CACHE_HOME/polychrome or ~/.cache/polychrome). Throws InputError when the archive is absent.
std::string default_demo_mesh();
/// Path of the scribbles shipped for the demo mesh: demo/<mesh>.scribbles.json beside the
/// executable, or in ../share/polychrome/demo when installed. Throws InputError when absent.
std::string default_demo_scribbles();

}  // namespace polychrome::cli
