// polychrome server — the colorization session (see session.h).
#include "session.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <future>
#include <iostream>
#include <memory>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>
#include <tbb/task_arena.h>

#ifdef __linux__
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

#include "polychrome/cache.h"
#include "polychrome/error.h"
#include "polychrome/io/write_mesh.h"
#include "polychrome/multires/proxy_colorizer.h"
#include "polychrome/propagation/label_margin.h"
#include "polychrome/propagation/label_refinement.h"

namespace polychrome::server {

namespace fs = std::filesystem;
using json = nlohmann::json;
using clock_type = std::chrono::steady_clock;

namespace {

const char* method_name(Method m) { return m == Method::Basic ? "basic" : "full"; }

const char* state_name(SessionState s) {
  switch (s) {
    case SessionState::Preprocessing: return "preprocessing";
    case SessionState::Ready: return "ready";
    case SessionState::Error: return "error";
  }
  return "error";
}

/// What a vertex shows before any stroke: the file's own color, else #808080.
std::vector<Vec3> default_colors(const Mesh& mesh) {
  if (mesh.colors && static_cast<int>(mesh.colors->size()) == mesh.num_vertices()) return *mesh.colors;
  return std::vector<Vec3>(mesh.num_vertices(), Vec3::Constant(128.0 / 255.0));
}

bool same_point(const ScribblePoint& a, const ScribblePoint& b) {
  return a.kind == b.kind && a.face == b.face && a.bary == b.bary && a.vertex == b.vertex && a.position == b.position;
}

template <class Line>
bool same_points(const Line& a, const Line& b) {
  if (a.points.size() != b.points.size()) return false;
  for (size_t i = 0; i < a.points.size(); ++i)
    if (!same_point(a.points[i], b.points[i])) return false;
  return true;
}

bool same_stroke(const Stroke& a, const Stroke& b) { return a.color == b.color && same_points(a, b); }
bool same_line(const FeatureLine& a, const FeatureLine& b) { return same_points(a, b); }

/// One history state. Strokes are shared with the states around it (each change usually
/// adds or removes a few), so a long history costs little more than the strokes themselves.
struct HistoryState {
  std::vector<std::shared_ptr<const Stroke>> strokes;
  std::vector<std::shared_ptr<const FeatureLine>> feature_lines;

  Scribbles materialize() const {
    Scribbles s;
    s.strokes.reserve(strokes.size());
    for (const auto& x : strokes) s.strokes.push_back(*x);
    s.feature_lines.reserve(feature_lines.size());
    for (const auto& x : feature_lines) s.feature_lines.push_back(*x);
    return s;
  }

  /// `s` as a state, reusing `near`'s elements where they are equal (same order first, then any).
  static HistoryState share(const Scribbles& s, const HistoryState* near) {
    HistoryState h;
    auto pick = [](const auto& items, const auto& pool, auto same) {
      using Ptr = typename std::decay_t<decltype(pool)>::value_type;
      std::vector<Ptr> out;
      out.reserve(items.size());
      size_t hint = 0;
      for (const auto& item : items) {
        Ptr found;
        if (hint < pool.size() && same(*pool[hint], item)) found = pool[hint];
        for (size_t k = 0; !found && k < pool.size(); ++k)
          if (same(*pool[k], item)) found = pool[k];
        if (found) ++hint;
        out.push_back(found ? found : Ptr(std::make_shared<typename Ptr::element_type>(item)));
      }
      return out;
    };
    static const HistoryState empty;
    const HistoryState& pool = near ? *near : empty;
    h.strokes = pick(s.strokes, pool.strokes, same_stroke);
    h.feature_lines = pick(s.feature_lines, pool.feature_lines, same_line);
    return h;
  }
};

double seconds_since(clock_type::time_point t) {
  return std::chrono::duration<double>(clock_type::now() - t).count();
}

/// The calling thread at a low CPU priority (Linux: nice 10; the nice value is per thread there,
/// and threads it creates inherit it). Against a thread at nice 0 it gets about a tenth of a core;
/// nice 19 (a seventieth) starved the band on a loaded machine: 0.6% of a core beside 17 other
/// runnable processes, the full-resolution answer minutes late. Elsewhere nothing changes.
constexpr int kBandNice = 10;
void lower_this_threads_priority() {
#ifdef __linux__
  if (setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), kBandNice) != 0)
    std::cerr << "polychrome serve: could not lower the band's priority: " << std::strerror(errno) << "\n";
#endif
}

}  // namespace

/// An update slower than this is followed by Colorizer::rebase() in the session's idle thread
/// (40-60 ms updates at 400K faces stay as they are; the first solve, 0.16 s, triggers one).
constexpr double kRebaseAfterSeconds = 0.1;

struct Session::Impl {
  // Guards everything below except the progress fields.
  mutable std::mutex mutex;
  mutable std::condition_variable ready_cv;
  std::thread worker;
  // Idle-time refactorization after a slow update (Colorizer::rebase), so that the next stroke
  // is a small update again; it holds the lock while it runs (~0.45 s at 400K faces).
  std::thread rebaser;
  std::condition_variable rebase_cv;
  bool rebase_wanted = false, stopping = false;

