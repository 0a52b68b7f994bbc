// polychrome_bench_ordering — fill-reducing orders of the propagation system (the mesh's graph
// Laplacian, one unknown per vertex) compared on Nefertiti midpoint-subdivided to 400K, 1.6M and
// 6.4M faces: the order's CPU time, the symbolic analysis's, nnz(L), the factor's numeric memory
// and flops, and (--factorize) one numeric factorization's wall and CPU time.
//
//   build/polychrome_bench_ordering                               every size, every order
//   build/polychrome_bench_ordering --only nefertiti-x64 --factorize
//   build/polychrome_bench_ordering --orders cholmod-metis,geometric
//   build/polychrome_bench_ordering --orders metis:niter=1+ctype=rm+no2hop=1   (METIS options)
//
// Orders: cholmod-metis (CHOLMOD's METIS: the propagation system's order below
// PropagationOptions::fast_metis_vertices), metis (METIS_NodeND on the graph, METIS's defaults),
// metis-fast (numerics/metis_ordering's fast settings: the order above that size), metis:SPEC
// (METIS options, see metis_order), nesdis[:SPEC] (CHOLMOD's nested dissection), geometric
// (numerics/geometric_dissection), geometric-longest (the bounding box's longest axis only),
// geometric-leafN (leaves of N vertices; 1: no AMD), amd. Times are CPU times (less sensitive to
// load than wall times, not immune to it).
#include <metis.h>
#include <time.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "../src/numerics/geometric_dissection.h"
#include "../src/numerics/metis_ordering.h"
#include "../src/numerics/sparse_cholesky.h"
#include "bench_support.h"
#include "polychrome/io/read_mesh.h"
#include "polychrome/topology.h"

using namespace polychrome;
namespace fs = std::filesystem;

