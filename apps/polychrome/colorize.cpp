// polychrome colorize — scribbles in, colored mesh and labels out.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>

#include "command.h"
#include "cut_options.h"
#include "demo.h"
#include "polychrome/error.h"
#include "polychrome/io/read_mesh.h"
#include "polychrome/io/write_3mf.h"
#include "polychrome/io/write_mesh.h"
#include "polychrome/memory_budget.h"
#include "polychrome/multires/proxy_budget.h"
#include "polychrome/multires/proxy_colorizer.h"
#include "polychrome/propagation/colorizer.h"
#include "polychrome/propagation/preprocess_cache.h"
#include "polychrome/regions/crisp_borders.h"
#include "polychrome/scribbles.h"

namespace polychrome::cli {
namespace {

namespace fs = std::filesystem;

struct ColorizeArgs {
  std::string mesh, scribbles, out, face_labels, vertex_labels, face_sources, report;
  bool basic = false;
  bool crisp = false;
  double scale_to = 0;
  bool no_cache = false;
  bool no_refinement = false;
  double shape_diameter = -1;
  double shape_diameter_threshold = -1;
  double minima_rule = -1;
  double cut_minima = -1;
  double minima_across = -1;
  double cut_shape_diameter = -1;
  CutArgs cut;
  double concavity = -1;
  double concavity_convex_eta = -1;
  bool valley_gates = false;
  double bottleneck_band = -1;
  bool bottleneck_without_cotan = false;
  bool bottleneck_leading_two = false;
  double bottleneck_min_region = -1;
  double distance_compensation = -1;
  std::vector<double> border_choice;
  double prior = -1;
  double prior_bandwidth = -1;
  double prior_reach = -1;
  double prior_gate = -1;
  int prior_leading = -1;
  double prior_sdf = -1;
  double prior_curvature = -1;
  double prior_confident = -1;
  bool prior_normalize = false;
  int shape_diameter_samples = 0;
  std::string cache_dir;
  std::string weights = "global";
  std::string cut_off = "floor";
  std::string proxy = "auto";  // auto | off | a face count
  bool no_band = false;
  double band_margin = 0.0;
};

/// --proxy: 0 for the full-resolution path, else the proxy's face count.
int proxy_faces(const std::string& arg, const Mesh& mesh, const std::string& mesh_path) {
  if (arg == "off") {
    check_memory_budget(mesh, mesh_path);
    return 0;
  }
  if (arg == "auto") {
    const int f = auto_proxy_faces(mesh, available_memory_bytes());
    if (f > 0)
      warn(std::to_string(mesh.num_faces()) + " faces do not fit in memory at full resolution: solving on a proxy of " +
           std::to_string(f) + " faces, borders re-solved at full resolution (--proxy; README, \"The proxy path\")");
    return f;
  }
  const double x = std::stod(arg);  // checked by the option's validator
  return x < 1 ? std::max(1, static_cast<int>(x * mesh.num_faces())) : static_cast<int>(x);
}

std::string lower_extension(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

int run_colorize(const ColorizeArgs& a) {
  using clock = std::chrono::steady_clock;
  const std::string mesh_path = a.mesh.empty() ? default_demo_mesh() : a.mesh;
  const std::string scribble_path = a.scribbles.empty() ? default_demo_scribbles() : a.scribbles;

  ReadOptions ro;
  ro.max_memory_bytes = available_memory_bytes();
  Mesh mesh = read_mesh(mesh_path, ro);
  const int proxy_target = proxy_faces(a.proxy, mesh, mesh_path);
  Scribbles scribbles = read_scribbles(scribble_path);
  validate_scribbles(scribbles, mesh, scribble_path);
  if (scribbles.strokes.empty()) throw InputError(scribble_path, "strokes", "no strokes: nothing to propagate");
  if (lower_extension(a.out) == ".3mf") {  // refused before the preprocessing, not after it
    std::vector<std::string> colors;
    for (const Stroke& st : scribbles.strokes)
      if (std::find(colors.begin(), colors.end(), stroke_color(st)) == colors.end()) colors.push_back(stroke_color(st));
    if (static_cast<int>(colors.size()) > kMax3mfLabels)
      throw InputError(scribble_path, "strokes",
                       std::to_string(colors.size()) + " stroke colors: a 3MF export takes at most " +
                           std::to_string(kMax3mfLabels) + " (one extruder per label)");
  }

  ColorizerOptions opt;
  opt.method = a.basic ? Method::Basic : Method::Full;
  opt.weights.mode = a.weights == "literal" ? WeightMode::Literal : WeightMode::Global;
  if (a.cut_off == "unpenalized") opt.weights.cut_off_regions = CutOffRegions::UnpenalizedFallback;
  if (a.no_refinement) opt.refinement.enabled = false;
  if (a.shape_diameter >= 0) opt.shape_diameter.strength = a.shape_diameter;
  if (a.shape_diameter_threshold >= 0) opt.shape_diameter.threshold = a.shape_diameter_threshold;
  if (a.minima_rule >= 0) opt.minima.strength = a.minima_rule;
  if (a.minima_across >= 0) opt.minima.across = a.minima_across;
  if (a.cut_minima >= 0) opt.refinement.minima = a.cut_minima;
  if (a.cut_shape_diameter >= 0) opt.refinement.shape_diameter = a.cut_shape_diameter;
  a.cut.apply(opt.refinement);
  if (a.concavity >= 0) opt.concavity.strength = a.concavity;
  if (a.concavity_convex_eta >= 0) opt.concavity.convex_eta = a.concavity_convex_eta;
  if (a.valley_gates) opt.valley_gates.enabled = true;
  if (a.bottleneck_band >= 0) opt.bottleneck.band = a.bottleneck_band;
  if (a.bottleneck_without_cotan) opt.bottleneck.without_cotan = true;
  if (a.bottleneck_leading_two) opt.bottleneck.leading_two = true;
  if (a.bottleneck_min_region >= 0) opt.bottleneck.min_region = a.bottleneck_min_region;
  if (a.distance_compensation >= 0) opt.distance_compensation.strength = a.distance_compensation;
  opt.border_choice.compensation = a.border_choice;
  if (a.prior >= 0) opt.prior.strength = a.prior;
  if (a.prior_reach >= 0) opt.prior.reach = a.prior_reach;
  if (a.prior_gate >= 0) opt.prior.gate = a.prior_gate;
  if (a.prior_leading >= 0) opt.prior.leading = a.prior_leading;
  if (a.prior_bandwidth > 0) opt.prior.bandwidth = a.prior_bandwidth;
  if (a.prior_sdf >= 0) opt.prior.sdf_weight = a.prior_sdf;
  if (a.prior_curvature >= 0) opt.prior.curvature_weight = a.prior_curvature;
  if (a.prior_confident >= 0) opt.prior.confident = a.prior_confident;
  if (a.prior_normalize) opt.prior.normalize = true;
  if (a.shape_diameter_samples > 0) opt.shape_diameter.max_samples = a.shape_diameter_samples;
  opt.progress = stderr_progress(common().quiet);
  auto t0 = clock::now();
  CacheOptions cache;
  cache.enabled = !a.no_cache && proxy_target == 0;  // the proxy path is not cached
  cache.dir = a.cache_dir;
  CacheOutcome outcome;
  std::optional<Colorizer> colorizer;
  std::unique_ptr<ProxyColorizer> proxied;
  if (proxy_target == 0) {
    // The session takes the mesh over (at 6.4M faces a second copy is ~150 MB of the peak);
    // the outputs below read it back from the session.
    colorizer.emplace(open_colorizer(std::move(mesh), opt, cache, &outcome));
    if (cache.enabled && !outcome.hit && !outcome.stored) warn("preprocessing cache not written: " + outcome.note);
  } else {
    ProxyPathOptions po;
    po.simplification.target_faces = proxy_target;
    po.band.margin = a.band_margin;
    proxied = std::make_unique<ProxyColorizer>(mesh, opt, po);
  }
  const double preprocess_seconds = std::chrono::duration<double>(clock::now() - t0).count();
  const Mesh& input = colorizer ? colorizer->mesh() : mesh;  // the input mesh, wherever it is now
  Coloring result;
  Constraints constraints;
  if (colorizer) {
    result = colorizer->colorize(scribbles);
    constraints = scribble_constraints(colorizer->mesh(), colorizer->topology(), colorizer->locator(), scribbles);
  } else {
    result = proxied->solve(scribbles);
    const double transferred_seconds = result.solve_seconds;
    if (!a.no_band) {
      result = proxied->refine();
      result.solve_seconds += transferred_seconds;
    }
    constraints = proxied->constraints();
  }
  const LabelProbabilities& probabilities = colorizer ? colorizer->last_probabilities() : proxied->probabilities();

  if (result.uncolored_vertices > 0)
    warn(std::to_string(result.uncolored_vertices) +
         " vertices lie in components without any scribble: they keep their input color and label -1");

  const bool three_mf = lower_extension(a.out) == ".3mf";
  // --crisp: the mesh cut along the region borders; every output face lies in one region.
  CrispMesh crisp;
  std::vector<Vec3> crisp_colors;
  std::vector<int> crisp_vertex_labels;
  if (a.crisp) {
    crisp = crisp_borders(input, probabilities);
    crisp_colors = crisp_vertex_colors(crisp, constraints.label_rgb, result.vertex_colors);
    const int K = crisp.num_labels;
    crisp_vertex_labels = result.vertex_labels;
    for (int v = crisp.num_input_vertices; v < crisp.mesh.num_vertices(); ++v) {
      const double* row = &crisp.vertex_probabilities[static_cast<size_t>(v) * K];
      crisp_vertex_labels.push_back(static_cast<int>(std::max_element(row, row + K) - row));
    }
  }
  FaceRegions regions;
  regions.label_colors = constraints.label_rgb;
  regions.face_labels = a.crisp ? crisp.triangle_labels : result.face_labels;
  RegionWriteOptions wopt;
  wopt.scale_to_mm = a.scale_to;

  // Every output is written atomically; if a later one fails, the earlier ones of this run go too.
  std::vector<std::string> written;
  try {
    if (a.crisp) {
      write_mesh_regions(a.out, crisp.mesh, &crisp_colors, regions, wopt);
      if (lower_extension(a.out) == ".obj") written.push_back(fs::path(a.out).replace_extension(".mtl").string());
    } else if (three_mf) {
      write_mesh_regions(a.out, input, &result.vertex_colors, regions, wopt);
    } else {
      write_mesh(a.out, input, &result.vertex_colors);
    }
    written.push_back(a.out);
    if (!a.face_labels.empty()) {
      write_labels(a.face_labels, a.crisp ? crisp.triangle_labels : result.face_labels);
      written.push_back(a.face_labels);
    }
    if (!a.vertex_labels.empty()) {
      write_labels(a.vertex_labels, a.crisp ? crisp_vertex_labels : result.vertex_labels);
      written.push_back(a.vertex_labels);
    }
    if (!a.face_sources.empty()) {
      std::vector<int> sources(input.num_faces());
      if (a.crisp) {
        sources.resize(crisp.source_triangle.size());
        for (size_t t = 0; t < sources.size(); ++t) sources[t] = input.triangle_face[crisp.source_triangle[t]];
      } else {
        for (int f = 0; f < input.num_faces(); ++f) sources[f] = f;
      }
      write_labels(a.face_sources, sources);
      written.push_back(a.face_sources);
    }
    if (!a.report.empty()) {
      const PreprocessTimings& t = colorizer ? colorizer->timings() : proxied->proxy_colorizer().timings();
      nlohmann::json r = {
          {"mesh", mesh_path},
          {"scribbles", scribble_path},
          {"method", a.basic ? "basic" : "full"},
          {"weights", a.weights},
          {"vertices", input.num_vertices()},
          {"faces", input.num_faces()},
          {"triangles", input.num_triangles()},
          {"strokes", scribbles.strokes.size()},
          {"feature_lines", scribbles.feature_lines.size()},
          {"constrained_vertices", constraints.vertices.size()},
          {"labels", constraints.num_labels()},
          {"label_colors", constraints.label_colors},
          {"uncolored_vertices", result.uncolored_vertices},
          {"crisp", a.crisp},
          {"output_vertices", a.crisp ? crisp.mesh.num_vertices() : input.num_vertices()},
          {"output_faces", a.crisp ? crisp.mesh.num_faces() : input.num_faces()},
          {"cut_triangles", crisp.cut_triangles},
          {"preprocess_seconds", preprocess_seconds},
          {"preprocess_cached", outcome.hit},
          {"solve_seconds", result.solve_seconds},
          {"timings",
           {{"curvature", t.curvature},
            {"descriptors", t.descriptors},
            {"distances", t.distances},
            {"valleys", t.valleys},
            {"field", t.field},
            {"weights", t.weights},
            {"factorization", t.factor}}}};
      if (proxied) {
        const ProxyTimings& pt = proxied->timings();
        const BandStats& b = proxied->band_stats();
        r["proxy"] = {{"faces", proxied->proxy().mesh.num_faces()},
                      {"vertices", proxied->proxy().mesh.num_vertices()},
                      {"restored_components", proxied->proxy().restored_components},
                      {"band", !a.no_band},
                      {"band_vertices", b.band_vertices},
                      {"band_context_triangles", b.context_triangles},
                      {"band_rings", b.rings},
                      {"seconds",
                       {{"simplify", pt.simplify},
                        {"preprocess", pt.preprocess},
                        {"transfer_map", pt.transfer_map},
                        {"constraints", pt.constraints},
                        {"proxy_solve", pt.proxy_solve},
                        {"transfer", pt.transfer},
                        {"band_preprocess", pt.band_preprocess},
                        {"band_solve", pt.band_solve}}}};
      } else {
        r["proxy"] = nullptr;
      }
      atomic_write(a.report, [&](std::ostream& os) { os << r.dump(2) << "\n"; });
      written.push_back(a.report);
    }
  } catch (...) {
    std::error_code ec;
    for (const auto& w : written) fs::remove(w, ec);
    throw;
  }
  return kOk;
}

Register reg{{"colorize",
              "Propagate scribble colors over a mesh (paper Sections 3 and 4) and write the colored mesh and labels",
              [](CLI::App& sub) -> std::function<int()> {
                auto a = std::make_shared<ColorizeArgs>();
                sub.add_option("mesh", a->mesh,
                               "Input mesh: .obj .ply .off .stl .gltf .glb (default: the demo mesh, with --scribbles "
                               "defaulting to the demo scribbles)");
                sub.add_option("-s,--scribbles", a->scribbles,
                               "Scribble file (JSON, format polychrome-scribbles version 1; see README)");
                sub.add_option("-o,--output", a->out,
                               "Output mesh with vertex colors: .ply (binary), .obj (v x y z r g b), .off (COFF), "
                               ".glb/.gltf (COLOR_0), or .3mf (multi-material print: per-triangle extruder for "
                               "PrusaSlicer / Bambu Studio / OrcaSlicer, Materials-extension colors; at most 16 labels). "
                               "Vertex and face order are those of the input")
                    ->required();
                sub.add_flag("--crisp", a->crisp,
                             "Cut the triangles along the region borders (where the two leading labels' "
                             "propagated values are equal) so that every output face lies in one region. The "
                             "input's vertices come first, new vertices after them; faces are triangles, grouped "
                             "by region. Face colors: PLY face red/green/blue, OBJ usemtl + .mtl beside it, glTF "
                             "one primitive + material per region, 3MF per-triangle extruder");
                sub.add_option("--scale-to", a->scale_to,
                               "3MF: scale so that the longest side of the bounding box is this many millimetres "
                               "(default: coordinates are millimetres)")
                    ->check(CLI::PositiveNumber);
                sub.add_option("--face-labels", a->face_labels,
                               "Write one label per input face (with --crisp: per output face), one per line (PSB "
                               ".seg format); labels are the distinct stroke colors in order of first appearance, -1 "
                               "where no scribble reaches");
                sub.add_option("--vertex-labels", a->vertex_labels,
                               "Write one label per vertex (with --crisp: per output vertex), one per line");
                sub.add_option("--face-sources", a->face_sources,
                               "Write for every output face the input face it lies in, one per line (with --crisp; "
                               "without it, 0..F-1)");
                sub.add_flag("--basic", a->basic,
                             "Section 3 only (no valleys / feature-line field); the default is the full method");
                sub.add_option("--weights", a->weights,
                               "How similarities become weights: 'global' (default, measured best) or 'literal' "
                               "(Eq. 4 as printed)")
                    ->check(CLI::IsMember({"global", "literal"}));
                sub.add_option("--cut-off-regions", a->cut_off,
                               "Full method, where the penalized weights would cut a region off from the rest of "
                               "its mesh component: 'floor' (default, measured best: every weight at least 1e-6 x "
                               "the largest beside it) or 'unpenalized' (the region's edges to the outside take "
                               "their weight without the valley penalty)")
                    ->check(CLI::IsMember({"floor", "unpenalized"}));
                sub.add_flag("--no-refinement", a->no_refinement,
                             "Face labels as propagated, without snapping them to the best nearby border inside "
                             "the fuzzy band (\"fuzzy, then cut\"; on by default)");
                sub.add_option("--shape-diameter", a->shape_diameter,
                               "Strength of the shape-diameter term (Shapira et al. 2008): edges across a fast "
                               "relative change of the local diameter (limb/torso joints) conduct less color; "
                               "0.25 (default) measured best with the minima rule on both PSB sets; 0 turns it off "
                               "(README, \"Quality, measured\")")
                    ->check(CLI::NonNegativeNumber);
                sub.add_option("--shape-diameter-threshold", a->shape_diameter_threshold,
                               "Shape-diameter term: differences below this many times the mean difference over "
                               "the edges keep their full weight")
                    ->check(CLI::NonNegativeNumber);
                sub.add_option("--shape-diameter-samples", a->shape_diameter_samples,
                               "Shape-diameter term: at most this many vertices cast rays, the others are "
                               "interpolated")
                    ->check(CLI::PositiveNumber);
                sub.add_option("--minima-rule", a->minima_rule,
                               "Strength of the minima-rule term (Hoffman & Richards): edges at negative minima of "
                               "the smaller principal curvature conduct less color; 2 (default, with --minima-across 1) measured "
                               "best (README, \"Quality, measured\"); 0 turns it off")
                    ->check(CLI::NonNegativeNumber);
                sub.add_option("--minima-across", a->minima_across,
                               "Minima rule: how much of its weakening depends on the edge's direction, 0-1: 1 "
                               "weakens only edges across the line of minima (along k_min's direction), so color "
                               "runs along a groove (the default); 0 weakens every edge at a minimum alike (session 6's)")
                    ->check(CLI::Range(0.0, 1.0));
                sub.add_option("--cut-minima", a->cut_minima,
                               "Strength of the minima rule in the border cut's costs (\"fuzzy, then cut\"): cuts "
                               "at negative minima of the smaller principal curvature are cheaper; 0 (default) off")
                    ->check(CLI::NonNegativeNumber);
                sub.add_option("--cut-shape-diameter", a->cut_shape_diameter,
                               "Strength of the shape-diameter term in the border cut's costs: cuts across fast "
                               "changes of the local diameter are cheaper; 0 (default) off")
                    ->check(CLI::NonNegativeNumber);
                sub.add_option("--concavity", a->concavity,
                               "Strength of Lai et al.'s concavity-aware dihedral factor in the weights: edges on "
                               "concave creases conduct less color than convex ones of the same angle; 0 (default) off "
                               "(README, \"Quality, measured\")")
                    ->check(CLI::NonNegativeNumber);
                sub.add_option("--concavity-convex-eta", a->concavity_convex_eta,
                               "Concavity factor: the weight of convex edges' dihedral angle (Lai et al.: 0.2, the "
                               "default; concave edges count 1)")
                    ->check(CLI::NonNegativeNumber);
                sub.add_flag("--valley-gates", a->valley_gates,
                             "Full method: valleys keep their penalty only where a first solve puts a border near "
                             "them (off by default; README, \"Quality, measured\")");
                sub.add_option("--bottleneck-band", a->bottleneck_band,
                               "Vertices whose two leading propagated values differ by less than T take the label "
                               "of the maximum spanning forest of the weights (the bottleneck path to a sure vertex) "
                               "instead of the larger value; 0 (default): off (README, \"Quality, measured\")")
                    ->check(CLI::Range(0.0, 1.0));
                sub.add_flag("--bottleneck-without-cotan", a->bottleneck_without_cotan,
                             "With --bottleneck-band: flood by the weights without their cotangent factor");
                sub.add_flag("--bottleneck-leading-two", a->bottleneck_leading_two,
                             "With --bottleneck-band: a vertex takes only one of its two leading labels");
                sub.add_option("--bottleneck-min-region", a->bottleneck_min_region,
                               "With --bottleneck-band: a connected region the flood relabels keeps its flood "
                               "label only if it holds at least this share of the mesh's area (default 0: always)")
                    ->check(CLI::Range(0.0, 1.0));
                sub.add_option("--distance-compensation", a->distance_compensation,
                               "Multiply each label's propagated value by exp(G d / sqrt(area)), d the geodesic "
                               "distance from its strokes, before reading labels and colors (default 0: off)")
                    ->check(CLI::NonNegativeNumber);
                sub.add_option("--border-choice", a->border_choice,
                               "Also read the propagated values with these distance compensation strengths "
                               "(comma-separated) and keep the reading whose region borders cost least in the "
                               "border cut's crease metric (default: none, off; README, \"Choosing among variants "
                               "per mesh\")")
                    ->delimiter(',')
                    ->check(CLI::NonNegativeNumber);
                sub.add_option("--prior", a->prior,
                               "The random walker with prior models (Grady 2005): each vertex also pulled, with this "
                               "strength times the mean vertex degree, towards the labels whose strokes' shape "
                               "diameter and curvature it shares; 0.003 measured best (default 0: off; README, \"Quality, measured\")")
                    ->check(CLI::NonNegativeNumber);
                sub.add_option("--prior-reach", a->prior_reach,
                               "The prior with its strength set by its reach instead: screening length R x sqrt(#V) "
                               "edges, about that fraction of the mesh's extent (default 0: --prior's strength)")
                    ->check(CLI::NonNegativeNumber);
                sub.add_option("--prior-gate", a->prior_gate,
                               "With --prior: each vertex's pull times min(1, 2 (1 - its leading harmonic value))^E "
                               "(default 1; 0: every vertex pulled alike)")
                    ->check(CLI::NonNegativeNumber);
                sub.add_option("--prior-leading", a->prior_leading,
                               "With --prior: each vertex pulled only towards its N leading harmonic labels "
                               "(default 3; 0: towards every label)")
                    ->check(CLI::NonNegativeNumber);
                sub.add_option("--prior-bandwidth", a->prior_bandwidth,
                               "With --prior: the labels' kernel width, in standard deviations of each feature "
                               "(default 0.25)")
                    ->check(CLI::PositiveNumber);
                sub.add_option("--prior-sdf", a->prior_sdf,
                               "With --prior: the weight of log shape diameter among the features (default 1)")
                    ->check(CLI::NonNegativeNumber);
                sub.add_option("--prior-curvature", a->prior_curvature,
                               "With --prior: the weight of mean curvature x shape diameter among the features "
                               "(default 1)")
                    ->check(CLI::NonNegativeNumber);
                sub.add_option("--prior-confident", a->prior_confident,
                               "With --prior: vertices whose leading harmonic value is at least this are samples of "
                               "their label's model too (default 0.9; 0: the strokes only)")
                    ->check(CLI::Range(0.0, 1.0));
                sub.add_flag("--prior-normalize", a->prior_normalize,
                             "With --prior: each vertex's likelihoods divided by their largest");
                a->cut.add_to(sub);
                sub.add_option("--proxy", a->proxy,
                               "The multiresolution path (README, \"The proxy path\"): 'auto' (default) takes it when "
                               "the full-resolution preprocessing would not fit in the available memory; 'off' never "
                               "(such a mesh is refused); a face count (or a fraction below 1 of the input's faces) takes it with a "
                               "proxy of that many faces "
                               "(simplified with meshoptimizer; preprocessing and propagation run on the proxy, the "
                               "result is transferred to every input vertex, then a band around the region borders is "
                               "re-solved at full resolution). Outputs keep the input's vertices and faces")
                    ->check(CLI::IsMember({"auto", "off"}) | CLI::Range(1e-6, 2e9));
                sub.add_flag("--no-band", a->no_band,
                             "With the proxy path: skip the full-resolution band solve (the proxy result, transferred)");
                sub.add_option("--band-margin", a->band_margin,
                               "With the proxy path: the band also covers vertices whose two leading probabilities "
                               "are within this of each other (default 0: the label borders only)")
                    ->check(CLI::Range(0.0, 1.0));
                sub.add_flag("--no-cache", a->no_cache,
                             "Neither read nor write the preprocessing cache (see `polychrome preprocess`)");
                sub.add_option("--cache-dir", a->cache_dir, "Preprocessing cache folder (default: see preprocess --help)");
                sub.add_option("--report", a->report,
                               "Write a JSON report: vertices, faces, constrained_vertices, labels, "
                               "preprocess_seconds, solve_seconds, per-stage timings");
                sub.footer(
                    "Exit status: 0 success, 1 bad input (one line on stderr names the file and the problem; no "
                    "output file is left behind), 2 bad usage, 3 internal error (a bug: please report it).");
                return [a]() {
                  const std::string ext = lower_extension(a->out);
                  if (ext != ".ply" && ext != ".obj" && ext != ".off" && ext != ".glb" && ext != ".gltf" && ext != ".3mf")
                    throw UsageError("--output " + a->out + ": unknown extension (use .ply .obj .off .glb .gltf .3mf)");
                  if (a->scale_to > 0 && ext != ".3mf") throw UsageError("--scale-to applies to .3mf output only");
                  if (!a->mesh.empty() && a->scribbles.empty())
                    throw UsageError("--scribbles is required when a mesh is given");
                  return run_colorize(*a);
                };
              },
              10}};

}  // namespace
}  // namespace polychrome::cli