  SessionState state = SessionState::Preprocessing;
  std::string error;
  std::unique_ptr<Colorizer> colorizer;
  Method method = Method::Full;
  // Through a proxy (SessionOptions::proxy_faces > 0; colorizer stays null): each solve() is the
  // proxy's, transferred (a preview); the idle thread re-solves the band at input resolution
  // outside the lock and publishes it as a new version unless the scribbles changed meanwhile.
  std::unique_ptr<ProxyColorizer> proxied;
  bool full_resolution = true;  // the colors shown are the full-resolution answer
  bool shown_band = false;      // ... and come from the band (full_probabilities holds its probabilities)
  bool refine_wanted = false;
  long solve_serial = 0;        // solve() calls: a band computed for an older one is dropped
  // Shared, not copied, by the readers that work outside the lock (ProbabilitiesAt).
  std::shared_ptr<const LabelProbabilities> full_probabilities;
  BandStats band_stats;
  double band_seconds = 0;
  mutable std::condition_variable full_cv;

  bool has_engine() const { return colorizer || proxied; }
  /// The Colorizer whose solves the strokes run (the proxy's through a proxy).
  Colorizer& engine() const { return colorizer ? *colorizer : proxied->proxy_colorizer(); }
  const Mesh& input_mesh() const { return proxied ? proxied->mesh() : colorizer->mesh(); }
  const Topology& input_topology() const { return proxied ? proxied->input_topology() : colorizer->topology(); }
  /// The probabilities (at input resolution) of the colors shown.
  const LabelProbabilities& probabilities() const {
    if (!proxied) return colorizer->last_probabilities();
    return shown_band ? *full_probabilities : proxied->probabilities();
  }

  /// The probabilities of the colors shown, taken under the lock to be read outside it (the
  /// margins, the face labels' cut): the band's are shared; the proxy's preview copies the proxy's
  /// (#Vp × K: 8 MB at a 400K-face proxy with 5 labels, where the input's #V × K are 130 MB at
  /// 6.4M faces) and get() transfers them; at full resolution the solve's are copied.
  struct ProbabilitiesAt {
    std::shared_ptr<const LabelProbabilities> input;
    LabelProbabilities proxy;
    Constraints constraints;  ///< the input's (through a proxy), the solve's at full resolution
    const ProxyColorizer* proxied = nullptr;
    /// At input resolution; call without the lock (the proxy's preview is transferred here).
    const LabelProbabilities& get() {
      if (!input) input = std::make_shared<const LabelProbabilities>(proxied->transferred(proxy, constraints));
      proxy = {};
      return *input;
    }
  };
  ProbabilitiesAt probabilities_at() const {
    ProbabilitiesAt at;
    if (!proxied) {
      at.input = std::make_shared<const LabelProbabilities>(colorizer->last_probabilities());
      at.constraints = constraints;
    } else if (shown_band) {
      at.input = full_probabilities;
      at.constraints = proxied->constraints();
    } else {
      at.proxy = proxied->proxy_colorizer().last_probabilities();
      at.constraints = proxied->constraints();
      at.proxied = proxied.get();
    }
    return at;
  }

  std::vector<HistoryState> history;  // history[cursor] is the current state
  Scribbles scribbles;                // history[cursor], materialized
  size_t cursor = 0;
  long version = 0;

  // The colors shown; `colored` tells whether they are the current scribbles' propagation.
  std::vector<Vec3> colors;
  // Leading label per vertex, -1 unreached; through a proxy the preview's are computed when first
  // asked for (from the input-resolution probabilities, themselves transferred then).
  mutable std::vector<std::int32_t> vertex_labels;
  mutable bool vertex_labels_pending = false;
  const std::vector<std::int32_t>& current_vertex_labels() const {
    if (vertex_labels_pending) {
      const LabelProbabilities& lp = probabilities();
      const int K = lp.num_labels, nv = static_cast<int>(lp.colored.size());
      vertex_labels.assign(nv, -1);
      for (int v = 0; v < nv; ++v) {
        if (!lp.colored[v]) continue;
        const double* p = &lp.p[size_t(v) * K];
        vertex_labels[v] = static_cast<std::int32_t>(std::max_element(p, p + K) - p);
      }
      vertex_labels_pending = false;
    }
    return vertex_labels;
  }
  std::vector<std::string> label_colors;    // label → "#rrggbb"
  std::string mesh_hash;
  bool colored = false;
  std::string solve_error;
  int constrained_vertices = 0, labels = 0, uncolored_vertices = 0;
  Constraints constraints;  // of the current full-resolution solve (the cut's stroke guard)
  double solve_seconds = 0;
  std::vector<int> feature_triangles;  // what the colorizer was last given
  // #F of the current solve (empty without strokes), as propagated. Through a proxy the preview's
  // are computed when first asked for (a pass over every face: 6.4M at scan size, per stroke).
  mutable std::vector<int> face_labels;
  mutable bool face_labels_pending = false;
  const std::vector<int>& propagated_face_labels() const {
    if (face_labels_pending) {
      face_labels = coloring_from_probabilities(input_mesh(), proxied->constraints(), probabilities(), true).face_labels;
      face_labels_pending = false;
    }
    return face_labels;
  }
  long solve_generation = 0;  // bumped whenever face_labels (and the probabilities) change
  // The face labels after label_refinement's cut, computed when first asked for (the API's face
  // labels, exports): the cut costs more than an incremental update, so strokes do not wait for
  // it, and it runs outside the lock (1.3 s at 400K faces before it was linear; 0.2 s now) on a
  // copy of its solve's probabilities. Kept for that solve only; a cut in progress is shared by
  // the requests for the same solve.
  RefinementOptions refinement;
  std::function<void(long)> before_cut;  // SessionOptions::before_face_label_cut
  std::function<void()> before_band;     // SessionOptions::before_band
  bool idle_band = true;                 // SessionOptions::idle_band
  using Labels = std::shared_ptr<const std::vector<int>>;
  Labels refined;
  long refined_generation = -1;
  std::shared_future<Labels> pending;
  long pending_generation = -1;