namespace {

/// Calls f(key, value) for each "key=value" of a '+'-separated spec ("niter=1+ctype=rm"); parts
/// without '=' are skipped.
void for_each_setting(const std::string& spec, const std::function<void(const std::string&, const std::string&)>& f) {
  std::stringstream ss(spec);
  std::string kv;
  while (std::getline(ss, kv, '+')) {
    const size_t eq = kv.find('=');
    if (eq != std::string::npos) f(kv.substr(0, eq), kv.substr(eq + 1));
  }
}

double thread_cpu() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

double process_cpu() {
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_utime.tv_sec + ru.ru_stime.tv_sec + 1e-6 * (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

/// METIS_NodeND on the one-rings (its CSR graph) with METIS's default options changed by `spec`
/// ("niter=1,compress=0,ctype=rm,no2hop=1,nseps=1,ufactor=200,ccorder=1,pfactor=0"), the order
/// position → vertex.
std::vector<int> metis_order(const Topology& topo, const std::string& spec) {
  idx_t n = static_cast<idx_t>(topo.ring_offset.size() - 1);
  std::vector<idx_t> xadj(topo.ring_offset.begin(), topo.ring_offset.end());
  std::vector<idx_t> adj(topo.ring_vertex.begin(), topo.ring_vertex.end());
  std::vector<idx_t> perm(n), iperm(n);
  idx_t options[METIS_NOPTIONS];
  METIS_SetDefaultOptions(options);
  for_each_setting(spec, [&](const std::string& k, const std::string& v) {
    if (k == "niter") options[METIS_OPTION_NITER] = std::stoi(v);
    else if (k == "compress") options[METIS_OPTION_COMPRESS] = std::stoi(v);
    else if (k == "ctype") options[METIS_OPTION_CTYPE] = v == "rm" ? METIS_CTYPE_RM : METIS_CTYPE_SHEM;
    else if (k == "no2hop") options[METIS_OPTION_NO2HOP] = std::stoi(v);
    else if (k == "nseps") options[METIS_OPTION_NSEPS] = std::stoi(v);
    else if (k == "ufactor") options[METIS_OPTION_UFACTOR] = std::stoi(v);
    else if (k == "ccorder") options[METIS_OPTION_CCORDER] = std::stoi(v);
    else if (k == "pfactor") options[METIS_OPTION_PFACTOR] = std::stoi(v);
    else if (k == "rtype") options[METIS_OPTION_RTYPE] = v == "2" ? METIS_RTYPE_SEP2SIDED : METIS_RTYPE_SEP1SIDED;
    else throw std::runtime_error("unknown METIS option " + k);
  });
  if (METIS_NodeND(&n, xadj.data(), adj.data(), nullptr, options, perm.data(), iperm.data()) != METIS_OK)
    throw std::runtime_error("METIS_NodeND failed");
  return std::vector<int>(perm.begin(), perm.end());  // perm: position → vertex (METIS's manual)
}

struct Pattern {
  int n = 0;
  std::vector<int> col_start, col_rows;
};

/// The propagation system's pattern (label_propagation.cpp): column j holds its neighbours i < j and j.
Pattern pattern(const Topology& topo) {
  Pattern p;
  p.n = static_cast<int>(topo.ring_offset.size() - 1);
  p.col_start.assign(p.n + 1, 0);
  for (int j = 0; j < p.n; ++j) {
    p.col_start[j] = static_cast<int>(p.col_rows.size());
    for (int r = topo.ring_offset[j]; r < topo.ring_offset[j + 1] && topo.ring_vertex[r] < j; ++r)
      p.col_rows.push_back(topo.ring_vertex[r]);
    p.col_rows.push_back(j);
  }
  p.col_start[p.n] = static_cast<int>(p.col_rows.size());
  return p;
}

/// CHOLMOD's own nested dissection (cholmod_nested_dissection: METIS node bisections down to
/// parts of `small` vertices, then CAMD with the parts as constraints), spec "small=200+camd=1".
/// Returns the order's CPU (in the analysis), prints nothing.
struct NesdisResult {
  double cpu = 0, lnz = 0, flops = 0, bytes = 0;
};
NesdisResult nesdis(const Pattern& p, const std::string& spec) {
  numerics::CholmodContext context;
  cholmod_common* cc = context.get();
  cc->nmethods = 1;
  cc->method[0].ordering = CHOLMOD_NESDIS;
  cc->postorder = true;
  for_each_setting(spec, [&](const std::string& k, const std::string& v) {
    if (k == "small") cc->method[0].nd_small = std::stoi(v);
    else if (k == "camd") cc->method[0].nd_camd = std::stoi(v);
    else if (k == "compress") cc->method[0].nd_compress = std::stoi(v);
    else if (k == "oksep") cc->method[0].nd_oksep = std::stod(v);
    else throw std::runtime_error("unknown nesdis option " + k);
  });
  if (p.n > 1000000)
    for (int k = 0; k < 3; ++k) cc->nrelax[k] = (size_t[]){4, 16, 48}[k], cc->zrelax[k] = (double[]){0.8, 0.1, 0.05}[k];
  const size_t nnz = p.col_rows.size();
  cholmod_sparse* A = cholmod_allocate_sparse(p.n, p.n, nnz, 1, 1, 1, CHOLMOD_PATTERN, cc);
  std::copy(p.col_start.begin(), p.col_start.end(), static_cast<int*>(A->p));
  std::copy(p.col_rows.begin(), p.col_rows.end(), static_cast<int*>(A->i));
  const double c0 = thread_cpu();
  cholmod_factor* L = cholmod_analyze(A, cc);
  NesdisResult r;
  r.cpu = thread_cpu() - c0;
  r.lnz = cc->lnz, r.flops = cc->fl;
  r.bytes = L ? L->xsize * 8.0 : 0;
  cholmod_free_factor(&L, cc);
  cholmod_free_sparse(&A, cc);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  std::string only, orders = "cholmod-metis,metis,metis-fast,geometric,geometric-longest,geometric-leaf1,amd";
  bool factorize = false;
  int repeat = 1;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--only") && i + 1 < argc) only = argv[++i];
    else if (!std::strcmp(argv[i], "--orders") && i + 1 < argc) orders = argv[++i];
    else if (!std::strcmp(argv[i], "--factorize")) factorize = true;
    else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc) repeat = std::max(1, std::atoi(argv[++i]));
    else {
      std::fprintf(stderr, "usage: polychrome_bench_ordering [--only NAME] [--orders a,b,...] [--factorize] [--repeat N (the least CPU time of N)]\n");
      return 2;
    }
  }
  const fs::path data = fs::path(POLYCHROME_SHARED_DIR) / "data" / "meshes";
  struct Size {
    const char* name;
    int subdiv;
  };
  const Size sizes[] = {{"nefertiti-x4", 1}, {"nefertiti-x16", 2}, {"nefertiti-x64", 3}};
  std::vector<std::string> names;
  {
    std::stringstream ss(orders);
    std::string o;
    while (std::getline(ss, o, ',')) names.push_back(o);
  }
  std::printf("| mesh | faces | order | order CPU s | analysis CPU s | total CPU s | nnz(L) M | factor MiB | flops G |%s\n",
              factorize ? " factorize wall s | factorize CPU s |" : "");
  std::printf("|---|---|---|---|---|---|---|---|---|%s\n", factorize ? "---|---|" : "");
  for (const Size& sz : sizes) {
    if (!only.empty() && only != sz.name) continue;
    Mesh mesh = read_mesh((data / "nefertiti.obj").string());
    for (int i = 0; i < sz.subdiv; ++i) mesh = bench::subdivide(mesh);
    const Topology topo = build_topology(mesh);
    const Pattern p = pattern(topo);
    for (const std::string& name : names) {
      if (name.rfind("nesdis", 0) == 0) {
        const NesdisResult r = nesdis(p, name.size() > 7 ? name.substr(7) : "");
        std::printf("| %s | %d | %s | (in analysis) | %.2f | %.2f | %.1f | %.0f | %.1f |\n", sz.name, mesh.num_triangles(),
                    name.c_str(), r.cpu, r.cpu, r.lnz / 1e6, r.bytes / 1048576.0, r.flops / 1e9);
        std::fflush(stdout);
        continue;
      }
      for (int rep = 0; rep < repeat; ++rep) {
        const double c0 = thread_cpu();
        std::vector<int> perm;
        numerics::Ordering ordering = numerics::Ordering::Suggested;
        if (name == "cholmod-metis") ordering = numerics::Ordering::Metis;
        else if (name == "amd") ordering = numerics::Ordering::Amd;
        else if (name == "metis") perm = metis_order(topo, "");
        else if (name == "metis-fast")  // the propagation system's order above 1M vertices
          perm = numerics::metis_ordering(topo.ring_offset, topo.ring_vertex, numerics::MetisOrderingOptions::fast());
        else if (name.rfind("metis:", 0) == 0) perm = metis_order(topo, name.substr(6));
        else if (name.rfind("geometric", 0) == 0) {
          numerics::GeometricDissectionOptions go;
          if (name == "geometric-longest") go.best_axis = false;
          else if (name == "geometric-leaf1") go.leaf_size = 1;
          else if (name.rfind("geometric-leaf", 0) == 0) go.leaf_size = std::stoi(name.substr(14));
          else if (name != "geometric") continue;
          perm = numerics::geometric_nested_dissection(mesh.positions, topo.ring_offset, topo.ring_vertex, go);
        } else {
          std::fprintf(stderr, "unknown order %s\n", name.c_str());
          return 2;
        }
        const double c1 = thread_cpu();
        numerics::SparseCholesky chol(p.n, p.col_start, p.col_rows, ordering, perm, "bench", /*reserve*/ 0);
        const double c2 = thread_cpu();
        const cholmod_factor* L = chol.factor();
        // nnz(L): the columns' counts from the analysis (before the supernodes' explicit zeros).
        double lnz = 0;
        {
          const int* super = static_cast<const int*>(L->super);
          const int* pi = static_cast<const int*>(L->pi);
          for (size_t k = 0; k < L->nsuper; ++k) {
            const double nscol = super[k + 1] - super[k], nsrow = pi[k + 1] - pi[k];
            lnz += nscol * nsrow - nscol * (nscol - 1) / 2;
          }
        }
        const bool order_in_analysis = ordering != numerics::Ordering::Suggested;
        std::printf("| %s | %d | %s | %s | %.2f | %.2f | %.1f | %.0f | %.1f |", sz.name, mesh.num_triangles(), name.c_str(),
                    order_in_analysis ? "(in analysis)" : std::to_string(c1 - c0).substr(0, 5).c_str(), c2 - c1, c2 - c0,
                    lnz / 1e6, chol.numeric_bytes() / 1048576.0, chol.factorization_flops() / 1e9);
        if (factorize) {
          // The Laplacian of the one-rings (unit weights) + 1e-3·I: the values do not change the work.
          double* x = chol.values();
          for (int j = 0; j < p.n; ++j)
            for (int q = p.col_start[j]; q < p.col_start[j + 1]; ++q)
              x[q] = p.col_rows[q] == j ? topo.degree(j) + 1e-3 : -1.0;
          const double w0 = now(), pc0 = process_cpu();
          chol.factorize("the bench matrix");
          std::printf(" %.2f | %.2f |", now() - w0, process_cpu() - pc0);
        }
        std::printf("\n");
        std::fflush(stdout);
      }
    }
  }
  return 0;
}
