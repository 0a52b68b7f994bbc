// polychrome — the session's option hash and checks (colorizer_options.h).
#include "polychrome/propagation/colorizer_options.h"

#include <cmath>
#include <cstring>
#include <string>

#include "polychrome/cache.h"
#include "polychrome/error.h"

namespace polychrome {

namespace {

// A field added to one of the hashed structs must be hashed below (or documented as not
// shaping the preprocessed state) and covered by tests/propagation/colorizer_options_test.cpp.
#if defined(__x86_64__) && defined(__GLIBCXX__)
static_assert(sizeof(SpinOptions) == 24, "SpinOptions changed: update preprocess_options_hash and its test");
static_assert(sizeof(ValleyOptions) == 64, "ValleyOptions changed: update preprocess_options_hash and its test");
static_assert(sizeof(FieldOptions) == 24, "FieldOptions changed: update preprocess_options_hash and its test");
static_assert(sizeof(ShapeDiameterOptions) == 64, "ShapeDiameterOptions changed: update shape_diameter_cast_hash and its test");
#endif

struct Hasher {
  uint64_t h = 0x70c4c0de;
  void add(uint64_t v) { h = hash_combine(h, v); }
  void add(bool b) { add(uint64_t{b}); }
  void add(double d) {
    uint64_t b;
    static_assert(sizeof b == sizeof d);
    std::memcpy(&b, &d, sizeof b);
    add(b);
  }
};

}  // namespace

uint64_t preprocess_options_hash(const ColorizerOptions& o) {
  Hasher h;
  // Descriptors (Sec. 3.1).
  h.add(o.spin.bin_width_scale);
  h.add(o.spin.support_angle_deg);
  h.add(o.spin.bilinear);
  h.add(static_cast<uint64_t>(o.spin.search));
  // Valleys (Sec. 4.2).
  const ValleyOptions& v = o.valleys;
  h.add(v.threshold);
  h.add(v.threshold_sigma);
  h.add(v.extremum_test);
  h.add(v.reject_unorientable);
  h.add(v.min_component_strength);
  h.add(v.smoothing);
  h.add(v.smoothing_diagonal);
  h.add(static_cast<uint64_t>(v.max_smoothing_passes));
  h.add(static_cast<uint64_t>(v.passes_after_grid));
  h.add(v.smooth_positions);
  h.add(v.smooth_normals);
  h.add(v.smooth_curvature);
  h.add(v.smooth_derivatives);
  // The feature-line field and so the penalties P (Sec. 4.2-4.3).
  h.add(o.field.clamp_negative_cotan);
  h.add(o.field.max_abs_cot);
  h.add(o.field.min_norm);
  return h.h;
}

uint64_t shape_diameter_cast_hash(const ShapeDiameterOptions& o) {
  Hasher h;
  h.add(uint64_t{0x5df});
  h.add(static_cast<uint64_t>(o.rays));
  h.add(o.cone_angle_deg);
  h.add(static_cast<uint64_t>(o.max_samples));
  h.add(static_cast<uint64_t>(o.smoothing_passes));
  return h.h;
}

void check_options(const ColorizerOptions& o) {
  auto bad = [](const std::string& field, const std::string& problem) {
    throw InputError("propagation/colorizer", "options." + field, problem);
  };
  if (!(o.penalty_strength >= 0 && o.penalty_strength <= 1)) bad("penalty_strength", "must be in [0, 1]");
  if (!(o.weights.global_scale > 0 && std::isfinite(o.weights.global_scale)))
    bad("weights.global_scale", "must be positive and finite");
  if (!(o.weights.min_weight >= 0 && o.weights.min_weight < 1)) bad("weights.min_weight", "must be in [0, 1)");
  if (!(o.weights.island_cutoff > 0 && o.weights.island_cutoff < 1)) bad("weights.island_cutoff", "must be in (0, 1)");
  if (!(o.weights.sigma_floor >= 0 && std::isfinite(o.weights.sigma_floor)))
    bad("weights.sigma_floor", "must be >= 0 and finite");
  if (!(o.spin.bin_width_scale > 0 && std::isfinite(o.spin.bin_width_scale))) bad("spin.bin_width_scale", "must be positive and finite");
  if (!(o.spin.support_angle_deg > 0 && o.spin.support_angle_deg <= 180)) bad("spin.support_angle_deg", "must be in (0, 180]");
  if (o.solver.max_incremental_rows < 0) bad("solver.max_incremental_rows", "must be >= 0");
  if (o.lean_above_vertices < 0) bad("lean_above_vertices", "must be >= 0");
  if (o.geometric_ordering_vertices < 0) bad("geometric_ordering_vertices", "must be >= 0");
  if (!(o.penalty_power > 0 && std::isfinite(o.penalty_power))) bad("penalty_power", "must be positive and finite");
  if (!(o.weights.global_power > 0 && std::isfinite(o.weights.global_power)))
    bad("weights.global_power", "must be positive and finite");
  const RefinementOptions& r = o.refinement;
  if (!(r.minima >= 0 && std::isfinite(r.minima))) bad("refinement.minima", "must be >= 0 and finite");
  if (!(o.bottleneck.band >= 0 && o.bottleneck.band <= 1)) bad("bottleneck.band", "must be in [0, 1]");
  if (!(o.distance_compensation.strength >= 0 && std::isfinite(o.distance_compensation.strength)))
    bad("distance_compensation.strength", "must be >= 0 and finite");
  for (double g : o.border_choice.compensation)
    if (!(g >= 0 && std::isfinite(g))) bad("border_choice.compensation", "must be >= 0 and finite");
  if (!(o.border_choice.crease.strength >= 0 && std::isfinite(o.border_choice.crease.strength)))
    bad("border_choice.crease.strength", "must be >= 0 and finite");
  const PriorOptions& pr = o.prior;
  if (!(pr.strength >= 0 && std::isfinite(pr.strength))) bad("prior.strength", "must be >= 0 and finite");
  if (!(pr.gate >= 0 && std::isfinite(pr.gate))) bad("prior.gate", "must be >= 0 and finite");
  if (pr.leading < 0) bad("prior.leading", "must be >= 0");
  if (!(pr.reach >= 0 && std::isfinite(pr.reach))) bad("prior.reach", "must be >= 0 and finite");
  if (!(pr.bandwidth > 0 && std::isfinite(pr.bandwidth))) bad("prior.bandwidth", "must be positive and finite");
  if (!(pr.sdf_weight >= 0 && std::isfinite(pr.sdf_weight))) bad("prior.sdf_weight", "must be >= 0 and finite");
  if (!(pr.curvature_weight >= 0 && std::isfinite(pr.curvature_weight)))
    bad("prior.curvature_weight", "must be >= 0 and finite");
  if (!(pr.confident >= 0 && std::isfinite(pr.confident))) bad("prior.confident", "must be >= 0 and finite");
  if (!(r.shape_diameter >= 0 && std::isfinite(r.shape_diameter))) bad("refinement.shape_diameter", "must be >= 0 and finite");
  const ValleyGateOptions& g = o.valley_gates;
  if (!(g.radius > 0 && std::isfinite(g.radius))) bad("valley_gates.radius", "must be positive and finite");
  if (!(g.min_foreign >= 0 && g.min_foreign <= 1)) bad("valley_gates.min_foreign", "must be in [0, 1]");
  if (!(g.relaxed >= 0 && g.relaxed <= 1)) bad("valley_gates.relaxed", "must be in [0, 1]");
}

}  // namespace polychrome