  /// The face labels the CLI would write for the current solve. Called with `lock` held and
  /// returns with it held, but the cut (when not already done for this solve) runs without it:
  /// the session may move on meanwhile, and then the result, which belongs to the solve current
  /// at the call, is returned but not kept. `probabilities`: that solve's, when the caller has
  /// copied them already (else they are copied here).
  Labels final_face_labels(std::unique_lock<std::mutex>& lock, ProbabilitiesAt* probabilities = nullptr) {
    if (!refinement.enabled || labels == 0) return std::make_shared<const std::vector<int>>(propagated_face_labels());
    const long generation = solve_generation;
    if (refined && refined_generation == generation) return refined;
    std::promise<Labels> promise;
    const bool mine = !(pending.valid() && pending_generation == generation);
    if (mine) pending = promise.get_future().share(), pending_generation = generation;
    std::shared_future<Labels> result = pending;
    ProbabilitiesAt own;
    std::vector<int> propagated;
    const bool propagate = face_labels_pending;  // the preview's, computed outside the lock too
    if (mine) {
      if (!probabilities) own = probabilities_at(), probabilities = &own;
      if (!propagate) propagated = face_labels;
    }
    // The input mesh and topology never change once preprocessed; the colorizer (or the proxied
    // one) lives as long as the session.
    const Mesh& input = input_mesh();
    const Topology& topology = input_topology();
    // The cut's part cues (RefinementOptions::minima, shape_diameter) of the full-resolution session; the
    // proxied one cuts without them (its input-resolution curvature is never computed).
    static const std::vector<double> none;
    const std::vector<double>& cut_factors = colorizer && !proxied ? colorizer->cut_factors() : none;
    const RefinementOptions options = refinement;
    const std::function<void(long)> hook = before_cut;
    const long at_version = version;
    // Which strokes are corrections (correction_strokes.h), as the CLI's colorize finds them:
    // leave-one-out updates of the colorizer's factorization, so under the lock. The proxied
    // session has none (its factorization is the proxy's): its cut keeps no correction's border.
    std::vector<char> corrections;
    std::exception_ptr corrections_error;
    if (mine && needs_corrections(options) && colorizer && !proxied) {
      try {
        corrections = colorizer->correction_strokes(probabilities->constraints, options.correction);
      } catch (...) {
        corrections_error = std::current_exception();
      }
    }
    lock.unlock();
    if (mine) {
      try {
        if (corrections_error) std::rethrow_exception(corrections_error);
        const LabelProbabilities& lp = probabilities->get();
        if (propagate) propagated = coloring_from_probabilities(input, probabilities->constraints, lp, true).face_labels;
        if (hook) hook(at_version);
        promise.set_value(std::make_shared<const std::vector<int>>(
            refine_face_labels(input, topology, lp, propagated, options, cut_factors, &probabilities->constraints,
                               corrections)));
      } catch (...) {
        promise.set_exception(std::current_exception());
      }
    }
    Labels out;
    std::exception_ptr error;
    try {
      out = result.get();
    } catch (...) {
      error = std::current_exception();
    }
    lock.lock();
    if (mine) {
      if (pending_generation == generation) pending = {}, pending_generation = -1;
      if (out && solve_generation == generation) refined = out, refined_generation = generation;
    }
    if (error) std::rethrow_exception(error);
    return out;
  }

  std::string save_error;
  bool saved = false;
  clock_type::time_point started = clock_type::now();
  double preprocess_seconds = 0;

  // Progress of the preprocessing (its own lock: the callback runs in the worker thread).
  mutable std::mutex progress_mutex;
  std::string stage = "waiting";
  double fraction = 0;

  const Scribbles& current() const { return scribbles; }

  /// The input's own colors, no labels: what the session shows without strokes (lock held).
  void show_no_strokes(const Mesh& mesh) {
    colors = default_colors(mesh);
    vertex_labels.assign(mesh.num_vertices(), -1);
    face_labels.clear();
    label_colors.clear();
    constrained_vertices = labels = 0;
    uncolored_vertices = mesh.num_vertices();
    solve_seconds = 0;
  }

