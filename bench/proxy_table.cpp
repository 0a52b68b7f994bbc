// polychrome_bench_proxy — the multiresolution path (src/multires) on scan-sized meshes.
//
// Nefertiti midpoint-subdivided to 1.6M and 6.4M faces (25.6M with --huge), each in its own
// child process: simplification to the proxy, the proxy's preprocessing, the transfer map, the
// first solve with 10 strokes (proxy solve + transfer to every input vertex + colors), the band
// re-solved at input resolution, then an added, undone and removed stroke through the proxy
// (what the app's session does per stroke), and the peak memory of the whole run (the mesh
// generation included: its resident size is printed too).
//
//   build/polychrome_bench_proxy                      1.6M and 6.4M rows, proxy of 400K faces
//   build/polychrome_bench_proxy --only nefertiti-x64 --proxy-faces 200000
//   build/polychrome_bench_proxy --huge --only nefertiti-x256   (25.6M faces; --proxy-faces 0: automatic)
//   build/polychrome_bench_proxy --session-only                 the second table alone
//   build/polychrome_bench_proxy --session-only --normal-priority-band   the band at normal priority (comparison)
//
// The second table measures the same strokes through the app's session (server::Session with
// proxy_faces, what `serve --proxy` runs), in its own child process per row: the time until the
// page can paint, each change's answer (the preview: proxy solve, transfer, colors), in wall and
// CPU time (user + system of all threads) with the load average beside it, and the time until
// the full-resolution version (the band) is published. Each measured change starts after the
// previous one's full-resolution answer, so that the idle thread's band does not run beside it.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include "polychrome/allocator.h"
#include "polychrome/io/read_mesh.h"
#include "polychrome/memory_budget.h"
#include "polychrome/multires/proxy_budget.h"
#include "polychrome/multires/proxy_colorizer.h"
#include "polychrome/scribbles.h"
#include "polychrome/topology.h"
#include "bench_support.h"
#ifdef POLYCHROME_BENCH_SESSION
#include <nlohmann/json.hpp>

#include "session.h"
#endif

using namespace polychrome;
using polychrome::bench::make_strokes;
using polychrome::bench::rss_mib;
namespace fs = std::filesystem;

namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

/// 1 → 4 midpoint subdivision (as polychrome_bench's), without a full topology: an edge's
/// midpoint is found through the lower endpoint's list of (higher endpoint, midpoint id).
Mesh subdivide(const Mesh& m) {
  const int nv = m.num_vertices();
  std::vector<int> offset(nv + 1, 0);
  for (const Tri& t : m.triangles)
    for (int k = 0; k < 3; ++k) ++offset[std::min(t[k], t[(k + 1) % 3]) + 1];
  for (int v = 0; v < nv; ++v) offset[v + 1] += offset[v];
  std::vector<std::pair<int, int>> slot(offset[nv], {-1, -1});  // (other endpoint, midpoint)
  std::vector<int> fill(offset.begin(), offset.end() - 1);
  std::vector<Vec3> p = m.positions;
  auto midpoint = [&](int a, int b) {
    if (a > b) std::swap(a, b);
    for (int i = offset[a]; i < fill[a]; ++i)
      if (slot[i].first == b) return slot[i].second;
    const int id = static_cast<int>(p.size());
    p.push_back(0.5 * (m.positions[a] + m.positions[b]));
    slot[fill[a]++] = {b, id};
    return id;
  };
  std::vector<Tri> t;
  t.reserve(4 * m.triangles.size());
  for (const Tri& a : m.triangles) {
    if (a[0] == a[1] || a[1] == a[2] || a[0] == a[2]) continue;  // degenerate
    const int m0 = midpoint(a[1], a[2]), m1 = midpoint(a[2], a[0]), m2 = midpoint(a[0], a[1]);
    t.push_back({a[0], m2, m1});
    t.push_back({a[1], m0, m2});
    t.push_back({a[2], m1, m0});
    t.push_back({m0, m1, m2});
  }
  return Mesh::from_triangles(std::move(p), std::move(t));
}

