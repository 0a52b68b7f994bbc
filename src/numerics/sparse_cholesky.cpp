#include "sparse_cholesky.h"

#include <algorithm>
#include <cstring>

#include "../core/huge_pages.h"
#include "polychrome/error.h"
#include "supernodal_factorization.h"

namespace polychrome::numerics {

namespace {

// Relaxed supernode amalgamation (see CholmodContext).
constexpr size_t kRelaxColumns[3] = {16, 48, 128};
constexpr double kRelaxZeros[3] = {0.9, 0.3, 0.1};
/// Above this many columns CHOLMOD's own relaxation (4/16/48, 0.8/0.1/0.05): at 800K columns it
/// stores 347 instead of 566 MiB of factor (the explicit zeros of the wider amalgamation), ~1 GiB
/// less at 6.4M faces, where the factor is the largest part of a session (README, "Speed, measured").
constexpr int kTightRelaxColumns = 1000000;
constexpr size_t kTightRelaxColumnCounts[3] = {4, 16, 48};
constexpr double kTightRelaxZeros[3] = {0.8, 0.1, 0.05};

}  // namespace

void check_permutation(const std::vector<int>& perm, int n, const std::string& where, const std::string& what) {
  if (perm.size() != size_t(n))
    throw InputError(where, what, std::to_string(perm.size()) + " entries for " + std::to_string(n) + " vertices");
  std::vector<char> seen(n, 0);
  for (int v : perm) {
    if (v < 0 || v >= n || seen[v]) throw InputError(where, what, "not a permutation of the vertices");
    seen[v] = 1;
  }
}

CholmodContext::CholmodContext() {
  cholmod_start(&cc_);
  cc_.supernodal = CHOLMOD_SUPERNODAL;
  cc_.final_ll = true;
  for (int k = 0; k < 3; ++k) cc_.nrelax[k] = kRelaxColumns[k], cc_.zrelax[k] = kRelaxZeros[k];
}

CholmodContext::~CholmodContext() { cholmod_finish(&cc_); }

SparseCholesky::SparseCholesky(int n, const std::vector<int>& col_start, const std::vector<int>& col_rows,
                               Ordering ordering, const std::vector<int>& permutation, std::string where,
                               size_t reserve_at_analysis_bytes)
    : where_(std::move(where)), n_(n) {
  cholmod_common* cc = context_.get();
  if (n > kTightRelaxColumns)
    for (int k = 0; k < 3; ++k) cc->nrelax[k] = kTightRelaxColumnCounts[k], cc->zrelax[k] = kTightRelaxZeros[k];
  const bool given = ordering == Ordering::Given || ordering == Ordering::Suggested;
  if (given) {
    check_permutation(permutation, n, where_, "permutation");
    cc->nmethods = 1;
    cc->method[0].ordering = CHOLMOD_GIVEN;
    cc->postorder = ordering == Ordering::Suggested;  // a saved order is already postordered
  } else if (ordering != Ordering::Auto) {
    cc->nmethods = 1;
    cc->method[0].ordering = ordering == Ordering::Metis ? CHOLMOD_METIS : CHOLMOD_AMD;
    cc->postorder = true;
  }
  const size_t nnz = col_rows.size();
  A_ = cholmod_allocate_sparse(n, n, nnz, /*sorted*/ 1, /*packed*/ 1, /*stype*/ 1, CHOLMOD_REAL, cc);
  check("allocating the matrix");
  std::copy(col_start.begin(), col_start.end(), static_cast<int*>(A_->p));
  std::copy(col_rows.begin(), col_rows.end(), static_cast<int*>(A_->i));
  std::fill(static_cast<double*>(A_->x), static_cast<double*>(A_->x) + nnz, 1.0);  // unused by the analysis
  factor_ = given ? cholmod_analyze_p(A_, const_cast<int*>(permutation.data()), nullptr, 0, cc)
                                        : cholmod_analyze(A_, cc);
  check("the symbolic analysis");
  flops_ = cc->fl > 0 ? cc->fl : 1e300;
  iperm_.resize(n);
  const int* perm = static_cast<const int*>(factor_->Perm);
  for (int k = 0; k < n; ++k) iperm_[perm[k]] = k;
  numeric_bytes_ = factor_->xsize * sizeof(double);
  if (numeric_bytes_ <= reserve_at_analysis_bytes) reserve_numeric();
}

void SparseCholesky::reserve_numeric(bool touch) {
  if (factor_->xtype != CHOLMOD_PATTERN) return;
  cholmod_common* cc = context_.get();
  // The numeric memory, allocated as a supernodal LLᵀ factor and touched now.
  cholmod_change_factor(CHOLMOD_REAL, /*to_ll*/ true, /*to_super*/ true, /*to_packed*/ true, /*to_monotonic*/ true,
                        factor_, cc);
  check("allocating the factor");
  if (factor_->x && factor_->xsize > 0) {
    const size_t bytes = factor_->xsize * sizeof(double);
    detail::advise_huge_pages(factor_->x, bytes);
    if (touch) std::memset(factor_->x, 0, bytes);
  }
}

SparseCholesky::~SparseCholesky() {
  cholmod_common* cc = context_.get();
  if (factor_) cholmod_free_factor(&factor_, cc);
  if (A_) cholmod_free_sparse(&A_, cc);
}

double* SparseCholesky::values() {
  factorized_ = false;
  return static_cast<double*>(A_->x);
}
const int* SparseCholesky::col_start() const { return static_cast<const int*>(A_->p); }
const int* SparseCholesky::col_rows() const { return static_cast<const int*>(A_->i); }
size_t SparseCholesky::num_entries() const { return A_->nzmax; }

void SparseCholesky::check(const char* what) const {
  const int status = context_.get()->status;
  if (status < CHOLMOD_OK)
    throw SolverError(where_ + ": CHOLMOD failed in " + what + " (status " + std::to_string(status) +
                      ")");
}

void SparseCholesky::factorize(const char* system) {
  factorize_with(system, n_ > kParallelFactorColumns);
}

void SparseCholesky::factorize_with(const char* system, bool parallel) {
  factorized_ = false;
  // The parallel factorization writes every supernode's block itself: the first touch of fresh
  // factor memory is then spread over its tasks instead of a serial memset (at 6.4M faces 1.9 GB).
  const bool parallel_ok = parallel && supernodal_factorization_available();
  reserve_numeric(/*touch*/ !parallel_ok);
  size_t minor = 0;
  if (parallel_ok && factor_->is_super && supernodal_factorize(A_, factor_, &minor)) {
    factor_->minor = minor;
    if (minor < factor_->n)
      throw SolverError(where_ + ": " + system + " is not positive definite (column " + std::to_string(minor) + ")");
  } else {
    cholmod_factorize(A_, factor_, context_.get());
    check("the Cholesky factorization");
    if (context_.get()->status == CHOLMOD_NOT_POSDEF)
      throw SolverError(where_ + ": " + system + " is not positive definite (column " +
                        std::to_string(factor_->minor) + ")");
  }
  if (!factor_->is_super || !factor_->is_ll)
    throw SolverError(where_ + ": expected a supernodal LL' factorization");
  factorized_ = true;
}

bool SparseCholesky::set_factor_values(const double* x, size_t count, size_t nsuper) {
  return fill_factor_values(count, nsuper, [x, count](double* dst) { std::memcpy(dst, x, count * sizeof(double)); });
}

bool SparseCholesky::fill_factor_values(size_t count, size_t nsuper, const std::function<void(double*)>& fill) {
  // The analysis fixes the supernodal layout (xsize, nsuper) before any numeric memory exists.
  if (!factor_->is_super || count != factor_->xsize || nsuper != factor_->nsuper) return false;
  factorized_ = false;
  reserve_numeric(/*touch*/ false);  // fill() touches every value once
  if (!factor_->x || !factor_->is_ll || factor_->xsize != count) return false;
  fill(static_cast<double*>(factor_->x));
  factor_->minor = factor_->n;
  factorized_ = true;
  return true;
}

void SparseCholesky::solve(const double* B, int k, double* X) {
  cholmod_common* cc = context_.get();
  cholmod_dense* Bd = cholmod_allocate_dense(n_, k, n_, CHOLMOD_REAL, cc);
  check("allocating the right-hand sides");
  std::copy(B, B + size_t(n_) * k, static_cast<double*>(Bd->x));
  cholmod_dense* Xd = cholmod_solve(CHOLMOD_A, factor_, Bd, cc);
  cholmod_free_dense(&Bd, cc);
  if (!Xd) check("the triangular solves");
  if (!Xd) throw SolverError(where_ + ": the triangular solves failed (CHOLMOD)");
  const double* x = static_cast<const double*>(Xd->x);
  std::copy(x, x + size_t(n_) * k, X);
  cholmod_free_dense(&Xd, cc);
}

std::vector<int> SparseCholesky::ordering() const {
  const int* perm = static_cast<const int*>(factor_->Perm);
  return std::vector<int>(perm, perm + n_);
}

}  // namespace polychrome::numerics