  /// Propagates `s` (lock held, colorizer present). On success the colors and counts are
  /// replaced; when anything throws the colorizer gets its previous feature lines back and
  /// the session is unchanged.
  void solve(const Mesh& mesh, const Scribbles& s) {
    if (proxied) return solve_proxied(mesh, s);
    Colorizer& c = *colorizer;
    std::vector<int> ft = feature_line_triangles(c.mesh(), c.topology(), c.locator(), s);
    const std::vector<int> previous_ft = feature_triangles;
    const bool ft_changed = ft != feature_triangles;
    try {
      if (ft_changed) {
        c.set_feature_triangles(ft);
        feature_triangles = ft;
      }
      if (s.strokes.empty()) {
        show_no_strokes(mesh);
        ++solve_generation;
      } else {
        Constraints k = scribble_constraints(c.mesh(), c.topology(), c.locator(), s);
        Coloring out = c.solve(k);
        if (static_cast<int>(out.vertex_colors.size()) != mesh.num_vertices())
          throw SolverError("solve returned " + std::to_string(out.vertex_colors.size()) + " colors for " +
                            std::to_string(mesh.num_vertices()) + " vertices");
        colors = std::move(out.vertex_colors);
        vertex_labels.assign(out.vertex_labels.begin(), out.vertex_labels.end());
        vertex_labels.resize(mesh.num_vertices(), -1);
        face_labels = std::move(out.face_labels);
        ++solve_generation;
        label_colors = k.label_colors;
        constrained_vertices = static_cast<int>(k.vertices.size());
        labels = k.num_labels();
        uncolored_vertices = out.uncolored_vertices;
        solve_seconds = out.solve_seconds;
        constraints = std::move(k);
      }
      colored = true;
      solve_error.clear();
      // An update that has grown slow (its cost rises with the strokes changed since the last
      // factorization) asks for a refactorization at the current strokes in idle time.
      // An approximate first answer (a change too large for an update) asks for its exact result.
      if (!s.strokes.empty() && c.last_probabilities().incremental &&
          (solve_seconds >= kRebaseAfterSeconds || c.last_probabilities().approximate)) {
        rebase_wanted = true;
        rebase_cv.notify_all();
      }
    } catch (...) {
      if (ft_changed) {
        try {
          c.set_feature_triangles(previous_ft);
        } catch (...) {
        }
        feature_triangles = previous_ft;
      }
      throw;
    }
  }

  /// solve() through the proxy: the preview now, the band asked of the idle thread. When anything
  /// throws, the proxy gets the current scribbles' feature lines back and the session is unchanged.
  void solve_proxied(const Mesh& mesh, const Scribbles& s) {
    ProxyColorizer& pc = *proxied;
    try {
      if (s.strokes.empty()) {
        pc.set_feature_lines(s);
        show_no_strokes(mesh);
        vertex_labels_pending = false;
        face_labels_pending = false;
        full_resolution = true;
        refine_wanted = false;
      } else {
        // Colors only (labels and probabilities when asked for), written over the last ones.
        Coloring out = pc.preview(s, colors);
        vertex_labels_pending = true;
        face_labels.clear();
        face_labels_pending = true;
        const Constraints& k = pc.constraints();
        label_colors = k.label_colors;
        constrained_vertices = static_cast<int>(k.vertices.size());
        labels = k.num_labels();
        uncolored_vertices = out.uncolored_vertices;
        solve_seconds = out.solve_seconds;
        full_resolution = false;
        refine_wanted = true;
      }
    } catch (...) {
      try {
        pc.set_feature_lines(scribbles);
      } catch (...) {
      }
      throw;
    }
    ++solve_serial;
    ++solve_generation;
    shown_band = false;
    full_probabilities.reset();
    colored = true;
    solve_error.clear();
    // As at full resolution, for the proxy's own update (its time, not the transfer's).
    const LabelProbabilities& plp = pc.proxy_colorizer().last_probabilities();
    if (!s.strokes.empty() && plp.incremental && (pc.timings().proxy_solve >= kRebaseAfterSeconds || plp.approximate))
      rebase_wanted = true;
    if (rebase_wanted || refine_wanted) rebase_cv.notify_all();
    full_cv.notify_all();
  }

  /// The idle thread's band (lock held on entry and exit; released while the band is solved).
  void refine_in_background(std::unique_lock<std::mutex>& lock) {
    if (!proxied || !colored || full_resolution || state != SessionState::Ready) return;
    if (engine().last_probabilities().approximate) return;  // the rebase's exact answer asks again
    ProxyColorizer::BandInput input = proxied->band_input();
    const long serial = solve_serial;
    lock.unlock();
    LabelProbabilities lp;
    Coloring out;
    BandStats stats;
    bool ok = true;
    auto band = [&] {
      try {
        if (before_band) before_band();
        out = proxied->refine(input, &stats, &lp);
      } catch (const std::exception& e) {
        std::cerr << "polychrome serve: the full-resolution band failed: " << e.what() << "\n";
        ok = false;
      }
    };
    if (idle_band) {
      // The band yields the cores to the next stroke: it runs in a thread of its own at a low
      // priority (this thread keeps its own: it refactorizes under the lock), and every task it
      // spawns runs in that thread (a TBB arena without worker slots; TBB's workers would run
      // them at normal priority, beside the stroke's own parallel loops).
      std::thread low([&] {
        lower_this_threads_priority();
        tbb::task_arena one_thread(1);
        one_thread.execute(band);
      });
      low.join();
    } else {
      band();
    }
    input = {};
    lock.lock();
    if (!ok || serial != solve_serial || stopping) return;  // the scribbles changed: the next band is asked for
    colors = std::move(out.vertex_colors);
    vertex_labels.assign(out.vertex_labels.begin(), out.vertex_labels.end());
    vertex_labels_pending = false;
    face_labels = std::move(out.face_labels);
    face_labels_pending = false;
    ++solve_generation;
    uncolored_vertices = out.uncolored_vertices;
    full_probabilities = std::make_shared<const LabelProbabilities>(std::move(lp));
    band_stats = stats;
    band_seconds = out.solve_seconds;
    shown_band = true;
    full_resolution = true;
    ++version;
    full_cv.notify_all();
  }

  /// Writes the current scribbles atomically (lock held). A failure is reported in the status,
  /// never thrown: the change itself stands.
  void save(const std::string& path) {
    if (path.empty()) return;
    try {
      std::error_code ec;
      fs::create_directories(fs::path(path).parent_path(), ec);
      const std::string text = scribbles_to_json(current());
      atomic_write(path, [&](std::ostream& os) { os << text; });
      saved = true;
      save_error.clear();
    } catch (const std::exception& e) {
      saved = false;
      save_error = e.what();
      std::cerr << "polychrome serve: could not save the scribbles: " << e.what() << "\n";
    }
  }