struct Row {
  int faces = 0, vertices = 0, proxy_faces = 0, band_vertices = 0, band_triangles = 0, rings = 0;
  double generate = 0, mesh_rss = 0, simplify = 0, preprocess = 0, transfer_map = 0;
  double first = 0, first_proxy = 0, first_transfer = 0, band_pre = 0, band_solve = 0;
  double add = 0, add_proxy = 0, undo = 0, remove = 0, peak_mib = 0;
};
static_assert(std::is_trivially_copyable_v<Row>);

void note(const char* stage) {
  std::fprintf(stderr, "  [%s: resident %.0f MiB]\n", stage, rss_mib());
}

Row measure(const std::string& path, int subdivisions, int proxy_faces) {
  Row r;
  double t0 = now();
  Mesh mesh = read_mesh(path);
  for (int i = 0; i < subdivisions; ++i) mesh = subdivide(mesh);
  r.generate = now() - t0;
  r.mesh_rss = rss_mib();
  r.faces = mesh.num_triangles();
  r.vertices = mesh.num_vertices();
  note("mesh");
  Constraints c10, c11, c10b;
  {
    const Topology topo = build_topology(mesh);
    const SurfaceLocator loc(mesh);
    Scribbles all = make_strokes(mesh, topo, 11, 7);
    Scribbles ten = all, other = all;
    ten.strokes.pop_back();
    other.strokes.erase(other.strokes.begin());
    c10 = scribble_constraints(mesh, topo, loc, ten);
    c11 = scribble_constraints(mesh, topo, loc, all);
    c10b = scribble_constraints(mesh, topo, loc, other);
    note("strokes located (topology + locator)");
  }
  ProxyPathOptions po;
  po.simplification.target_faces = proxy_faces > 0 ? proxy_faces : auto_proxy_faces(mesh, available_memory_bytes(), 4);
  if (po.simplification.target_faces <= 0) po.simplification.target_faces = 400000;
  ProxyColorizer pc(mesh, {}, po);
  note("proxy preprocessed, transfer map");
  const ProxyTimings& pt = pc.timings();
  r.proxy_faces = pc.proxy().mesh.num_triangles();
  r.simplify = pt.simplify;
  r.preprocess = pt.preprocess;
  r.transfer_map = pt.transfer_map;
  t0 = now();
  pc.solve(c10);
  r.first = now() - t0;
  r.first_proxy = pt.proxy_solve;
  r.first_transfer = pt.transfer;
  note("first solve");
  pc.refine();
  note("band");
  r.band_pre = pt.band_preprocess;
  r.band_solve = pt.band_solve;
  r.band_vertices = pc.band_stats().band_vertices;
  r.band_triangles = pc.band_stats().context_triangles;
  r.rings = pc.band_stats().rings;
  pc.proxy_colorizer().rebase();  // idle time after the first solve, as the server does
  // Per stroke, what the app shows: vertex colors at input resolution (face labels are for exports).
  t0 = now();
  pc.solve(c11, false);
  r.add = now() - t0;
  r.add_proxy = pt.proxy_solve;
  t0 = now();
  pc.solve(c10, false);
  r.undo = now() - t0;
  pc.solve(c11, false);
  t0 = now();
  pc.solve(c10b, false);
  r.remove = now() - t0;
  return r;
}

double cpu_seconds() {
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_utime.tv_sec + ru.ru_stime.tv_sec + 1e-6 * (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

double load_average() {
  double l = -1;
  if (FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &l) != 1) l = -1;
    std::fclose(f);
  }
  return l;
}

struct SessionRow {
  int faces = 0, proxy_faces = 0, band_vertices = 0;
  double ready = 0, first = 0, first_cpu = 0, first_full = 0;
  double add = 0, add_cpu = 0, add_proxy = 0, add_transfer = 0, add_full = 0, undo = 0, undo_cpu = 0, remove = 0, remove_cpu = 0;
  double busy_add = 0, busy_add_cpu = 0, busy_remove = 0, busy_remove_cpu = 0;  // while the band runs
  double line = 0, line_cpu = 0, line_full = 0;  // a hand-drawn feature line added
  double load = 0, peak_mib = 0;
};
static_assert(std::is_trivially_copyable_v<SessionRow>);

