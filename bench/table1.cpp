// polychrome_bench — the paper's Table 1 on this machine.
//
// For real meshes from ../shared/data/meshes and midpoint-subdivided versions of them that
// reach 50K … 6.4M faces (25.6M with --huge or POLYCHROME_BENCH_HUGE=1), it measures the preprocessing (split into its stages), a
// from-scratch online solve with 10 strokes, an added and a removed stroke on the
// incremental session (and how far those colors are from a from-scratch solve), and the
// peak memory of the whole run, each size in its own child process. The paper's figures
// (Matlab + C++, Core i5 laptop, 2012) stand beside ours as ratios.
//
//   build/polychrome_bench                 all rows
//   build/polychrome_bench --max-faces 500000
//   build/polychrome_bench --only nefertiti-x4
//   build/polychrome_bench --only nefertiti-x64 --ordering amd    (fill-reducing order: default, metis, metis-fast, geometric, amd, auto)
//   build/polychrome_bench --huge --only nefertiti-x256            (25.6M faces: ~20 GiB, not for CI)
//   build/polychrome_bench --only nefertiti-x4 --repeat 40 --updates-only   (add / rm only, e.g. for perf record)
// Above 2M faces the from-scratch reference (a second preprocessing) is skipped: max err "-".
#include <malloc.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include <fmt/core.h>

#include "polychrome/allocator.h"
#include "polychrome/field/feature_line_field.h"
#include "polychrome/io/read_mesh.h"
#include "polychrome/propagation/colorizer.h"
#include "polychrome/propagation/label_refinement.h"
#include "polychrome/scribbles.h"
#include "polychrome/topology.h"
#include "bench_support.h"

using namespace polychrome;
using polychrome::bench::make_strokes;
using polychrome::bench::rss_mib;
using polychrome::bench::subdivide;
namespace fs = std::filesystem;