  /// Makes `s` the current state (lock held): solves it when ready, else keeps the colors
  /// marked stale; pushes it after the cursor (dropping the redo states) and saves.
  long commit_new(const Mesh& mesh, Scribbles s, size_t limit, const std::string& path) {
    if (state == SessionState::Ready) solve(mesh, s);
    else colored = false;
    HistoryState h = HistoryState::share(s, &history[cursor]);
    history.resize(cursor + 1);
    history.push_back(std::move(h));
    if (history.size() > std::max<size_t>(limit, 1) + 1) history.erase(history.begin());
    cursor = history.size() - 1;
    scribbles = std::move(s);
    ++version;
    save(path);
    return version;
  }

  /// Moves the cursor to `to` (lock held), solving that state first when ready.
  long move_to(const Mesh& mesh, size_t to, const std::string& path) {
    Scribbles s = history[to].materialize();
    if (state == SessionState::Ready) solve(mesh, s);
    else colored = false;
    cursor = to;
    scribbles = std::move(s);
    ++version;
    save(path);
    return version;
  }
};

Session::Session(Mesh mesh, Scribbles initial, SessionOptions options)
    : mesh_(std::move(mesh)), options_(std::move(options)), impl_(std::make_unique<Impl>()) {
  if (mesh_.num_vertices() == 0 || mesh_.num_triangles() == 0)
    throw InputError(options_.mesh_name, "", "the mesh has no triangles");
  validate_scribbles(initial, mesh_, "initial scribbles");
  impl_->method = options_.colorizer.method;
  impl_->before_cut = options_.before_face_label_cut;
  impl_->before_band = options_.before_band;
  impl_->idle_band = options_.idle_band;
  impl_->history.push_back(HistoryState::share(initial, nullptr));
  impl_->scribbles = std::move(initial);
  impl_->colors = default_colors(mesh_);
  impl_->vertex_labels.assign(mesh_.num_vertices(), -1);
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(mesh_content_hash(mesh_)));
  impl_->mesh_hash = hex;
  if (!options_.session_dir.empty()) {
    // Which mesh the folder's scribbles belong to: `serve` resumes them onto that mesh only.
    try {
      fs::create_directories(options_.session_dir);
      const json record = {{"format", "polychrome-session"}, {"version", 1}, {"mesh", options_.mesh_name},
                           {"mesh_hash", impl_->mesh_hash}};
      atomic_write((fs::path(options_.session_dir) / "session.json").string(),
                   [&](std::ostream& os) { os << record.dump(1) << "\n"; });
    } catch (const std::exception& e) {
      impl_->save_error = e.what();
    }
  }
  impl_->save(scribbles_path());  // the session folder holds the state from the first moment
}

Session::~Session() {
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->stopping = true;
  }
  impl_->rebase_cv.notify_all();
  if (impl_->rebaser.joinable()) impl_->rebaser.join();
  if (impl_->worker.joinable()) impl_->worker.join();
}

void Session::start() {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  if (impl_->worker.joinable() || impl_->state != SessionState::Preprocessing) return;
  impl_->rebaser = std::thread([this] {
    Impl& im = *impl_;
    std::unique_lock<std::mutex> lock(im.mutex);
    while (true) {
      im.rebase_cv.wait(lock, [&] { return im.stopping || im.rebase_wanted || im.refine_wanted; });
      if (im.stopping) return;
      if (!im.rebase_wanted) {  // through a proxy: the full-resolution answer of the current scribbles
        im.refine_wanted = false;
        im.refine_in_background(lock);
        continue;
      }
      im.rebase_wanted = false;
      try {
        if (im.has_engine()) im.engine().rebase();
        // The last colors were an approximate answer: show the exact ones (rebase() cached them)
        // as a new version, which open pages pick up by polling.
        if (im.has_engine() && im.colored && im.state == SessionState::Ready &&
            im.engine().last_probabilities().approximate && !im.engine().exact_pending()) {
          im.solve(mesh_, im.scribbles);
          ++im.version;
        }
      } catch (const std::exception& e) {  // the next solve refactorizes instead
        std::cerr << "polychrome serve: refactorization failed: " << e.what() << "\n";
      }
    }
  });
  impl_->worker = std::thread([this] {
    try {
      preprocess();
    } catch (const std::exception& e) {
      // preprocess() has recorded the error in the status; the thread must not end the process.
      std::cerr << "polychrome serve: preprocessing failed: " << e.what() << "\n";
    }
  });
}

