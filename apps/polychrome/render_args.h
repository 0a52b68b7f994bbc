// polychrome CLI — the camera and picture options shared by `render` and `analyze -o X.png`.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "polychrome/mesh.h"

namespace polychrome::cli {

struct RenderArgs {
  std::string view = "front";          ///< --view
  double azimuth = 0;                  ///< --azimuth, when azimuth_option->count() > 0
  double elevation = 0;                ///< --elevation, when elevation_option->count() > 0
  std::string size = "1024x1024";      ///< --size WxH
  std::string background = "#ffffff";  ///< --background #rrggbb
  CLI::Option* azimuth_option = nullptr;
  CLI::Option* elevation_option = nullptr;
};

/// Adds --view, --azimuth, --elevation, --size and --background to `sub` (validated at parse time:
/// a malformed value is a usage error, exit 2).
void add_render_options(CLI::App& sub, RenderArgs& a);

/// True when this build can draw pictures (OSMesa and libpng were found).
bool have_renderer();

/// Draws the mesh with these colors (nullptr: the mesh's own, or flat gray) and writes the PNG
/// atomically. Throws UsageError when this build has no renderer.
void render_png(const Mesh& mesh, const std::vector<Vec3>* colors, const RenderArgs& a, const std::string& out);

}  // namespace polychrome::cli