namespace {

double cpu_now() {
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_utime.tv_sec + ru.ru_stime.tv_sec + 1e-6 * (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

/// The process's peak resident set so far, MiB.
double peak_rss_mib() {
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss / 1024.0;
}

/// Resets the kernel's high-water mark of this process's resident set (Linux ≥ 4.0); false if it cannot.
bool reset_peak_rss() {
  FILE* f = std::fopen("/proc/self/clear_refs", "w");
  if (!f) return false;
  const bool ok = std::fputs("5", f) >= 0;
  return std::fclose(f) == 0 && ok;
}

/// The resident set's high-water mark since the last reset_peak_rss() (VmHWM), MiB; −1 if unknown.
double hwm_mib() {
  double kib = -1;
  if (FILE* f = std::fopen("/proc/self/status", "r")) {
    char line[256];
    while (std::fgets(line, sizeof line, f))
      if (std::sscanf(line, "VmHWM: %lf kB", &kib) == 1) break;
    std::fclose(f);
  }
  return kib < 0 ? -1 : kib / 1024.0;
}

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

double max_color_diff(const Coloring& a, const Coloring& b) {
  double d = 0;
  for (size_t i = 0; i < a.vertex_colors.size(); ++i)
    d = std::max(d, (a.vertex_colors[i] - b.vertex_colors[i]).cwiseAbs().maxCoeff());
  return d;
}

constexpr int kStages = 8;  // curvature, descriptors, distances, valleys, field, weights, factorization, other

/// Plain numbers only: a child process sends it back through a pipe as bytes.
struct Row {
  int faces = 0, vertices = 0;
  PreprocessTimings t;
  double stage_rss[kStages] = {};  // the resident set at the start and end of each stage (the larger), MiB
  double stage_cpu[kStages] = {};  // CPU seconds (user + system, all threads) from each stage's start to its end
  double preprocess_peak_mib = 0;  // the process's peak resident set when preprocessing ended
  double mesh_rss = 0;              // after reading and subdividing the mesh
  double preprocess = 0, preprocess_cpu = 0, solve = 0, refactor = -1, add = 0, undo = 0, remove = 0, err = -1, peak_mib = 0;
  // A hand-drawn feature line: set_feature_triangles (field update, penalties, weights), the
  // largest difference of its field from a global re-solve, the next solve.
  double line = 0, line_field_err = -1, line_solve = 0;
  // Their CPU time (user + system, all threads), and that of the refac column's solve.
  double line_cpu = 0, line_solve_cpu = 0, refactor_cpu = 0;
  double cut = 0;  // label_refinement's cut of the 10-stroke solve's face labels
  // Colorizer::correction_strokes of the 10 strokes after the rebase (the cut's leave-one-out
  // corrections): wall and CPU time, strokes of labels drawn more than once, corrections found.
  double loo = 0, loo_cpu = 0;
  int loo_strokes = 0, loo_corrections = 0;
  // The preprocessing cache: file size, load time, the first solve after a cached start, the
  // cached start's peak resident set (−1: not measured) and the process's peak before it.
  double cache_mib = 0, load = 0, cached_solve = 0, cached_peak_mib = -1, peak_before_cached_mib = 0;
  // 10 strokes of 60 vertices as a first solve: the first answer, the exact result (rebase + the
  // same solve), the first answer's distance to the exact colors (1/255 of the max err).
  double solve60 = 0, exact60 = 0, approx_err = -1;
  int points60 = 0;
  bool approx60 = false;
  double add_cpu = 0, remove_cpu = 0;  // CPU time (user + system, all threads) of add and rm: medians
  // A 700-vertex stroke erased: the first answer, the exact result, the first answer's distance to it.
  double rmbig = 0, rmbig_exact = 0, rmbig_err = -1;
  int points_big = 0;
  bool rmbig_approx = false;
};

static_assert(std::is_trivially_copyable_v<Row>);

// Paper Table 1: faces → (preprocessing s, online s).
const std::map<int, std::pair<double, double>> kPaper = {
    {50000, {43, 0.7}}, {100000, {71, 1.5}}, {200000, {198, 3.3}}, {400000, {480, 7.1}}};

std::string paper_ratio(int faces, double ours, bool pre) {
  // nearest paper row within ±30% of the size
  for (const auto& [n, v] : kPaper)
    if (faces > 0.7 * n && faces < 1.3 * n) return fmt::format("{:.0f}x", (pre ? v.first : v.second) / ours);
  return "-";
}

/// The fill-reducing order: solver.ordering, and from how many vertices METIS's cheaper settings
/// (fast_metis_vertices) or the geometric order (geometric_ordering_vertices) take over.
struct OrderChoice {
  FillOrdering ordering = PropagationOptions{}.ordering;
  int fast_metis_from = PropagationOptions{}.fast_metis_vertices;
  int geometric_from = ColorizerOptions{}.geometric_ordering_vertices;
};

Row measure(const std::string& name, const std::string& path, int subdivisions, OrderChoice ordering, int repeat,
            bool updates_only) {
  Row r;
  Mesh mesh = read_mesh(path);
  for (int i = 0; i < subdivisions; ++i) mesh = subdivide(mesh);
  r.faces = mesh.num_triangles();
  r.vertices = mesh.num_vertices();
  r.mesh_rss = rss_mib();
  ColorizerOptions opt;
  // POLYCHROME_BENCH_MEMLOG=1: every progress event's resident set, peak and free heap on stderr.
  const bool memlog = std::getenv("POLYCHROME_BENCH_MEMLOG") != nullptr;
  // Each stage's CPU time is counted from its start (progress 0) to its first end (progress 1: the
  // descriptors report 1 twice) during preprocessing only (a feature line's field and weights later
  // in the row are not the preprocessing's). Between two stages: the weights (the basic ones after
  // the distances, the full ones after the field), else the wait for the analysis thread ("other").
  // The analysis thread (METIS, beside curvature … valleys) counts in whichever stage runs beside it.
  struct StageClock {
    int open = -1, last = -1;
    double start = 0, last_end = 0;
    bool done = false;  // preprocessing ended
  };
  auto clock = std::make_shared<StageClock>();
  opt.progress = [&r, memlog, clock](const std::string& stage, double f) {
    static const char* names[kStages - 1] = {"curvature", "descriptors", "distances", "valleys", "field", "weights",
                                              "factorization"};
    int k = kStages - 1;
    for (int i = 0; i < kStages - 1; ++i)
      if (stage == names[i]) k = i;
    r.stage_rss[k] = std::max(r.stage_rss[k], rss_mib());
    StageClock& sc = *clock;
    if (!sc.done && f == 0 && sc.open < 0) {
      sc.start = cpu_now();
      if (sc.last >= 0) {
        const bool weights = (sc.last == 2 && k == 3) || (sc.last == 4 && k == 5);
        r.stage_cpu[weights ? 5 : kStages - 1] += sc.start - sc.last_end;
      }
      sc.open = k;
    } else if (!sc.done && f == 1 && sc.open == k) {
      sc.last_end = cpu_now();
      r.stage_cpu[k] += sc.last_end - sc.start;
      sc.open = -1, sc.last = k;
    }
    if (memlog) {
      const struct mallinfo2 mi = mallinfo2();
      std::fprintf(stderr, "memlog %-13s %.1f: rss %6.0f peak %6.0f heap-free %5.0f mmap %5.0f MiB cpu %.1f wall %.2f\n", stage.c_str(),
                   f, rss_mib(), peak_rss_mib(), mi.fordblks / 1048576.0, mi.hblkhd / 1048576.0, cpu_now(), now());
    }
  };
  opt.method = Method::Full;
  opt.solver.ordering = ordering.ordering;
  opt.solver.fast_metis_vertices = ordering.fast_metis_from;
  opt.geometric_ordering_vertices = ordering.geometric_from;
  opt.refinement.enabled = false;  // as the server's session: the cut runs when face labels are asked for (column cut)
  opt.solver.approximate_large_updates = true;  // as the server's session (columns 10x60, exact)
  // POLYCHROME_BENCH_EXACT=1: no approximate first answers (e.g. to compare two orders' colors:
  // whether a change is beyond an update depends on the factor's structure).
  if (std::getenv("POLYCHROME_BENCH_EXACT")) opt.solver.approximate_large_updates = false;
  double t0 = now(), c0 = cpu_now();
  // Preprocessing; the system factorized at its end. Above 2M faces no reference solve needs the
  // mesh afterwards: the session takes it over (one copy of the mesh, as a program would hold).
  const bool huge_row = r.faces > 2000000;
  auto session = huge_row ? std::make_unique<Colorizer>(std::move(mesh), opt) : std::make_unique<Colorizer>(mesh, opt);
  Colorizer& c = *session;
  r.preprocess = now() - t0;
  r.preprocess_cpu = cpu_now() - c0;
  r.preprocess_peak_mib = peak_rss_mib();
  r.t = c.timings();
  clock->done = true;
  // POLYCHROME_BENCH_COLORS=FILE: the 10-stroke solve's vertex colors (#V × 3 doubles, raw) go to
  // FILE right after preprocessing (to compare two builds' colors); with PREPROCESS_ONLY, then stop.
  if (const char* colors_file = std::getenv("POLYCHROME_BENCH_COLORS")) {
    Scribbles strokes = make_strokes(c.mesh(), c.topology(), 11, 7);
    strokes.strokes.pop_back();
    const Coloring col = c.solve(scribble_constraints(c.mesh(), c.topology(), c.locator(), strokes));
    std::ofstream out(colors_file, std::ios::binary);
    for (const Vec3& x : col.vertex_colors) out.write(reinterpret_cast<const char*>(x.data()), 3 * sizeof(double));
  }
  if (std::getenv("POLYCHROME_BENCH_PREPROCESS_ONLY")) return r;  // POLYCHROME_BENCH_PREPROCESS_ONLY=1: stop here
  // The preprocessing cache's file, as `polychrome preprocess` writes it (before any solve: with
  // the factorization done at the end of preprocessing).
  const fs::path cache_file = fs::temp_directory_path() / fmt::format("polychrome-bench-{}.bin", getpid());
  {
    std::ofstream out(cache_file, std::ios::binary);
    c.save_preprocessed(out);
  }
  r.cache_mib = fs::file_size(cache_file) / 1048576.0;
  Scribbles all = make_strokes(c.mesh(), c.topology(), 11, 7);
  Scribbles ten = all, other = all;
  ten.strokes.pop_back();
  other.strokes.erase(other.strokes.begin());  // strokes 2..11: the first one removed
  Constraints c10 = scribble_constraints(c.mesh(), c.topology(), c.locator(), ten);
  Constraints c11 = scribble_constraints(c.mesh(), c.topology(), c.locator(), all);
  Constraints c10b = scribble_constraints(c.mesh(), c.topology(), c.locator(), other);
  Constraints c60 = scribble_constraints(c.mesh(), c.topology(), c.locator(), make_strokes(c.mesh(), c.topology(), 10, 11, 60));
  r.points60 = static_cast<int>(c60.vertices.size());
  // A hand-drawn feature line: a walk of 5% of the diagonal, as triangles.
  Scribbles line;
  {
    Scribbles walk = make_strokes(c.mesh(), c.topology(), 1, 5);
    line.feature_lines.push_back({walk.strokes[0].points});
  }
  const std::vector<int> line_triangles = feature_line_triangles(c.mesh(), c.topology(), c.locator(), line);
  t0 = now();
  Coloring s10 = c.solve(c10);  // the first solve of the session: 10 strokes
  r.solve = now() - t0;
  if (!updates_only) {
    t0 = now();
    const std::vector<int> cut_labels =
        refine_face_labels(c.mesh(), c.topology(), c.last_probabilities(), s10.face_labels, RefinementOptions{});
    r.cut = now() - t0;
  }
  if (huge_row) s10 = {};  // no reference to compare with: one coloring held at a time, as a program
  c.rebase();  // while the user draws the next stroke: refactorize at these 10 (as the server does)
  if (!updates_only) {  // the face labels' leave-one-out corrections, as the server's answer computes them
    t0 = now();
    const double c0 = cpu_now();
    const std::vector<char> corrections = c.correction_strokes(c10);
    r.loo = now() - t0, r.loo_cpu = cpu_now() - c0;
    const std::vector<int> group = stroke_groups(c.mesh().num_vertices(), c.topology(), c10);
    std::vector<int> strokes_of(c10.num_labels(), 0);
    for (size_t i = 0; i < c10.vertices.size(); ++i) strokes_of[c10.labels[i]] += group[c10.vertices[i]] == c10.vertices[i];
    for (size_t i = 0; i < c10.vertices.size(); ++i)
      if (group[c10.vertices[i]] == c10.vertices[i]) {
        r.loo_strokes += strokes_of[c10.labels[i]] > 1;
        r.loo_corrections += corrections[i] != 0;
      }
  }
  // add and rm: medians of `repeat` rounds (a single sample is noise on a loaded machine), wall and
  // CPU time (user + system, all threads). Round 0 adds stroke 11 and removes stroke 1 (the
  // table's historical pair); round i > 0 adds another stroke and removes stroke i + 1 (mod 10).
  // Every round starts from the same base (the rebase at the 10 strokes): an add is one stroke
  // more than the base, an rm that stroke plus one stroke fewer, as in the server after a stroke.
  Scribbles extra = make_strokes(c.mesh(), c.topology(), std::max(repeat, 1), 13);
  std::vector<Constraints> adds = {c11}, rms = {c10b};
  for (int i = 1; i < repeat; ++i) {
    Scribbles a = ten;
    a.strokes.push_back(extra.strokes[i]);
    adds.push_back(scribble_constraints(c.mesh(), c.topology(), c.locator(), a));
    a.strokes.erase(a.strokes.begin() + i % 10);
    rms.push_back(scribble_constraints(c.mesh(), c.topology(), c.locator(), a));
  }
  std::vector<double> add_wall, add_cpu, rm_wall, rm_cpu;
  Coloring s11, s10b;
  for (int i = 0; i < repeat; ++i) {
    t0 = now();
    double c1 = cpu_now();
    Coloring a = c.solve(adds[i]);  // one more stroke
    add_wall.push_back(now() - t0), add_cpu.push_back(cpu_now() - c1);
    if (i == 0) {
      t0 = now();
      c.solve(c10);  // undo it (a cached result)
      r.undo = now() - t0;
      c.solve(c11);
    }
    t0 = now();
    c1 = cpu_now();
    Coloring b = c.solve(rms[i]);  // remove another stroke (not cached)
    rm_wall.push_back(now() - t0), rm_cpu.push_back(cpu_now() - c1);
    if (i == 0 && !huge_row) s11 = std::move(a), s10b = std::move(b);
  }
  r.add = median(add_wall), r.add_cpu = median(add_cpu), r.remove = median(rm_wall), r.remove_cpu = median(rm_cpu);
  // rmbig: a 700-vertex stroke drawn (exact after a rebase, as the server's idle thread does), a
  // small stroke after it (an update), then the big one erased: beyond an update, so the first
  // answer is approximate; rexact: when the exact one is there (rebase + the same solve).
  Coloring rmbig_first, rmbig_exact;
  Constraints c_erased;
  {
    Scribbles big = ten, erased = ten;
    Stroke big_stroke;  // the first seed whose walk reaches 700 vertices (or the longest of 100)
    for (unsigned seed = 17; seed < 117 && big_stroke.points.size() < 700; ++seed) {
      Stroke st = make_strokes(c.mesh(), c.topology(), 1, seed, 700).strokes[0];
      if (st.points.size() > big_stroke.points.size()) big_stroke = std::move(st);
    }
    big.strokes.push_back(big_stroke);
    const Stroke small = make_strokes(c.mesh(), c.topology(), 1, 19).strokes[0];
    Scribbles big_small = big;
    big_small.strokes.push_back(small);
    erased.strokes.push_back(small);
    const Constraints c_big = scribble_constraints(c.mesh(), c.topology(), c.locator(), big);
    c_erased = scribble_constraints(c.mesh(), c.topology(), c.locator(), erased);
    r.points_big = static_cast<int>(c_big.vertices.size() - c10.vertices.size());
    c.solve(c_big);
    c.rebase();
    c.solve(scribble_constraints(c.mesh(), c.topology(), c.locator(), big_small));
    t0 = now();
    rmbig_first = c.solve(c_erased);
    r.rmbig = now() - t0;
    r.rmbig_approx = rmbig_first.approximate;
    t0 = now();
    c.rebase();
    rmbig_exact = c.solve(c_erased);
    r.rmbig_exact = rmbig_first.approximate ? now() - t0 + r.rmbig : r.rmbig;
    if (rmbig_exact.approximate) std::fprintf(stderr, "%s: the exact rmbig result did not follow\n", name.c_str());
    if (huge_row) rmbig_first = {}, rmbig_exact = {};
  }
  if (updates_only) return r;
  // The feature line: the field updated locally, against a global solve of the same valleys.
  t0 = now();
  double c1 = cpu_now();
  c.set_feature_triangles(line_triangles);
  r.line = now() - t0;
  r.line_cpu = cpu_now() - c1;
  if (!huge_row) {  // a second field factorization beside the session's: not at these sizes
    const FeatureLineField global = feature_line_field(c.mesh(), c.topology(), c.valley_triangles(), opt.field);
    r.line_field_err = 0;
    for (size_t v = 0; v < global.field.size(); ++v)
      r.line_field_err = std::max(r.line_field_err, (global.field[v] - c.field()[v]).cwiseAbs().maxCoeff());
  }
  t0 = now();
  c1 = cpu_now();
  Coloring sline = c.solve(c10);
  r.line_solve = now() - t0;
  r.line_solve_cpu = cpu_now() - c1;
  session.reset();  // the peak memory is that of one session
  if (huge_row) {  // the mesh went into the session; a cached start at these sizes is not measured
    fs::remove(cache_file);
    return r;
  }
  // A cached start: the state loaded from the file, then the first solve. Its peak: the heap
  // trimmed back to what is live (the mesh, the bench's strokes and colorings: what a cached start
  // holds besides its session, ~the mesh) and the kernel's high-water mark reset before it; the
  // row's peak keeps the earlier one (peak_before_cached_mib).
  Coloring cached10, first60, exact60;
  {
    r.peak_before_cached_mib = peak_rss_mib();
    malloc_trim(0);
    const bool peak_reset = reset_peak_rss();
    t0 = now();
    std::ifstream in(cache_file, std::ios::binary);
    Colorizer b = Colorizer::load_preprocessed(mesh, in, opt);
    r.load = now() - t0;
    t0 = now();
    cached10 = b.solve(c10);
    r.cached_solve = now() - t0;
    if (peak_reset) r.cached_peak_mib = hwm_mib();
  }
  {
    std::ifstream in(cache_file, std::ios::binary);
    Colorizer b = Colorizer::load_preprocessed(mesh, in, opt);
    t0 = now();
    first60 = b.solve(c60);  // 10 strokes of 60 vertices at once
    r.solve60 = now() - t0;
    r.approx60 = first60.approximate;
    t0 = now();
    b.rebase();  // the server's idle thread
    exact60 = b.solve(c60);
    r.exact60 = first60.approximate ? now() - t0 + r.solve60 : r.solve60;
    if (exact60.approximate) std::fprintf(stderr, "%s: the exact 10x60 result did not follow\n", name.c_str());
  }
  fs::remove(cache_file);
  // From-scratch references: every solve a numeric factorization.
  opt.progress = {};
  opt.prefactor = false;
  opt.solver.incremental = false;
  Colorizer ref(mesh, opt);
  t0 = now();
  const double c2 = cpu_now();
  Coloring f10 = ref.solve(c10);
  r.refactor = now() - t0;
  r.refactor_cpu = cpu_now() - c2;
  r.err = std::max({max_color_diff(s10, f10), max_color_diff(s11, ref.solve(c11)), max_color_diff(s10b, ref.solve(c10b)),
                    max_color_diff(cached10, f10)});
  const Coloring f_erased = ref.solve(c_erased);
  r.err = std::max(r.err, max_color_diff(rmbig_exact, f_erased));
  r.rmbig_err = max_color_diff(rmbig_first, f_erased);
  const Coloring f60 = ref.solve(c60);
  r.err = std::max(r.err, max_color_diff(exact60, f60));
  r.approx_err = max_color_diff(first60, f60);
  ref.set_feature_triangles(line_triangles);  // the global field (incremental = false)
  r.err = std::max(r.err, max_color_diff(sline, ref.solve(c10)));
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  keep_freed_memory();  // as the CLI and the server do
  long max_faces = 7000000;
  std::string only;
  const char* huge_env = std::getenv("POLYCHROME_BENCH_HUGE");
  bool huge = huge_env && *huge_env && std::strcmp(huge_env, "0") != 0;
  OrderChoice ordering;  // default: the options' defaults
  int repeat = 5;
  bool updates_only = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--max-faces") && i + 1 < argc) max_faces = std::atol(argv[++i]);
    else if (!std::strcmp(argv[i], "--only") && i + 1 < argc) only = argv[++i];
    else if (!std::strcmp(argv[i], "--huge")) huge = true;
    else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc) repeat = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--updates-only")) updates_only = true;
    else if (!std::strcmp(argv[i], "--ordering") && i + 1 < argc) {
      const std::string o = argv[++i];
      constexpr int kNever = std::numeric_limits<int>::max();
      if (o == "default") ordering = OrderChoice{};
      else if (o == "metis") ordering = {FillOrdering::Metis, kNever, kNever};  // CHOLMOD's METIS call at every size
      else if (o == "metis-fast") ordering = {FillOrdering::Metis, 0, kNever};
      else if (o == "geometric") ordering = {FillOrdering::Metis, kNever, 0};
      else if (o == "amd") ordering = {FillOrdering::Amd, kNever, kNever};
      else if (o == "auto") ordering = {FillOrdering::Auto, kNever, kNever};
      else {
        std::fprintf(stderr, "polychrome_bench: --ordering must be default, metis, metis-fast, geometric, amd or auto\n");
        return 2;
      }
    } else {
      std::fprintf(stderr, "usage: polychrome_bench [--max-faces N] [--only NAME] [--ordering default|metis|metis-fast|geometric|amd|auto] [--huge] [--repeat N] "
                   "[--updates-only]\n");
      return 2;
    }
  }
  const fs::path data = fs::path(POLYCHROME_SHARED_DIR) / "data" / "meshes";
  if (!fs::exists(data)) {
    std::printf("../shared/data/meshes is absent: skipping the benchmark\n");
    return 0;
  }
  struct Case {
    std::string name, file;
    int subdiv;
    long approx_faces;
    bool huge = false;  // only with --huge
  };
  const std::vector<Case> cases = {
      {"fandisk-x4", "fandisk.obj", 1, 51784},     {"nefertiti", "nefertiti.obj", 0, 99938},
      {"cheburashka-x16", "cheburashka.obj", 2, 212992}, {"igea", "igea.ply", 0, 268000},
      {"nefertiti-x4", "nefertiti.obj", 1, 399752},  {"nefertiti-x16", "nefertiti.obj", 2, 1599008},
      {"nefertiti-x64", "nefertiti.obj", 3, 6396032}, {"nefertiti-x256", "nefertiti.obj", 4, 25584128, true}};
  std::printf("%-16s %9s %8s | %6s %6s %6s %6s %6s %6s %6s | %6s %5s %6s %5s | %6s %6s | %6s %6s %6s %6s | %6s %6s %6s | %6s %7s %6s "
              "| %6s %6s %6s %6s | %6s %6s %6s | %7s | %8s %8s | %5s %5s %5s\n",
              "mesh", "faces", "verts", "curv", "desc", "dist", "valley", "field", "weight", "factor", "prep", "/face", "cpu", "/face",
              "solve", "refac", "add", "undo", "rm", "cut", "10x60", "exact", "~err", "line", "fielderr", "lsolve", "cache", "load",
              "csolve", "cpeak", "rmbig", "rexact", "~err", "max err", "prepeak", "peak", "paper", "paper", "paper");
  std::printf("%-16s %9s %8s | %6s %6s %6s %6s %6s %6s %6s | %6s %5s %6s %5s | %6s %6s | %6s %6s %6s %6s | %6s %6s %6s | %6s %7s %6s "
              "| %6s %6s %6s %6s | %6s %6s %6s | %7s | %8s %8s | %5s %5s %5s\n",
              "", "", "", "s", "s", "s", "s", "s", "s", "s", "s", "us", "s", "us", "s", "s", "ms", "ms", "ms", "ms", "s", "s", "(1/255)",
              "ms", "", "s", "MiB", "s", "s", "MiB", "s", "s", "(1/255)", "(1/255)", "MiB", "MiB", "prep", "solve", "add");
  for (const Case& k : cases) {
    if (k.approx_faces > max_faces && !(k.huge && huge)) continue;
    if (k.huge && !huge) continue;
    if (!only.empty() && only != k.name) continue;
    int pipefd[2];
    if (pipe(pipefd) != 0) return 1;
    pid_t pid = fork();
    if (pid == 0) {
      close(pipefd[0]);
      Row r;
      try {
        r = measure(k.name, (data / k.file).string(), k.subdiv, ordering, repeat, updates_only);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: %s\n", k.name.c_str(), e.what());
        _exit(1);
      }
      if (write(pipefd[1], &r, sizeof(Row)) != static_cast<ssize_t>(sizeof(Row))) _exit(1);
      _exit(0);
    }
    close(pipefd[1]);
    Row r;
    ssize_t got = read(pipefd[0], &r, sizeof(Row));
    close(pipefd[0]);
    int status = 0;
    struct rusage ru {};
    wait4(pid, &status, 0, &ru);
    if (got != static_cast<ssize_t>(sizeof(Row)) || !WIFEXITED(status) ||
        WEXITSTATUS(status) != 0) {
      std::printf("%-16s failed\n", k.name.c_str());
      continue;
    }
    r.peak_mib = std::max(ru.ru_maxrss / 1024.0, r.peak_before_cached_mib);  // the reset lowered the kernel's
    const std::string refac = r.refactor < 0 ? "-" : fmt::format("{:.3f}", r.refactor);
    const std::string err = r.err < 0 ? "-" : fmt::format("{:.2f}", 255 * r.err);
    const std::string approx_err = r.approx_err < 0 ? "-" : fmt::format("{:.1f}", 255 * r.approx_err);
    const std::string field_err = r.line_field_err < 0 ? "-" : fmt::format("{:.0e}", r.line_field_err);
    const std::string rmbig_err = r.rmbig_err < 0 ? "-" : fmt::format("{:.1f}", 255 * r.rmbig_err);
    const std::string cpeak = r.cached_peak_mib < 0 ? "-" : fmt::format("{:.0f}", r.cached_peak_mib);
    std::printf(
        "%-16s %9d %8d | %6.2f %6.2f %6.2f %6.2f %6.2f %6.2f %6.2f | %6.2f %5.1f %6.1f %5.1f | %6.3f %6s | %6.1f %6.1f %6.1f %6.0f | "
        "%6.3f %6.3f %6s | %6.0f %7s %6.3f | %6.0f %6.3f %6.3f %6s | %6.3f %6.3f %6s | %7s | %8.0f %8.0f | %5s %5s %5s\n",
        k.name.c_str(), r.faces, r.vertices, r.t.curvature, r.t.descriptors, r.t.distances, r.t.valleys, r.t.field,
        r.t.weights, r.t.factor, r.preprocess, 1e6 * r.preprocess / r.faces, r.preprocess_cpu,
        1e6 * r.preprocess_cpu / r.faces, r.solve, refac.c_str(), 1000 * r.add,
        1000 * r.undo, 1000 * r.remove, 1000 * r.cut, r.solve60, r.exact60, approx_err.c_str(), 1000 * r.line, field_err.c_str(),
        r.line_solve, r.cache_mib, r.load, r.cached_solve, cpeak.c_str(), r.rmbig, r.rmbig_exact, rmbig_err.c_str(), err.c_str(), r.preprocess_peak_mib, r.peak_mib, paper_ratio(r.faces, r.preprocess, true).c_str(),
        paper_ratio(r.faces, r.solve, false).c_str(), paper_ratio(r.faces, r.add, false).c_str());
    std::printf("%-16s cpu s of each stage: curvature %.1f, descriptors %.1f, distances %.1f, valleys %.1f, field %.1f, "
                "weights %.1f, factorization %.1f, analysis wait %.1f\n",
                "", r.stage_cpu[0], r.stage_cpu[1], r.stage_cpu[2], r.stage_cpu[3], r.stage_cpu[4], r.stage_cpu[5],
                r.stage_cpu[6], r.stage_cpu[7]);
    std::printf("%-16s add, rm: medians of %d rounds, wall %.1f, %.1f ms, CPU %.1f, %.1f ms; rmbig: %d vertices erased, %s\n",
                "", repeat, 1000 * r.add, 1000 * r.remove, 1000 * r.add_cpu, 1000 * r.remove_cpu, r.points_big,
                r.rmbig_approx ? "approximate first answer" : "exact at once");
    std::printf("%-16s loo: the cut's leave-one-out corrections of the 10 strokes after the rebase (%d of them of a label "
                "drawn more than once, %d corrections): wall %.1f ms, CPU %.1f ms\n",
                "", r.loo_strokes, r.loo_corrections, 1000 * r.loo, 1000 * r.loo_cpu);
    if (r.line > 0)
      std::printf("%-16s line, lsolve: wall %.0f, %.0f ms, CPU %.0f, %.0f ms; refac: wall %.0f ms, CPU %.0f ms\n", "",
                  1000 * r.line, 1000 * r.line_solve, 1000 * r.line_cpu, 1000 * r.line_solve_cpu,
                  1000 * std::max(r.refactor, 0.0), 1000 * r.refactor_cpu);
    if (r.faces > 2000000)
      std::printf("%-16s resident MiB after each stage: mesh %.0f, curvature %.0f, descriptors %.0f, distances %.0f, "
                  "valleys %.0f, field %.0f, weights %.0f, factorization %.0f\n",
                  "", r.mesh_rss, r.stage_rss[0], r.stage_rss[1], r.stage_rss[2], r.stage_rss[3], r.stage_rss[4],
                  r.stage_rss[5], r.stage_rss[6]);
    std::fflush(stdout);
  }
  std::printf(
      "\n/face: preprocessing time per face; cpu: its CPU time (user + system, all threads: less noisy on a loaded\n"
      "machine). solve: the first solve after preprocessing (10 strokes; an update of the factorization done at the end of\n"
      "preprocessing, column factor); refac: the same solve with a new numeric factorization; add: one more stroke;\n"
      "undo: remove it again (a cached result); rm: remove another stroke (add and rm follow a rebase() at the\n"
      "10 strokes, done in idle time as the server does); cut: label_refinement's cut of the first solve's face labels\n"
      "(the session's solves skip it, as the server's; it runs when face labels are asked for); max err: largest color difference of solve, add and rm\n"
      "from from-scratch solves (also those of 10x60, lsolve and csolve). 10x60: the first solve of a session with 10\n"
      "strokes of 60 vertices (beyond an update: an approximate answer, ~err from the exact colors), exact: when its exact\n"
      "result is there (rebase, as the server's idle thread does). line: a hand-drawn feature line (field updated from\n"
      "its factorization, penalties, weights), fielderr: its field's largest difference from a global re-solve, lsolve:\n"
      "the next solve. cache: the preprocessing cache's file, load: a cached start, csolve: its first solve, cpeak: their\n"
      "peak resident set (the bench's own live memory included: the mesh, its strokes and colorings). rmbig: a\n"
      "700-vertex stroke erased (after a rebase at it and one small stroke), the first answer; rexact: its exact\n"
      "result (rebase); ~err: the first answer's distance to it. prepeak: the peak resident set of the process when\n"
      "preprocessing ended, peak: that of the whole row (session, cache file, its reloads and the from-scratch\n"
      "references). paper: Table 1 of Leifman & Tal 2012 (Matlab + C++, Core i5 laptop), paper\n"
      "time / ours (its online time against our solve and add).\n");
  return 0;
}