void Session::preprocess() {
  Impl& im = *impl_;
  ColorizerOptions copt = options_.colorizer;
  copt.refinement.enabled = false;  // per stroke, the face labels as propagated; the cut when asked for
  copt.solver.approximate_large_updates = true;  // a large change answered at once, exact from the idle thread
  {
    std::lock_guard<std::mutex> lock(im.mutex);
    if (im.state != SessionState::Preprocessing || im.has_engine()) return;
    copt.method = im.method;
    im.refinement = options_.colorizer.refinement;
    im.started = clock_type::now();
  }
  ProgressCallback chained = options_.colorizer.progress;
  copt.progress = [&im, chained](const std::string& stage, double fraction) {
    {
      std::lock_guard<std::mutex> lock(im.progress_mutex);
      im.stage = stage;
      im.fraction = std::isfinite(fraction) ? std::clamp(fraction, 0.0, 1.0) : 0.0;
    }
    if (chained) chained(stage, fraction);
  };
  {
    std::lock_guard<std::mutex> lock(im.progress_mutex);
    im.stage = "starting";
    im.fraction = 0;
  }
  std::unique_ptr<Colorizer> c;
  std::unique_ptr<ProxyColorizer> pc;
  try {
    if (options_.proxy_faces > 0) {
      ProxyPathOptions po;
      po.simplification.target_faces = options_.proxy_faces;
      po.band = options_.band;
      pc = std::make_unique<ProxyColorizer>(mesh_, copt, po);
      copt.progress("locating strokes: topology", 0);  // what every stroke needs at input resolution
      pc->input_topology();
      pc->input_locator();
    } else {
      c = std::make_unique<Colorizer>(mesh_, copt);
    }
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(im.mutex);
    im.state = SessionState::Error;
    im.error = e.what();
    im.preprocess_seconds = seconds_since(im.started);
    im.ready_cv.notify_all();
    im.full_cv.notify_all();
    throw;
  }
  std::lock_guard<std::mutex> lock(im.mutex);
  im.preprocess_seconds = seconds_since(im.started);
  im.colorizer = std::move(c);
  im.proxied = std::move(pc);
  if (im.engine().options().method != im.method) {
    if (im.proxied) im.proxied->set_method(im.method);
    else im.colorizer->set_method(im.method);
  }
  im.state = SessionState::Ready;
  {
    std::lock_guard<std::mutex> plock(im.progress_mutex);
    im.stage = "done";
    im.fraction = 1;
  }
  // The scribbles that arrived (or were resumed) while preprocessing: colorize them now. A
  // state that cannot be solved keeps the default colors and says why in the status.
  try {
    im.solve(mesh_, im.current());
    ++im.version;
  } catch (const std::exception& e) {
    im.solve_error = e.what();
  }
  im.ready_cv.notify_all();
  im.full_cv.notify_all();
}

bool Session::wait_ready(double timeout_seconds) const {
  std::unique_lock<std::mutex> lock(impl_->mutex);
  impl_->ready_cv.wait_for(lock, std::chrono::duration<double>(timeout_seconds),
                           [&] { return impl_->state != SessionState::Preprocessing; });
  return impl_->state == SessionState::Ready;
}

SessionState Session::state() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->state;
}

std::string Session::scribbles_path() const {
  if (options_.session_dir.empty()) return "";
  return (fs::path(options_.session_dir) / "scribbles.json").string();
}

// ---------------------------------------------------------------- reading the state

std::string Session::status_json() const {
  const Impl& im = *impl_;
  json j;
  {
    std::lock_guard<std::mutex> lock(im.progress_mutex);
    j["stage"] = im.stage;
    j["progress"] = im.fraction;
  }
  std::lock_guard<std::mutex> lock(im.mutex);
  const Scribbles& s = im.current();
  j["state"] = state_name(im.state);
  j["error"] = im.error.empty() ? json(nullptr) : json(im.error);
  j["mesh"] = {{"name", options_.mesh_name},
               {"vertices", mesh_.num_vertices()},
               {"faces", mesh_.num_faces()},
               {"triangles", mesh_.num_triangles()}};
  j["method"] = method_name(im.method);
  j["version"] = im.version;
  // The colors shown are an approximate answer (a change too large for an update); the exact
  // ones follow as the next version once the idle thread has refactorized.
  j["approximate"] = im.has_engine() && im.colored && im.engine().last_probabilities().approximate;
  // "preview": the proxy's answer is shown, the full-resolution one is being computed.
  j["resolution"] = im.full_resolution ? "full" : "preview";
  if (im.proxied) {
    const Proxy& px = im.proxied->proxy();
    const ProxyTimings& pt = im.proxied->timings();
    j["proxy"] = {{"faces", px.mesh.num_faces()},
                  {"vertices", px.mesh.num_vertices()},
                  {"simplify", pt.simplify},
                  {"preprocess", pt.preprocess},
                  {"transfer_map", pt.transfer_map},
                  {"proxy_solve", pt.proxy_solve},
                  {"transfer", pt.transfer},
                  {"band_vertices", im.band_stats.band_vertices},
                  {"band_seconds", im.band_seconds}};
  } else {
    j["proxy"] = options_.proxy_faces > 0 ? json{{"faces", options_.proxy_faces}} : json(nullptr);
  }
  j["strokes"] = s.strokes.size();
  j["feature_lines"] = s.feature_lines.size();
  j["colored"] = im.colored;
  j["constrained_vertices"] = im.constrained_vertices;
  j["labels"] = im.labels;
  j["label_colors"] = im.label_colors;
  j["uncolored_vertices"] = im.colored ? im.uncolored_vertices : mesh_.num_vertices();
  j["solve_error"] = im.solve_error.empty() ? json(nullptr) : json(im.solve_error);
  j["can_undo"] = im.cursor > 0;
  j["can_redo"] = im.cursor + 1 < im.history.size();
  json t = {{"solve", im.solve_seconds}};
  if (im.state == SessionState::Preprocessing) {
    t["elapsed"] = seconds_since(im.started);
  } else {
    t["preprocess"] = im.preprocess_seconds;
  }
  if (im.has_engine()) {
    const PreprocessTimings& p = im.engine().timings();
    t["stages"] = {{"curvature", p.curvature}, {"descriptors", p.descriptors}, {"distances", p.distances},
                   {"valleys", p.valleys},       {"field", p.field},             {"weights", p.weights},
                   {"factorization", p.factor},  {"total", p.total}};
  }
  j["timings"] = t;
  j["session"] = {{"file", scribbles_path()},
                  {"mesh_hash", im.mesh_hash},
                  {"saved", im.saved},
                  {"save_error", im.save_error.empty() ? json(nullptr) : json(im.save_error)}};
  return j.dump();
}

