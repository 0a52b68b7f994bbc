#include "supernodal_factorization.h"

#include <dlfcn.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <vector>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_for_each.h>

namespace polychrome::numerics {

namespace {

// BLAS and LAPACK (Fortran interface), looked up at run time in the libraries CHOLMOD is linked
// with: the project's link line and its exported CMake package stay as they are.
using Dgemm = void(const char*, const char*, const int*, const int*, const int*, const double*, const double*, const int*,
                   const double*, const int*, const double*, double*, const int*);
using Dsyrk = void(const char*, const char*, const int*, const int*, const double*, const double*, const int*,
                   const double*, double*, const int*);
using Dtrsm = void(const char*, const char*, const char*, const char*, const int*, const int*, const double*,
                   const double*, const int*, double*, const int*);
using Dpotrf = void(const char*, const int*, double*, const int*, int*);
using SetThreads = void(int);
using GetThreads = int();

struct Blas {
  Dgemm* dgemm = nullptr;
  Dsyrk* dsyrk = nullptr;
  Dtrsm* dtrsm = nullptr;
  Dpotrf* dpotrf = nullptr;
  SetThreads* set_threads = nullptr;  // OpenBLAS only
  GetThreads* get_threads = nullptr;
  bool ok() const { return dgemm && dsyrk && dtrsm && dpotrf; }
};

const Blas& blas() {
  static const Blas b = [] {
    Blas x;
    x.dgemm = reinterpret_cast<Dgemm*>(dlsym(RTLD_DEFAULT, "dgemm_"));
    x.dsyrk = reinterpret_cast<Dsyrk*>(dlsym(RTLD_DEFAULT, "dsyrk_"));
    x.dtrsm = reinterpret_cast<Dtrsm*>(dlsym(RTLD_DEFAULT, "dtrsm_"));
    x.dpotrf = reinterpret_cast<Dpotrf*>(dlsym(RTLD_DEFAULT, "dpotrf_"));
    x.set_threads = reinterpret_cast<SetThreads*>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
    x.get_threads = reinterpret_cast<GetThreads*>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
    return x;
  }();
  return b;
}

/// OpenBLAS single-threaded while the tree's tasks call it (two pools on two cores fight).
struct SingleThreadedBlas {
  int before = 0;
  SingleThreadedBlas() {
    const Blas& b = blas();
    if (b.set_threads && b.get_threads) before = b.get_threads(), b.set_threads(1);
  }
  ~SingleThreadedBlas() {
    if (before > 0) blas().set_threads(before);
  }
};

/// A subtree whose work is below this fraction of the whole runs as one serial task.
constexpr double kTaskFraction = 1.0 / 64;
/// Dense operations above this many flops are split into row blocks of kRowBlock rows, run as tasks.
constexpr double kSplitFlops = 4e6;
constexpr int kRowBlock = 192;

struct Workspace {
  std::vector<int> map;     // row → its position in the current supernode's rows
  std::vector<double> c;    // an update block
  std::vector<int> members; // a serial task's supernodes
};

class Factorization {
 public:
  Factorization(const cholmod_sparse* A, cholmod_factor* L) : A_(A), L_(L), n_(static_cast<int>(L->n)) {
    super_ = static_cast<const int*>(L->super);
    pi_ = static_cast<const int*>(L->pi);
    px_ = static_cast<const int*>(L->px);
    s_ = static_cast<const int*>(L->s);
    x_ = static_cast<double*>(L->x);
    nsuper_ = static_cast<int>(L->nsuper);
  }

  size_t run() {
    permute_matrix();
    build_tree();
    build_updates();
    schedule();
    return failed_.load() < n_ ? static_cast<size_t>(failed_.load()) : L_->n;
  }

 private:
  /// C = P A Pᵀ, lower triangle by columns (the entries of A's upper triangle, moved).
  void permute_matrix() {
    const int* Ap = static_cast<const int*>(A_->p);
    const int* Ai = static_cast<const int*>(A_->i);
    const double* Ax = static_cast<const double*>(A_->x);
    const int* perm = static_cast<const int*>(L_->Perm);
    std::vector<int> iperm(n_);
    for (int k = 0; k < n_; ++k) iperm[perm[k]] = k;
    cp_.assign(n_ + 1, 0);
    for (int c = 0; c < n_; ++c)
      for (int p = Ap[c]; p < Ap[c + 1]; ++p) ++cp_[std::min(iperm[Ai[p]], iperm[c]) + 1];
    for (int j = 0; j < n_; ++j) cp_[j + 1] += cp_[j];
    ci_.resize(cp_[n_]);
    cx_.resize(cp_[n_]);
    std::vector<int> next(cp_.begin(), cp_.end() - 1);
    for (int c = 0; c < n_; ++c)
      for (int p = Ap[c]; p < Ap[c + 1]; ++p) {
        const int i = iperm[Ai[p]], j = iperm[c];
        const int q = next[std::min(i, j)]++;
        ci_[q] = std::max(i, j), cx_[q] = Ax[p];
      }
  }

