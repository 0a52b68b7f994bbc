// One option hash for both cache keys: the preprocessing cache's entry key (preprocess_key) and
// the saved state's own check (Colorizer::load_preprocessed) change with every option that
// shapes the preprocessed state, and stay put for the options a loaded state applies again.
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "polychrome/error.h"
#include "polychrome/propagation/colorizer.h"
#include "polychrome/propagation/preprocess_cache.h"
#include "test_support.h"

using namespace polychrome;

namespace {

struct Change {
  const char* field;
  std::function<void(ColorizerOptions&)> apply;
};

// Every field of SpinOptions, ValleyOptions and FieldOptions (colorizer_options.cpp asserts
// their sizes, so a new field fails the build until it is hashed and listed here).
const std::vector<Change> kKeyed = {
    {"spin.bin_width_scale", [](ColorizerOptions& o) { o.spin.bin_width_scale = 1.5; }},
    {"spin.support_angle_deg", [](ColorizerOptions& o) { o.spin.support_angle_deg = 60; }},
    {"spin.bilinear", [](ColorizerOptions& o) { o.spin.bilinear = !o.spin.bilinear; }},
    {"spin.search", [](ColorizerOptions& o) { o.spin.search = NeighbourSearch::KdTree; }},
    {"valleys.threshold", [](ColorizerOptions& o) { o.valleys.threshold = 0.1; }},
    {"valleys.threshold_sigma", [](ColorizerOptions& o) { o.valleys.threshold_sigma = 0.25; }},
    {"valleys.extremum_test", [](ColorizerOptions& o) { o.valleys.extremum_test = !o.valleys.extremum_test; }},
    {"valleys.reject_unorientable", [](ColorizerOptions& o) { o.valleys.reject_unorientable = !o.valleys.reject_unorientable; }},
    {"valleys.min_component_strength", [](ColorizerOptions& o) { o.valleys.min_component_strength = 0.5; }},
    {"valleys.smoothing", [](ColorizerOptions& o) { o.valleys.smoothing = 2; }},
    {"valleys.smoothing_diagonal", [](ColorizerOptions& o) { o.valleys.smoothing_diagonal = 0.01; }},
    {"valleys.max_smoothing_passes", [](ColorizerOptions& o) { o.valleys.max_smoothing_passes = 8; }},
    {"valleys.passes_after_grid", [](ColorizerOptions& o) { o.valleys.passes_after_grid = 2; }},
    {"valleys.smooth_positions", [](ColorizerOptions& o) { o.valleys.smooth_positions = !o.valleys.smooth_positions; }},
    {"valleys.smooth_normals", [](ColorizerOptions& o) { o.valleys.smooth_normals = !o.valleys.smooth_normals; }},
    {"valleys.smooth_curvature", [](ColorizerOptions& o) { o.valleys.smooth_curvature = !o.valleys.smooth_curvature; }},
    {"valleys.smooth_derivatives", [](ColorizerOptions& o) { o.valleys.smooth_derivatives = !o.valleys.smooth_derivatives; }},
    {"field.clamp_negative_cotan", [](ColorizerOptions& o) { o.field.clamp_negative_cotan = !o.field.clamp_negative_cotan; }},
    {"field.max_abs_cot", [](ColorizerOptions& o) { o.field.max_abs_cot = 1e3; }},
    {"field.min_norm", [](ColorizerOptions& o) { o.field.min_norm = 0.1; }},
};

// Applied again by a loaded state: one cache entry serves them all.
const std::vector<Change> kApplied = {
    {"method", [](ColorizerOptions& o) { o.method = Method::Basic; }},
    {"weights.min_weight", [](ColorizerOptions& o) { o.weights.min_weight = 1e-6; }},
    {"weights.global_scale", [](ColorizerOptions& o) { o.weights.global_scale = 2; }},
    {"weights.global_power", [](ColorizerOptions& o) { o.weights.global_power = 2; }},
    {"weights.geometric", [](ColorizerOptions& o) { o.weights.geometric = GeometricWeight::None; }},
    {"weights.cut_off_regions", [](ColorizerOptions& o) { o.weights.cut_off_regions = CutOffRegions::UnpenalizedFallback; }},
    {"weights.island_cutoff", [](ColorizerOptions& o) { o.weights.island_cutoff = 0.1; }},
    {"scale_from_unpenalized", [](ColorizerOptions& o) { o.scale_from_unpenalized = true; }},
    {"penalty_strength", [](ColorizerOptions& o) { o.penalty_strength = 0.5; }},
    {"penalty_power", [](ColorizerOptions& o) { o.penalty_power = 0.5; }},
    {"solver.max_incremental_rows", [](ColorizerOptions& o) { o.solver.max_incremental_rows = 10; }},
    {"solver.approximate_large_updates", [](ColorizerOptions& o) { o.solver.approximate_large_updates = true; }},
    {"prefactor", [](ColorizerOptions& o) { o.prefactor = false; }},
    {"valley_gates.enabled", [](ColorizerOptions& o) { o.valley_gates.enabled = !o.valley_gates.enabled; }},
    {"valley_gates.radius", [](ColorizerOptions& o) { o.valley_gates.radius = 0.3; }},
    {"shape_diameter.strength", [](ColorizerOptions& o) { o.shape_diameter.strength = 0.5; }},
    {"shape_diameter.threshold", [](ColorizerOptions& o) { o.shape_diameter.threshold = 0.5; }},
    // The shape diameter's cast: a loaded state casts again when these differ from its saved values'.
    {"shape_diameter.rays", [](ColorizerOptions& o) { o.shape_diameter.rays = 5; }},
    {"shape_diameter.cone_angle_deg", [](ColorizerOptions& o) { o.shape_diameter.cone_angle_deg = 30; }},
    {"shape_diameter.max_samples", [](ColorizerOptions& o) { o.shape_diameter.max_samples = 100; }},
    {"shape_diameter.smoothing_passes", [](ColorizerOptions& o) { o.shape_diameter.smoothing_passes = 2; }},
    {"minima.strength", [](ColorizerOptions& o) { o.minima.strength = 0.5; }},
    {"minima.across", [](ColorizerOptions& o) { o.minima.across = 0; }},
    {"refinement.minima", [](ColorizerOptions& o) { o.refinement.minima = 2; }},
    {"refinement.shape_diameter", [](ColorizerOptions& o) { o.refinement.shape_diameter = 1; }},
};

}  // namespace