std::string Session::scribbles_json() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return scribbles_to_json(impl_->current());
}

Scribbles Session::scribbles() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->current();
}

long Session::version() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->version;
}

bool Session::full_resolution(long* version) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  if (version) *version = impl_->version;
  return impl_->full_resolution;
}

bool Session::wait_full_resolution(double timeout_seconds) const {
  std::unique_lock<std::mutex> lock(impl_->mutex);
  const Impl& im = *impl_;
  auto done = [&] { return im.state == SessionState::Error || (im.state == SessionState::Ready && im.colored && im.full_resolution); };
  im.full_cv.wait_for(lock, std::chrono::duration<double>(timeout_seconds), done);
  return im.state == SessionState::Ready && done();
}

Method Session::method() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->method;
}

std::vector<Vec3> Session::colors() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->colors;
}

std::vector<std::uint8_t> Session::colors_rgb8(long* version) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  const std::vector<Vec3>& c = impl_->colors;
  std::vector<std::uint8_t> out(3 * c.size());
  for (size_t v = 0; v < c.size(); ++v)
    for (int k = 0; k < 3; ++k) {
      const double x = std::isfinite(c[v][k]) ? std::clamp(c[v][k], 0.0, 1.0) : 0.0;
      out[3 * v + k] = static_cast<std::uint8_t>(std::lround(x * 255.0));
    }
  if (version) *version = impl_->version;
  return out;
}

std::vector<std::int32_t> Session::vertex_labels(long* version) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  if (version) *version = impl_->version;
  return impl_->current_vertex_labels();
}

const std::string& Session::mesh_hash() const { return impl_->mesh_hash; }
std::string Session::labels_json() const {
  std::unique_lock<std::mutex> lock(impl_->mutex);
  if (!impl_->has_engine()) throw NotReadyError("the mesh is still being preprocessed");
  // Version and label colors of the solve whose face labels are returned (the cut runs unlocked).
  const long version = impl_->version;
  const std::vector<std::string> label_colors = impl_->label_colors;
  const Impl::Labels face_labels = impl_->final_face_labels(lock);
  lock.unlock();
  return json{{"version", version}, {"labels", label_colors}, {"face_labels", *face_labels}}.dump();
}

std::string Session::uncertainty_json(bool with_vertices, bool per_label_pair) const {
  std::unique_lock<std::mutex> lock(impl_->mutex);
  const Impl& im = *impl_;
  if (!im.has_engine()) throw NotReadyError("the mesh is still being preprocessed");
  // The margins and regions are computed outside the lock (a pass over every vertex and edge,
  // 6.4M faces at scan size) from this version's probabilities; the mesh and its topology never
  // change once preprocessed.
  const long version = im.version;
  const bool any = im.labels > 0;
  Impl::ProbabilitiesAt at;
  if (any) at = im.probabilities_at();
  const Topology& topology = im.input_topology();
  const std::vector<std::string> label_colors = im.label_colors;
  lock.unlock();
  if (options_.before_uncertainty) options_.before_uncertainty(version);
  json regions = json::array();
  std::vector<double> margin;
  MarginOptions options;
  options.per_label_pair = per_label_pair;
  if (any) {
    const LabelMargin lm = label_margin(mesh_, topology, at.get(), options);
    margin = lm.margin;
    auto color = [&label_colors](int k) {
      return k >= 0 && k < static_cast<int>(label_colors.size()) ? json(label_colors[k]) : json(nullptr);
    };
    for (const UncertainRegion& r : lm.regions) {
      json g = {{"center", {r.center.x(), r.center.y(), r.center.z()}},
                {"vertex", r.center_vertex},
                {"radius", r.radius},
                {"area", r.area},
                {"min_margin", r.min_margin},
                {"labels", {color(r.labels[0]), color(r.labels[1])}}};
      if (with_vertices) g["vertices"] = r.vertices;
      regions.push_back(std::move(g));
    }
  }
  json m = json::array();
  for (double x : margin) m.push_back(std::isfinite(x) ? json(x) : json(nullptr));
  return json{{"version", version}, {"threshold", options.threshold}, {"margin", m}, {"regions", regions}}.dump();
}

std::vector<int> Session::valley_triangles() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  const Impl& im = *impl_;
  if (!im.has_engine()) throw NotReadyError("the mesh is still being preprocessed");
  const std::vector<char>& flags = im.engine().valley_triangles();
  std::vector<int> out;
  if (im.proxied) {
    // The proxy's valleys at input resolution: the triangles whose corners all read most from
    // a corner of a proxy valley triangle (a band about one proxy triangle wide).
    const Mesh& pm = im.proxied->proxy().mesh;
    std::vector<char> on(pm.num_vertices(), 0);
    for (size_t t = 0; t < flags.size(); ++t)
      if (flags[t])
        for (int k = 0; k < 3; ++k) on[pm.triangles[t][k]] = 1;
    const TransferMap& map = im.proxied->transfer_map();
    auto marked = [&](int v) {
      const auto& w = map.weights[v];
      const int k = static_cast<int>(std::max_element(w.begin(), w.end()) - w.begin());
      return map.corners[v][k] >= 0 && on[map.corners[v][k]];
    };
    for (int t = 0; t < mesh_.num_triangles(); ++t) {
      const Tri& tr = mesh_.triangles[t];
      if (marked(tr[0]) && marked(tr[1]) && marked(tr[2])) out.push_back(t);
    }
    return out;
  }
  for (size_t t = 0; t < flags.size(); ++t)
    if (flags[t]) out.push_back(static_cast<int>(t));
  return out;
}