#ifdef POLYCHROME_BENCH_SESSION
SessionRow measure_session(const std::string& path, int subdivisions, int proxy_faces, bool idle_band) {
  SessionRow r;
  Mesh mesh = read_mesh(path);
  for (int i = 0; i < subdivisions; ++i) mesh = subdivide(mesh);
  r.faces = mesh.num_triangles();
  Scribbles ten, eleven, other, lined;
  {
    const Topology topo = build_topology(mesh);
    eleven = make_strokes(mesh, topo, 11, 7);
    ten = eleven, other = eleven;
    ten.strokes.pop_back();
    other.strokes.erase(other.strokes.begin());
    lined = eleven;  // + a hand-drawn feature line: a walk of 5% of the diagonal (as polychrome_bench's)
    lined.feature_lines.push_back({make_strokes(mesh, topo, 1, 99).strokes[0].points});
  }
  server::SessionOptions so;
  so.mesh_name = "bench";
  so.idle_band = idle_band;
  so.proxy_faces = proxy_faces > 0 ? proxy_faces : auto_proxy_faces(mesh, available_memory_bytes(), 4);
  if (so.proxy_faces <= 0) so.proxy_faces = 400000;
  server::Session session(std::move(mesh), {}, so);
  double t0 = now();
  session.start();
  if (!session.wait_ready(3600)) throw std::runtime_error("the session's preprocessing failed");
  r.ready = now() - t0;
  const auto proxy_info = [&session](const char* key) {
    const nlohmann::json st = nlohmann::json::parse(session.status_json());
    return st["proxy"].contains(key) ? st["proxy"][key].get<double>() : 0.0;
  };
  r.proxy_faces = static_cast<int>(proxy_info("faces"));
  // One change, timed in wall and CPU; then the wait for its full-resolution version.
  auto change = [&](const Scribbles& s, double& wall, double& cpu, double* full) {
    if (!session.wait_full_resolution(3600)) throw std::runtime_error("no full-resolution answer");
    const double c0 = cpu_seconds(), w0 = now();
    session.set_scribbles(s);
    wall = now() - w0;
    cpu = cpu_seconds() - c0;
    if (full) {
      if (!session.wait_full_resolution(3600)) throw std::runtime_error("no full-resolution answer");
      *full = now() - w0;
    }
  };
  r.load = load_average();
  change(ten, r.first, r.first_cpu, &r.first_full);
  change(eleven, r.add, r.add_cpu, &r.add_full);
  r.add_proxy = proxy_info("proxy_solve");
  r.add_transfer = proxy_info("transfer");
  r.band_vertices = static_cast<int>(proxy_info("band_vertices"));
  change(ten, r.undo, r.undo_cpu, nullptr);
  change(eleven, r.undo, r.undo_cpu, nullptr);  // back to 11 strokes; the undo row is the next one
  change(ten, r.undo, r.undo_cpu, nullptr);
  change(eleven, r.remove, r.remove_cpu, nullptr);
  change(other, r.remove, r.remove_cpu, nullptr);
  // The user's case: the next stroke comes while the previous change's band runs (0.5 s after it).
  // Mean of 3 added and 3 removed strokes.
  auto busy = [&](const Scribbles& before, const Scribbles& s, double& wall, double& cpu) {
    for (int i = 0; i < 3; ++i) {
      double w = 0, c = 0;
      if (!session.wait_full_resolution(3600)) throw std::runtime_error("no full-resolution answer");
      session.set_scribbles(before);
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
      const double c0 = cpu_seconds(), w0 = now();
      session.set_scribbles(s);
      w = now() - w0;
      c = cpu_seconds() - c0;
      wall += w / 3, cpu += c / 3;
    }
  };
  busy(ten, eleven, r.busy_add, r.busy_add_cpu);
  busy(eleven, other, r.busy_remove, r.busy_remove_cpu);
  double unused = 0, unused_cpu = 0;
  change(eleven, unused, unused_cpu, nullptr);
  change(lined, r.line, r.line_cpu, &r.line_full);
  r.load = 0.5 * (r.load + load_average());
  if (std::getenv("POLYCHROME_BENCH_PROFILE")) {  // a loop of changes to attach a profiler to
    std::fprintf(stderr, "profiling loop: pid %d\n", int(getpid()));
    for (int i = 0; i < 40; ++i) session.set_scribbles(i % 2 ? ten : eleven);
  }
  session.wait_full_resolution(3600);
  return r;
}
#endif

