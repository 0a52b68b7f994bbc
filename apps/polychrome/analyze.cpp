// polychrome analyze — what the algorithm sees, as a colored mesh (or a picture of one):
// mean curvature, edge similarities, valley triangles, the feature-line field, and where the
// propagation of given strokes is least sure (the label margin: "scribble here next").
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>

#include "command.h"
#include "polychrome/error.h"
#include "polychrome/io/read_mesh.h"
#include "polychrome/io/write_mesh.h"
#include "polychrome/propagation/colorizer.h"
#include "polychrome/propagation/label_margin.h"
#include "polychrome/scribbles.h"
#include "render_args.h"

namespace polychrome::cli {
namespace {

struct AnalyzeArgs {
  std::string mesh, out, show, scribbles;
  bool basic = false;
  RenderArgs render;
};

std::string lower_extension(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

Vec3 hex(unsigned rgb) { return Vec3((rgb >> 16) & 255, (rgb >> 8) & 255, rgb & 255) / 255.0; }

/// Piecewise-linear interpolation through equally spaced color stops, t in [0, 1].
template <size_t N>
Vec3 ramp(const std::array<unsigned, N>& stops, double t) {
  t = std::clamp(std::isfinite(t) ? t : 0.5, 0.0, 1.0) * (N - 1);
  const size_t i = std::min(static_cast<size_t>(t), N - 2);
  const double f = t - static_cast<double>(i);
  return (1 - f) * hex(stops[i]) + f * hex(stops[i + 1]);
}

/// Diverging map (ColorBrewer RdBu): −1 dark blue, 0 white, +1 dark red.
Vec3 diverging(double t) {
  static const std::array<unsigned, 11> rdbu = {0x053061, 0x2166ac, 0x4393c3, 0x92c5de, 0xd1e5f0, 0xf7f7f7,
                                                0xfddbc7, 0xf4a582, 0xd6604d, 0xb2182b, 0x67001f};
  return ramp(rdbu, 0.5 * (t + 1));
}

/// Sequential map (viridis): 0 dark purple, 1 yellow.
Vec3 sequential(double t) {
  static const std::array<unsigned, 9> viridis = {0x440154, 0x472c7a, 0x3b518b, 0x2c718e, 0x21908d,
                                                  0x27ad81, 0x5cc863, 0xaadc32, 0xfde725};
  return ramp(viridis, t);
}

/// The q-quantile (0..1) of finite values; 0 when there are none.
double quantile(std::vector<double> v, double q) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

void info(const std::string& line) {
  if (!common().quiet) std::cerr << "polychrome: " << line << "\n";
}

std::string fixed(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g", x);
  return buf;
}

const Vec3 kUndefined(0.5, 0.5, 0.5);

/// Mean curvature H (convex positive), blue−white−red over [−R, R], R = 98th percentile of |H|.
std::vector<Vec3> show_curvature(const Colorizer& c) {
  const std::vector<double>& H = c.mean_curvature();
  std::vector<double> a(H.size());
  std::transform(H.begin(), H.end(), a.begin(), [](double x) { return std::abs(x); });
  const double R = quantile(a, 0.98);
  std::vector<Vec3> out(H.size());
  for (size_t v = 0; v < H.size(); ++v) out[v] = R > 0 ? diverging(H[v] / R) : diverging(0);
  info("curvature: H in [" + fixed(H.empty() ? 0 : *std::min_element(H.begin(), H.end())) + ", " +
       fixed(H.empty() ? 0 : *std::max_element(H.begin(), H.end())) + "], colors saturate at |H| = " + fixed(R));
  return out;
}

/// Per vertex, the smallest similarity of its edges: s_ij (Eq. 2) for --basic, else the
/// penalized ŝ_ij = s_ij (1 − P_ij) (Eq. 8) the weights see. Viridis over [2nd, 98th percentile].
std::vector<Vec3> show_similarity(const Colorizer& c, bool basic) {
  const Topology& topo = c.topology();
  const std::vector<double>& s = c.similarity();
  const std::vector<double>& P = c.penalty();
  const int nv = c.mesh().num_vertices();
  std::vector<double> m(nv, std::numeric_limits<double>::quiet_NaN());
  for (int v = 0; v < nv; ++v)
    for (int i = topo.ring_offset[v]; i < topo.ring_offset[v + 1]; ++i) {
      const int e = topo.ring_edge[i];
      const double x = basic || P.empty() ? s[e] : s[e] * (1 - P[e]);
      if (std::isfinite(x) && !(m[v] <= x)) m[v] = x;
    }
  const double lo = quantile(m, 0.02), hi = quantile(m, 0.98);
  std::vector<Vec3> out(nv);
  for (int v = 0; v < nv; ++v)
    out[v] = !std::isfinite(m[v]) ? kUndefined : hi - lo > 1e-12 ? sequential((m[v] - lo) / (hi - lo)) : sequential(1);
  info(std::string(basic ? "similarity s" : "penalized similarity s(1-P)") + ": per-vertex minimum, colors span [" +
       fixed(lo) + ", " + fixed(hi) + "] (dark = low = a barrier)");
  return out;
}

/// The vertices of the triangles a valley (or a hand-drawn feature line) passes through, red on gray.
std::vector<Vec3> show_valleys(const Colorizer& c) {
  const Mesh& mesh = c.mesh();
  const std::vector<char>& valley = c.valley_triangles();
  std::vector<Vec3> out(mesh.num_vertices(), hex(0xd9d9d9));
  int n = 0;
  for (int t = 0; t < mesh.num_triangles() && t < static_cast<int>(valley.size()); ++t)
    if (valley[t]) {
      ++n;
      for (int v : mesh.triangles[t]) out[v] = hex(0xd62020);
    }
  info("valleys: " + std::to_string(n) + " of " + std::to_string(mesh.num_triangles()) + " triangles");
  return out;
}

/// The feature-line field F(v) (Sec. 4.2) as a color, (F + 1) / 2, gray where it is undefined.
std::vector<Vec3> show_field(const Colorizer& c) {
  const std::vector<Vec3>& F = c.field();
  std::vector<Vec3> out(F.size(), kUndefined);
  int defined = 0;
  for (size_t v = 0; v < F.size(); ++v)
    if (F[v].allFinite() && F[v].norm() > 1e-8) {
      out[v] = ((F[v].normalized() + Vec3::Ones()) / 2).cwiseMax(0.0).cwiseMin(1.0);
      ++defined;
    }
  info("field: defined at " + std::to_string(defined) + " of " + std::to_string(F.size()) + " vertices");
  return out;
}

/// The margin between each vertex's two leading labels' propagated values after colorizing the
/// strokes (label_margin.h): viridis over [0, 1], dark = uncertain; gray where no stroke reaches.
/// Lists the largest uncertain regions (margin < 0.2) on stderr, where a next stroke helps most.
std::vector<Vec3> show_uncertainty(Colorizer& c, const Scribbles& scribbles, const std::string& path) {
  if (scribbles.strokes.empty()) throw InputError(path.empty() ? "--scribbles" : path, "strokes", "--show uncertainty needs strokes");
  c.colorize(scribbles);
  const LabelMargin lm = label_margin(c.mesh(), c.topology(), c.last_probabilities());
  std::vector<Vec3> out(lm.margin.size(), kUndefined);
  for (size_t v = 0; v < lm.margin.size(); ++v)
    if (std::isfinite(lm.margin[v])) out[v] = sequential(lm.margin[v]);
  info("uncertainty: margin P1 - P2 (dark = uncertain), " + std::to_string(lm.regions.size()) +
       " regions with margin < 0.2 (largest first):");
  for (const UncertainRegion& r : lm.regions)
    info("  center (" + fixed(r.center.x()) + ", " + fixed(r.center.y()) + ", " + fixed(r.center.z()) + ") vertex " +
         std::to_string(r.center_vertex) + ", radius " + fixed(r.radius) + ", area " + fixed(r.area) +
         ", min margin " + fixed(r.min_margin));
  return out;
}

int run_analyze(const AnalyzeArgs& a) {
  Mesh mesh = read_mesh(a.mesh);
  Scribbles scribbles;
  if (!a.scribbles.empty()) {
    scribbles = read_scribbles(a.scribbles);
    validate_scribbles(scribbles, mesh, a.scribbles);
  }
  ColorizerOptions opt;
  opt.method = a.basic ? Method::Basic : Method::Full;
  opt.progress = stderr_progress(common().quiet);
  Colorizer c(mesh, opt);
  if (!scribbles.feature_lines.empty())
    c.set_feature_triangles(feature_line_triangles(c.mesh(), c.topology(), c.locator(), scribbles));

  std::vector<Vec3> colors = a.show == "curvature"    ? show_curvature(c)
                             : a.show == "similarity" ? show_similarity(c, a.basic)
                             : a.show == "valleys"    ? show_valleys(c)
                             : a.show == "uncertainty" ? show_uncertainty(c, scribbles, a.scribbles)
                                                      : show_field(c);
  if (lower_extension(a.out) == ".png")
    render_png(mesh, &colors, a.render, a.out);
  else
    write_mesh(a.out, mesh, &colors);
  return kOk;
}

Register reg{{"analyze",
              "Show what the algorithm sees: curvature, similarity, valleys, the feature-line field or the "
              "propagation's uncertainty as vertex colors",
              [](CLI::App& sub) -> std::function<int()> {
                auto a = std::make_shared<AnalyzeArgs>();
                sub.add_option("mesh", a->mesh, "Input mesh: .obj .ply .off .stl .gltf .glb")->required();
                sub.add_option("-o,--output", a->out,
                               "Output: a colored mesh (.ply .obj .off .glb .gltf, input order kept) or a picture "
                               "(.png, drawn as `polychrome render` would)")
                    ->required();
                sub.add_option("--show", a->show,
                               "curvature: mean curvature H, blue (concave) - white (0) - red (convex), saturating "
                               "at the 98th percentile of |H|; similarity: per vertex the smallest similarity of its "
                               "edges, s(1-P) (Eq. 8; s of Eq. 2 with --basic), viridis from the 2nd to the 98th "
                               "percentile, dark = a barrier; valleys: vertices of valley triangles red on gray; "
                               "field: the feature-line field F as (F+1)/2, gray where undefined; uncertainty: after colorizing "
                               "--scribbles, the margin between each vertex's two leading labels' propagated values, "
                               "viridis over [0, 1], dark = uncertain (the largest uncertain regions, where a next "
                               "stroke helps most, are listed on stderr)")
                    ->required()
                    ->check(CLI::IsMember({"curvature", "similarity", "valleys", "field", "uncertainty"}));
                sub.add_option("-s,--scribbles", a->scribbles,
                               "Scribble file whose feature_lines count as valleys (Fig. 9); its strokes are used by --show "
                               "uncertainty only");
                sub.add_flag("--basic", a->basic, "Section 3 only: no valleys, field or penalties");
                add_render_options(sub, a->render);
                sub.footer(
                    "--view, --azimuth, --elevation, --size and --background apply to .png output. Exit status: 0 "
                    "success, 1 bad input (one line on stderr; no output file is left behind), 2 bad usage.");
                return [a]() {
                  const std::string ext = lower_extension(a->out);
                  if (ext != ".ply" && ext != ".obj" && ext != ".off" && ext != ".glb" && ext != ".gltf" &&
                      ext != ".png")
                    throw UsageError("--output " + a->out + ": unknown extension (use .ply .obj .off .glb .gltf .png)");
                  if (ext == ".png" && !have_renderer())
                    throw UsageError("--output " + a->out + ": this build cannot write pictures (no OSMesa/libpng)");
                  return run_analyze(*a);
                };
              },
              30}};

}  // namespace
}  // namespace polychrome::cli
