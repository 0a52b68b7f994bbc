// polychrome render — a colored mesh as a PNG, drawn offscreen (no display needed).
#include <algorithm>
#include <cctype>
#include <filesystem>

#include "command.h"
#include "polychrome/error.h"
#include "polychrome/io/read_mesh.h"
#include "render_args.h"

#ifdef POLYCHROME_HAVE_RENDER
#include "polychrome/scribbles.h"
#include "render_mesh.h"
#include "scribble_overlay.h"
#endif

namespace polychrome::cli {
namespace {

/// "WxH" with 1 <= W, H <= 16384; false otherwise.
bool parse_size(const std::string& s, int* w, int* h) {
  const size_t x = s.find_first_of("xX");
  if (x == std::string::npos || x == 0 || x + 1 >= s.size()) return false;
  auto number = [](const std::string& t, int* out) {
    if (t.size() > 5 || !std::all_of(t.begin(), t.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }))
      return false;
    *out = std::stoi(t);
    return *out >= 1 && *out <= 16384;
  };
  return number(s.substr(0, x), w) && number(s.substr(x + 1), h);
}

bool is_hex_color(const std::string& s) {
  const size_t start = !s.empty() && s[0] == '#' ? 1 : 0;
  return s.size() == start + 6 &&
         std::all_of(s.begin() + start, s.end(), [](char c) { return std::isxdigit(static_cast<unsigned char>(c)); });
}

std::string lower_extension(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

}  // namespace

void add_render_options(CLI::App& sub, RenderArgs& a) {
  sub.add_option("--view", a.view,
                 "Named view (default front): front looks from +z with +y up, right from +x, top from +y, "
                 "iso = azimuth 45 elevation 30")
      ->check(CLI::IsMember({"front", "back", "left", "right", "top", "bottom", "iso"}, CLI::ignore_case));
  a.azimuth_option = sub.add_option("--azimuth", a.azimuth,
                                    "Camera azimuth in degrees about +y, from +z toward +x (overrides --view's)");
  a.elevation_option = sub.add_option("--elevation", a.elevation,
                                      "Camera elevation in degrees above the xz plane, 90 = from above (overrides --view's)");
  a.azimuth_option->check(CLI::Range(-36000.0, 36000.0));
  a.elevation_option->check(CLI::Range(-90.0, 90.0));
  sub.add_option("--size", a.size, "Picture size WxH in pixels (default 1024x1024, at most 16384 a side)")
      ->check(CLI::Validator(
          [](std::string& s) {
            int w, h;
            return parse_size(s, &w, &h) ? std::string() : "'" + s + "' is not WxH with 1 <= W, H <= 16384";
          },
          "WxH"));
  sub.add_option("--background", a.background, "Background color #rrggbb (default #ffffff)")
      ->check(CLI::Validator(
          [](std::string& s) { return is_hex_color(s) ? std::string() : "'" + s + "' is not #rrggbb"; }, "#RRGGBB"));
}

#ifdef POLYCHROME_HAVE_RENDER

bool have_renderer() { return true; }

void render_png(const Mesh& mesh, const std::vector<Vec3>* colors, const RenderArgs& a, const std::string& out) {
  RenderOptions o;
  if (!parse_size(a.size, &o.width, &o.height)) throw UsageError("--size " + a.size + ": not WxH");
  o.view = parse_view(a.view);
  double az, el;
  view_angles(o.view, &az, &el);
  const bool has_az = a.azimuth_option && a.azimuth_option->count() > 0;
  const bool has_el = a.elevation_option && a.elevation_option->count() > 0;
  if (has_az || has_el) {
    o.azimuth_deg = has_az ? a.azimuth : az;
    o.elevation_deg = has_el ? a.elevation : el;
  }
  o.background = parse_hex_color(a.background);
  int w, h;
  std::vector<uint8_t> rgba = render_rgba(mesh, colors, o, &w, &h);
  write_png(out, rgba, w, h);
}

namespace {

struct RenderCommandArgs {
  std::string mesh, out, scribbles;
  double stroke_width = OverlayOptions{}.width;
  RenderArgs render;
};

Register reg{{"render",
              "Draw a (colored) mesh offscreen and write a PNG: smooth shading, two lights, camera fitted to the mesh",
              [](CLI::App& sub) -> std::function<int()> {
                auto a = std::make_shared<RenderCommandArgs>();
                sub.add_option("mesh", a->mesh, "Input mesh: .obj .ply .off .stl .gltf .glb; vertex colors are drawn when "
                                                "present, flat gray (#c8c8c8) otherwise")
                    ->required();
                sub.add_option("-o,--output", a->out, "Output picture (.png)")->required();
                add_render_options(sub, a->render);
                sub.add_option("-s,--scribbles", a->scribbles,
                               "Draw the strokes (in their colors) and feature lines (black) of this scribble "
                               "file over the mesh");
                sub.add_option("--stroke-width", a->stroke_width,
                               "Half-width of drawn scribbles, as a fraction of the bounding-box diagonal "
                               "(default 0.006)")
                    ->check(CLI::Range(0.0, 0.5));
                sub.footer(
                    "The projection is orthographic and fitted to the mesh in the chosen view. Exit status: 0 "
                    "success, 1 bad input or unwritable output (one line on stderr; no output file is left "
                    "behind), 2 bad usage.");
                return [a]() {
                  if (lower_extension(a->out) != ".png") throw UsageError("--output " + a->out + ": must end in .png");
                  Mesh mesh = read_mesh(a->mesh);
                  if (a->scribbles.empty()) {
                    render_png(mesh, nullptr, a->render, a->out);
                  } else {
                    Scribbles s = read_scribbles(a->scribbles);
                    validate_scribbles(s, mesh, a->scribbles);
                    OverlayOptions overlay;
                    overlay.width = a->stroke_width;
                    std::vector<Vec3> base =
                        mesh.colors ? *mesh.colors
                                    : std::vector<Vec3>(mesh.num_vertices(), RenderOptions{}.default_color);
                    std::vector<Vec3> colors = paint_scribbles(mesh, s, std::move(base), overlay);
                    render_png(mesh, &colors, a->render, a->out);
                  }
                  return static_cast<int>(kOk);
                };
              },
              40}};

}  // namespace

#else

bool have_renderer() { return false; }

void render_png(const Mesh&, const std::vector<Vec3>*, const RenderArgs&, const std::string& out) {
  throw UsageError(out + ": this polychrome was built without OSMesa/libpng, so it cannot write pictures");
}

#endif

}  // namespace polychrome::cli