std::string Session::export_mesh(const std::string& format) const {
  std::vector<Vec3> c = colors();  // copy under the lock; the mesh itself never changes
  return write_mesh_to_string(format, mesh_, &c);
}

Session::RegionsInput Session::regions_input() const {
  std::unique_lock<std::mutex> lock(impl_->mutex);
  Impl& im = *impl_;
  if (!im.has_engine()) throw NotReadyError("the mesh is still being preprocessed");
  if (!im.colored) throw NotReadyError("the current scribbles have no propagation: " + im.solve_error);
  RegionsInput r;
  r.colors = im.colors;
  r.version = im.version;
  const Scribbles& s = im.current();
  if (s.strokes.empty()) {  // no labels: every vertex uncolored
    r.probabilities.colored.assign(mesh_.num_vertices(), 0);
    r.probabilities.uncolored = mesh_.num_vertices();
    return r;
  }
  Impl::ProbabilitiesAt at = im.probabilities_at();  // read outside the lock, below
  std::vector<std::string> names;
  for (const Stroke& st : s.strokes) {
    const std::string c = stroke_color(st);
    if (std::find(names.begin(), names.end(), c) != names.end()) continue;
    names.push_back(c);
    Vec3 rgb;
    for (int k = 0; k < 3; ++k) rgb[k] = std::stoi(c.substr(1 + 2 * k, 2), nullptr, 16) / 255.0;
    r.label_rgb.push_back(rgb);
  }
  // The cut runs outside the lock, on this version's probabilities taken above.
  r.face_labels = *im.final_face_labels(lock, &at);
  lock.unlock();
  r.probabilities = at.get();
  if (static_cast<int>(r.label_rgb.size()) != r.probabilities.num_labels)
    throw SolverError("the propagation has " + std::to_string(r.probabilities.num_labels) + " labels for " +
                      std::to_string(r.label_rgb.size()) + " stroke colors");
  return r;
}

std::string Session::geometry_binary() const {
  const std::uint32_t V = static_cast<std::uint32_t>(mesh_.num_vertices());
  const std::uint32_t T = static_cast<std::uint32_t>(mesh_.num_triangles());
  const std::uint32_t F = static_cast<std::uint32_t>(mesh_.num_faces());
  const std::uint32_t header[6] = {0x4D4F4547u, 1u, V, T, F, 0u};
  std::string out;
  out.resize(sizeof header + 4 * (3 * size_t(V) + 3 * size_t(T) + size_t(T)));
  char* p = out.data();
  std::memcpy(p, header, sizeof header);  // x86/ARM little-endian hosts only (checked in tests)
  p += sizeof header;
  for (const Vec3& x : mesh_.positions)
    for (int k = 0; k < 3; ++k) {
      const float f = static_cast<float>(x[k]);
      std::memcpy(p, &f, 4);
      p += 4;
    }
  for (const Tri& t : mesh_.triangles)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t i = static_cast<std::uint32_t>(t[k]);
      std::memcpy(p, &i, 4);
      p += 4;
    }
  for (int f : mesh_.triangle_face) {
    const std::uint32_t i = static_cast<std::uint32_t>(f);
    std::memcpy(p, &i, 4);
    p += 4;
  }
  return out;
}

// ---------------------------------------------------------------- changing the state

namespace {

void check_version(long base, long current) {
  if (base != kAnyVersion && base != current)
    throw VersionConflict("the scribbles changed elsewhere (version " + std::to_string(current) +
                          ", the change was made against " + std::to_string(base) + ")");
}

}  // namespace

long Session::set_scribbles_json(const std::string& json_text, const std::string& source, long base_version) {
  return set_scribbles(parse_scribbles(json_text, source), source, base_version);
}

long Session::set_scribbles(const Scribbles& s, const std::string& source, long base_version) {
  validate_scribbles(s, mesh_, source);
  std::lock_guard<std::mutex> lock(impl_->mutex);
  check_version(base_version, impl_->version);
  return impl_->commit_new(mesh_, s, options_.history_limit, scribbles_path());
}

long Session::undo(long base_version) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  check_version(base_version, impl_->version);
  if (impl_->cursor == 0) throw HistoryError("nothing to undo");
  return impl_->move_to(mesh_, impl_->cursor - 1, scribbles_path());
}

long Session::redo(long base_version) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  check_version(base_version, impl_->version);
  if (impl_->cursor + 1 >= impl_->history.size()) throw HistoryError("nothing to redo");
  return impl_->move_to(mesh_, impl_->cursor + 1, scribbles_path());
}

void Session::set_method(Method m) {
  Impl& im = *impl_;
  std::lock_guard<std::mutex> lock(im.mutex);
  if (m == im.method) return;
  const Method previous = im.method;
  if (im.has_engine()) {
    auto set = [&im](Method x) {
      if (im.proxied) im.proxied->set_method(x);
      else im.colorizer->set_method(x);
    };
    set(m);
    try {
      im.solve(mesh_, im.current());
    } catch (...) {
      set(previous);
      throw;
    }
  }
  im.method = m;
  ++im.version;
}

}  // namespace polychrome::server
