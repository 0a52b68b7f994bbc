#include "polychrome/propagation/preprocess_cache.h"

#include <cstring>
#include <sstream>

#include "polychrome/cache.h"
#include "polychrome/error.h"

namespace polychrome {

namespace {
uint64_t mix_d(uint64_t h, double d) {
  uint64_t b;
  static_assert(sizeof b == sizeof d);
  std::memcpy(&b, &d, sizeof b);
  return hash_combine(h, b);
}
constexpr uint64_t kPipelineVersion = 1;  // bump when a stage's results change for the same options
}  // namespace

uint64_t preprocess_key(const Mesh& mesh, const ColorizerOptions& o) {
  uint64_t h = hash_combine(mesh_content_hash(mesh), kPipelineVersion);
  // Descriptors (Sec. 3.1).
  h = mix_d(h, o.spin.bin_width_scale);
  h = mix_d(h, o.spin.support_angle_deg);
  h = hash_combine(h, o.spin.bilinear);
  h = hash_combine(h, static_cast<uint64_t>(o.spin.search));
  // Valleys, field and penalties (Sec. 4).
  const ValleyOptions& v = o.valleys;
  h = mix_d(h, v.threshold);
  h = hash_combine(h, v.extremum_test);
  h = hash_combine(h, v.reject_unorientable);
  h = mix_d(h, v.min_component_strength);
  h = mix_d(h, v.smoothing);
  h = mix_d(h, v.smoothing_diagonal);
  h = hash_combine(h, v.smooth_positions);
  h = hash_combine(h, v.smooth_normals);
  h = hash_combine(h, v.smooth_curvature);
  h = hash_combine(h, v.smooth_derivatives);
  h = hash_combine(h, o.field.clamp_negative_cotan);
  h = mix_d(h, o.field.max_abs_cot);
  h = mix_d(h, o.field.min_norm);
  h = mix_d(h, o.penalty_strength);
  h = hash_combine(h, o.scale_from_unpenalized);
  return h;
}

Colorizer open_colorizer(const Mesh& mesh, const ColorizerOptions& options, const CacheOptions& cache,
                         CacheOutcome* outcome) {
  CacheOutcome local;
  CacheOutcome& out = outcome ? *outcome : local;
  if (!cache.enabled) return Colorizer(mesh, options);
  const std::string dir = cache.dir.empty() ? default_cache_dir() : cache.dir;
  const uint64_t key = preprocess_key(mesh, options);
  out.path = cache_entry_path(dir, key);
  if (auto blob = cache_load(out.path, key, &out.note)) {
    try {
      std::istringstream in(*blob);
      Colorizer c = Colorizer::load_preprocessed(mesh, in, options);
      out.hit = true;
      return c;
    } catch (const std::exception& e) {
      out.note = std::string("unusable entry: ") + e.what();  // rebuilt below
    }
  }
  Colorizer c(mesh, options);
  try {
    std::ostringstream os;
    c.save_preprocessed(os);
    cache_store(out.path, key, os.str());
    out.stored = true;
  } catch (const std::exception& e) {
    out.note = e.what();
  }
  return c;
}

}  // namespace polychrome