/// Runs f() in a child process (each row's memory its own); false when it failed.
template <class Result, class F>
bool in_child(const char* name, F f, Result& r, double& peak_mib) {
  int pipefd[2];
  if (pipe(pipefd) != 0) return false;
  const pid_t pid = fork();
  if (pid == 0) {
    close(pipefd[0]);
    Result x;
    try {
      x = f();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s\n", name, e.what());
      _exit(1);
    }
    if (write(pipefd[1], &x, sizeof(Result)) != static_cast<ssize_t>(sizeof(Result))) _exit(1);
    _exit(0);
  }
  close(pipefd[1]);
  const ssize_t got = read(pipefd[0], &r, sizeof(Result));
  close(pipefd[0]);
  int status = 0;
  struct rusage ru {};
  wait4(pid, &status, 0, &ru);
  peak_mib = ru.ru_maxrss / 1024.0;
  return got == static_cast<ssize_t>(sizeof(Result)) && WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  keep_freed_memory();
  bool huge = false;
  std::string only;
  int proxy_faces = 400000;
  bool session_only = false, no_session = false, idle_band = true;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--huge")) huge = true;
    else if (!std::strcmp(argv[i], "--only") && i + 1 < argc) only = argv[++i];
    else if (!std::strcmp(argv[i], "--proxy-faces") && i + 1 < argc) proxy_faces = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--session-only")) session_only = true;
    else if (!std::strcmp(argv[i], "--no-session")) no_session = true;
    else if (!std::strcmp(argv[i], "--normal-priority-band")) idle_band = false;
    else {
      std::fprintf(stderr, "usage: polychrome_bench_proxy [--only NAME] [--proxy-faces N (0: automatic)] [--huge] [--session-only | --no-session] [--normal-priority-band]\n");
      return 2;
    }
  }
  const fs::path data = fs::path(POLYCHROME_SHARED_DIR) / "data" / "meshes";
  if (!fs::exists(data)) {
    std::printf("../shared/data/meshes is absent: skipping the benchmark\n");
    return 0;
  }
  struct Case {
    const char* name;
    int subdiv;
    bool huge;
  };
  const Case cases[] = {{"nefertiti-x16", 2, false}, {"nefertiti-x64", 3, false}, {"nefertiti-x256", 4, true}};
  if (!session_only) {
    std::printf("%-15s %9s %8s | %6s %6s | %8s %6s %6s %6s | %6s %6s %6s | %7s %6s %6s | %6s %6s %6s %6s | %6s\n", "mesh",
                "faces", "verts", "gen", "genMiB", "proxy", "simpl", "prep", "map", "first", "proxy", "xfer", "band V", "bprep",
                "bsolve", "add", "proxy", "undo", "rm", "peak");
    std::printf("%-15s %9s %8s | %6s %6s | %8s %6s %6s %6s | %6s %6s %6s | %7s %6s %6s | %6s %6s %6s %6s | %6s\n", "", "", "",
                "s", "MiB", "faces", "s", "s", "s", "s", "s", "s", "", "s", "s", "ms", "ms", "ms", "ms", "MiB");
    for (const Case& k : cases) {
      if (k.huge && !huge) continue;
      if (!only.empty() && only != k.name) continue;
      Row r;
      double peak = 0;
      if (!in_child(k.name, [&] { return measure((data / "nefertiti.obj").string(), k.subdiv, proxy_faces); }, r, peak)) {
        std::printf("%-15s failed\n", k.name);
        continue;
      }
      r.peak_mib = peak;
      std::printf("%-15s %9d %8d | %6.1f %6.0f | %8d %6.1f %6.1f %6.1f | %6.2f %6.2f %6.2f | %7d %6.1f %6.2f | %6.1f %6.1f %6.1f %6.1f | %6.0f\n",
                  k.name, r.faces, r.vertices, r.generate, r.mesh_rss, r.proxy_faces, r.simplify, r.preprocess, r.transfer_map,
                  r.first, r.first_proxy, r.first_transfer, r.band_vertices, r.band_pre, r.band_solve, 1000 * r.add,
                  1000 * r.add_proxy, 1000 * r.undo, 1000 * r.remove, r.peak_mib);
      std::fflush(stdout);
    }
  }