TEST(ColorizerOptions, EveryOptionThatShapesThePreprocessedStateChangesBothKeys) {
  const Mesh m = test::icosphere(2);
  const ColorizerOptions base;
  const uint64_t key = preprocess_key(m, base);
  std::ostringstream saved;
  Colorizer(m, base).save_preprocessed(saved);
  for (const Change& c : kKeyed) {
    SCOPED_TRACE(c.field);
    ColorizerOptions o = base;
    c.apply(o);
    EXPECT_NE(preprocess_options_hash(o), preprocess_options_hash(base));
    EXPECT_NE(preprocess_key(m, o), key);
    // The saved state refuses to load under options it was not computed with.
    std::istringstream in(saved.str());
    EXPECT_THROW(Colorizer::load_preprocessed(m, in, o), InputError);
  }
}

TEST(ColorizerOptions, OptionsALoadedStateAppliesAgainKeepTheKeyAndLoadLikeAFreshRun) {
  const Mesh m = test::icosphere(2);
  const ColorizerOptions base;
  std::ostringstream saved;
  Colorizer(m, base).save_preprocessed(saved);
  Scribbles s;
  for (auto [color, v] : {std::pair{"#ff0000", 0}, std::pair{"#00ff00", 100}}) {
    Stroke st;
    st.color = color;
    ScribblePoint p;
    p.vertex = v;
    st.points.push_back(p);
    s.strokes.push_back(st);
  }
  s.strokes[0].rgb = Vec3(1, 0, 0), s.strokes[1].rgb = Vec3(0, 1, 0);
  for (const Change& c : kApplied) {
    SCOPED_TRACE(c.field);
    ColorizerOptions o = base;
    c.apply(o);
    EXPECT_EQ(preprocess_key(m, o), preprocess_key(m, base));
    std::istringstream in(saved.str());
    Colorizer loaded = Colorizer::load_preprocessed(m, in, o);
    Colorizer fresh(m, o);
    EXPECT_EQ(loaded.colorize(s).vertex_labels, fresh.colorize(s).vertex_labels);
  }
}

TEST(ColorizerOptions, TheShapeDiametersCastHashCoversWhatShapesItsValues) {
  // Every field of ShapeDiameterOptions (colorizer_options.cpp asserts its size): those that shape
  // the per-vertex values change the hash a saved state's values are kept under, the others not.
  const ShapeDiameterOptions base;
  const uint64_t h = shape_diameter_cast_hash(base);
  const std::vector<std::pair<const char*, std::function<void(ShapeDiameterOptions&)>>> cast = {
      {"rays", [](ShapeDiameterOptions& o) { o.rays = 5; }},
      {"cone_angle_deg", [](ShapeDiameterOptions& o) { o.cone_angle_deg = 30; }},
      {"max_samples", [](ShapeDiameterOptions& o) { o.max_samples = 100; }},
      {"smoothing_passes", [](ShapeDiameterOptions& o) { o.smoothing_passes = 2; }}};
  const std::vector<std::pair<const char*, std::function<void(ShapeDiameterOptions&)>>> factors = {
      {"strength", [](ShapeDiameterOptions& o) { o.strength = 1; }},
      {"threshold", [](ShapeDiameterOptions& o) { o.threshold = 0.5; }},
      {"given_mean", [](ShapeDiameterOptions& o) { o.given_mean = 0.3; }},
      {"given", [](ShapeDiameterOptions& o) { o.given = std::make_shared<std::vector<double>>(3, 1.0); }}};
  for (const auto& [field, apply] : cast) {
    ShapeDiameterOptions o = base;
    apply(o);
    EXPECT_NE(shape_diameter_cast_hash(o), h) << field;
  }
  for (const auto& [field, apply] : factors) {
    ShapeDiameterOptions o = base;
    apply(o);
    EXPECT_EQ(shape_diameter_cast_hash(o), h) << field;
  }
}

TEST(ColorizerOptions, TheKeyFollowsTheMesh) {
  Mesh a = test::icosphere(2), b = a;
  b.positions[7].x() += 1e-9;
  EXPECT_NE(preprocess_key(a, {}), preprocess_key(b, {}));
}

TEST(ColorizerOptions, EachDefaultLivesInItsStagesStruct) {
  // The session adds no defaults of its own: a ColorizerOptions built from default-constructed
  // stage structs is the default ColorizerOptions (an override in colorizer_options.h fails here).
  const ColorizerOptions d;
  ColorizerOptions s;
  s.spin = SpinOptions{};
  s.valleys = ValleyOptions{};
  s.field = FieldOptions{};
  EXPECT_EQ(preprocess_options_hash(s), preprocess_options_hash(d));
  EXPECT_EQ(d.field.min_norm, FieldOptions{}.min_norm);
  EXPECT_EQ(d.valleys.threshold, ValleyOptions{}.threshold);
  EXPECT_EQ(d.weights.mode, WeightOptions{}.mode);
  EXPECT_EQ(d.weights.global_power, WeightOptions{}.global_power);
  EXPECT_EQ(d.solver.max_incremental_rows, PropagationOptions{}.max_incremental_rows);
}