  /// The supernodal elimination tree and each subtree's work (~ flops).
  void build_tree() {
    of_column_.resize(n_);
    for (int k = 0; k < nsuper_; ++k)
      for (int j = super_[k]; j < super_[k + 1]; ++j) of_column_[j] = k;
    parent_.assign(nsuper_, -1);
    work_.assign(nsuper_, 0.0);
    child_start_.assign(nsuper_ + 1, 0);
    for (int k = 0; k < nsuper_; ++k) {
      const int nscol = super_[k + 1] - super_[k], nsrow = pi_[k + 1] - pi_[k];
      if (nsrow > nscol) parent_[k] = of_column_[s_[pi_[k] + nscol]], ++child_start_[parent_[k] + 1];
      work_[k] += double(nscol) * nsrow * nsrow + nsrow;  // its factorization and the updates it sends
      if (parent_[k] >= 0) work_[parent_[k]] += work_[k];  // parents come after their children
    }
    for (int k = 0; k < nsuper_; ++k) child_start_[k + 1] += child_start_[k];
    children_.resize(child_start_[nsuper_]);
    std::vector<int> fill(child_start_.begin(), child_start_.end() - 1);
    for (int k = 0; k < nsuper_; ++k)
      if (parent_[k] >= 0) children_[fill[parent_[k]]++] = k;
  }

  /// For every supernode t, the descendants d whose rows reach t's columns (ascending d) and where
  /// those rows start in d's row list.
  void build_updates() {
    upd_start_.assign(nsuper_ + 1, 0);
    for (int d = 0; d < nsuper_; ++d) {
      const int nscol = super_[d + 1] - super_[d];
      int last = -1;
      for (int p = pi_[d] + nscol; p < pi_[d + 1]; ++p) {
        const int t = of_column_[s_[p]];
        if (t != last) ++upd_start_[t + 1], last = t;
      }
    }
    for (int t = 0; t < nsuper_; ++t) upd_start_[t + 1] += upd_start_[t];
    upd_d_.resize(upd_start_[nsuper_]);
    upd_p_.resize(upd_start_[nsuper_]);
    std::vector<int> fill(upd_start_.begin(), upd_start_.end() - 1);
    for (int d = 0; d < nsuper_; ++d) {
      const int nscol = super_[d + 1] - super_[d];
      int last = -1;
      for (int p = pi_[d] + nscol; p < pi_[d + 1]; ++p) {
        const int t = of_column_[s_[p]];
        if (t != last) {
          const int q = fill[t]++;
          upd_d_[q] = d, upd_p_[q] = p, last = t;
        }
      }
    }
  }

  /// Tasks: subtrees below kTaskFraction of the work run serially; every larger supernode is a
  /// task of its own, started when its children are done.
  void schedule() {
    double total = 0;
    for (int k = 0; k < nsuper_; ++k)
      if (parent_[k] < 0) total += work_[k];
    const double small = kTaskFraction * total;
    pending_ = std::vector<std::atomic<int>>(nsuper_);
    std::vector<int> ready;
    for (int k = 0; k < nsuper_; ++k) {
      const bool big = work_[k] > small;
      big_.push_back(big);
      if (big) {
        pending_[k].store(child_start_[k + 1] - child_start_[k]);
        if (child_start_[k + 1] == child_start_[k]) ready.push_back(k);
      } else if (parent_[k] < 0 || work_[parent_[k]] > small) {
        ready.push_back(k);  // the root of a serial subtree
      }
    }
    SingleThreadedBlas single;
    tbb::parallel_for_each(ready.begin(), ready.end(), [&](int root, tbb::feeder<int>& feeder) {
      Workspace& w = workspace_.local();
      if (w.map.size() != size_t(n_)) w.map.assign(n_, 0);
      if (big_[root]) {
        factor_supernode(root, w, true);
      } else {
        w.members.clear();
        w.members.push_back(root);
        for (size_t i = 0; i < w.members.size(); ++i)
          for (int c = child_start_[w.members[i]]; c < child_start_[w.members[i] + 1]; ++c)
            w.members.push_back(children_[c]);
        std::sort(w.members.begin(), w.members.end());  // descendants first
        for (int k : w.members) factor_supernode(k, w, false);
      }
      const int p = parent_[root];
      if (p >= 0 && pending_[p].fetch_sub(1) == 1) feeder.add(p);
    });
  }

  /// Rows [0, m) of the block below as tasks of kRowBlock rows when it is worth it.
  template <class F>
  static void row_blocks(int m, double flops, bool split, F&& f) {
    if (!split || flops < kSplitFlops || m <= kRowBlock) return f(0, m);
    const int nb = (m + kRowBlock - 1) / kRowBlock;
    tbb::parallel_for(tbb::blocked_range<int>(0, nb, 1), [&](const tbb::blocked_range<int>& r) {
      for (int b = r.begin(); b < r.end(); ++b) f(b * kRowBlock, std::min(m, (b + 1) * kRowBlock) - b * kRowBlock);
    }, tbb::simple_partitioner());
  }