#ifdef POLYCHROME_BENCH_SESSION
  if (!no_session) {
    std::printf("\nthrough the app's session (server::Session, serve --proxy): wall ms / CPU ms, load = 1-min load average\n");
    std::printf("%-15s %9s %8s | %6s | %13s %6s | %13s %6s %6s %6s | %13s %13s | %13s %13s | %5s %6s\n", "mesh", "faces",
                "proxy", "ready", "first", "full", "add", "proxy", "xfer", "full", "undo", "rm", "add (band)", "rm (band)",
                "load", "peak");
    std::printf("%-15s %9s %8s | %6s | %13s %6s | %13s %6s %6s %6s | %13s %13s | %13s %13s | %5s %6s\n", "", "", "faces",
                "s", "ms wall/cpu", "s", "ms wall/cpu", "ms", "ms", "s", "ms wall/cpu", "ms wall/cpu", "ms wall/cpu",
                "ms wall/cpu", "", "MiB");
    for (const Case& k : cases) {
      if (k.huge && !huge) continue;
      if (!only.empty() && only != k.name) continue;
      SessionRow r;
      double peak = 0;
      if (!in_child(k.name, [&] { return measure_session((data / "nefertiti.obj").string(), k.subdiv, proxy_faces, idle_band); }, r,
                    peak)) {
        std::printf("%-15s failed\n", k.name);
        continue;
      }
      auto wc = [](double w, double c) {
        static char buf[6][32];
        static int i = 0;
        i = (i + 1) % 6;
        std::snprintf(buf[i], sizeof buf[i], "%6.0f/%-6.0f", 1000 * w, 1000 * c);
        return buf[i];
      };
      std::printf("%-15s %9d %8d | %6.1f | %13s %6.1f | %13s %6.0f %6.0f %6.1f | %13s %13s | %13s %13s | %5.1f %6.0f\n",
                  k.name, r.faces, r.proxy_faces, r.ready, wc(r.first, r.first_cpu), r.first_full, wc(r.add, r.add_cpu),
                  1000 * r.add_proxy, 1000 * r.add_transfer, r.add_full, wc(r.undo, r.undo_cpu), wc(r.remove, r.remove_cpu),
                  wc(r.busy_add, r.busy_add_cpu), wc(r.busy_remove, r.busy_remove_cpu), r.load, peak);
      std::printf("%-15s feature line added: %s ms wall/cpu, its full resolution %.1f s\n", k.name, wc(r.line, r.line_cpu),
                  r.line_full);
      std::fflush(stdout);
    }
  }
#endif
  std::printf(
      "\ngen: reading + subdividing the mesh, genMiB its resident size; proxy: the proxy's triangles; simpl: meshopt_simplify\n"
      "(+ components); prep: the proxy's preprocessing; map: the transfer map (closest proxy point of every vertex); first:\n"
      "the first solve with 10 strokes (proxy solve + transfer + colors at input resolution), proxy and xfer its parts;\n"
      "band V: vertices re-solved at input resolution, bprep the band sub-mesh's preprocessing, bsolve its solve; add:\n"
      "one more stroke through the proxy, vertex colors at input resolution (proxy: the proxy solve in it), undo:\n"
      "remove it again, rm: remove another stroke; peak: the whole run's peak resident memory (generation included).\n"
      "Session table: ready: until the page can paint (proxy preprocessed, stroke location built); first, add, undo, rm:\n"
      "Session::set_scribbles (the PUT's work: strokes located, proxy solve, transfer, colors; add's proxy and xfer: the\n"
      "proxy's update and the transfer with colors and face labels, wall), full: until the band's\n"
      "full-resolution version is published (from the change); add (band), rm (band): the same changes 0.5 s after\n"
      "the previous one, while its band runs (mean of 3; the band at nice 10 unless --normal-priority-band).\n");
  return 0;
}