  void factor_supernode(int s, Workspace& w, bool split) {
    if (failed_.load(std::memory_order_relaxed) < n_) return;  // not positive definite: stop
    const Blas& b = blas();
    const int k1 = super_[s], k2 = super_[s + 1], nscol = k2 - k1;
    const int psi = pi_[s], nsrow = pi_[s + 1] - psi;
    double* Ls = x_ + px_[s];
    std::fill(Ls, Ls + size_t(nsrow) * nscol, 0.0);
    int* map = w.map.data();
    for (int i = 0; i < nsrow; ++i) map[s_[psi + i]] = i;
    for (int j = k1; j < k2; ++j) {
      double* col = Ls + size_t(j - k1) * nsrow;
      for (int p = cp_[j]; p < cp_[j + 1]; ++p) col[map[ci_[p]]] += cx_[p];
    }
    const double one = 1, zero = 0;
    for (int u = upd_start_[s]; u < upd_start_[s + 1]; ++u) {
      const int d = upd_d_[u], p1 = upd_p_[u];
      const int pdi = pi_[d], pend = pi_[d + 1], ndrow = pend - pdi, ndcol = super_[d + 1] - super_[d];
      int p2 = p1;
      while (p2 < pend && s_[p2] < k2) ++p2;
      const int ndrow1 = p2 - p1, ndrow2 = pend - p1, ndrow3 = ndrow2 - ndrow1;
      const double* Ld = x_ + px_[d] + (p1 - pdi);  // rows p1.. of d, ld = ndrow
      if (w.c.size() < size_t(ndrow2) * ndrow1) w.c.resize(size_t(ndrow2) * ndrow1);
      double* C = w.c.data();
      b.dsyrk("L", "N", &ndrow1, &ndcol, &one, Ld, &ndrow, &zero, C, &ndrow2);
      if (ndrow3 > 0)
        row_blocks(ndrow3, 2.0 * ndrow3 * ndrow1 * ndcol, split, [&](int r0, int m) {
          b.dgemm("N", "T", &m, &ndrow1, &ndcol, &one, Ld + ndrow1 + r0, &ndrow, Ld, &ndrow, &zero, C + ndrow1 + r0,
                  &ndrow2);
        });
      for (int jj = 0; jj < ndrow1; ++jj) {
        double* dst = Ls + size_t(s_[p1 + jj] - k1) * nsrow;
        const double* src = C + size_t(jj) * ndrow2;
        for (int ii = jj; ii < ndrow2; ++ii) dst[map[s_[p1 + ii]]] -= src[ii];
      }
    }
    int info = 0;
    b.dpotrf("L", &nscol, Ls, &nsrow, &info);
    if (info != 0) {
      int expected = n_;
      const int column = info > 0 ? k1 + info - 1 : k1;
      while (column < expected && !failed_.compare_exchange_weak(expected, column)) {
      }
      return;
    }
    const int nb = nsrow - nscol;
    if (nb > 0)
      row_blocks(nb, double(nb) * nscol * nscol, split, [&](int r0, int m) {
        b.dtrsm("R", "L", "T", "N", &m, &nscol, &one, Ls, &nsrow, Ls + nscol + r0, &nsrow);
      });
  }

  const cholmod_sparse* A_;
  cholmod_factor* L_;
  int n_ = 0, nsuper_ = 0;
  const int *super_ = nullptr, *pi_ = nullptr, *px_ = nullptr, *s_ = nullptr;
  double* x_ = nullptr;
  std::vector<int> cp_, ci_;
  std::vector<double> cx_;
  std::vector<int> of_column_, parent_, child_start_, children_, upd_start_, upd_d_, upd_p_;
  std::vector<double> work_;
  std::vector<char> big_;
  std::vector<std::atomic<int>> pending_;
  std::atomic<int> failed_{0};
  tbb::enumerable_thread_specific<Workspace> workspace_;

 public:
  void reset_failure() { failed_.store(n_); }
};

}  // namespace

bool supernodal_factorization_available() { return blas().ok(); }

bool supernodal_factorize(const cholmod_sparse* A, cholmod_factor* L, size_t* not_posdef) {
  if (!blas().ok() || !L->is_super || !L->is_ll || L->xtype != CHOLMOD_REAL || !L->x || A->stype <= 0 ||
      A->xtype != CHOLMOD_REAL || A->itype != CHOLMOD_INT || L->itype != CHOLMOD_INT || !A->packed || !A->sorted)
    return false;
  Factorization f(A, L);
  f.reset_failure();
  *not_posdef = f.run();
  return true;
}

}  // namespace polychrome::numerics
