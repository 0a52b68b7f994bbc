// polychrome — internal: the one home of CHOLMOD. A symmetric positive definite matrix whose
// nonzero pattern is fixed (an upper-triangular CSC pattern given once), analyzed once with a
// given or a METIS/AMD fill-reducing order, then factorized numerically (supernodal LLᵀ) as
// often as its values change. Used by the propagation system (propagation/label_propagation)
// and the feature-line field (field/feature_line_field), whose matrices share the pattern of the
// mesh's graph Laplacian.
#pragma once

#include <cholmod.h>

#include <functional>
#include <string>
#include <vector>

namespace polychrome::numerics {

/// How the analysis orders the columns.
enum class Ordering {
  Auto,   ///< CHOLMOD's default choice (AMD, METIS when AMD fills badly)
  Amd,    ///< approximate minimum degree
  Metis,  ///< nested dissection
  Given,  ///< a caller's permutation (e.g. a saved ordering(): skips the ordering step)
  /// A caller's permutation (e.g. geometric_nested_dissection()) that the analysis postorders
  /// (its elimination tree's postorder: the same fill, contiguous subtrees); ordering() returns
  /// the postordered one, which Given takes as it is.
  Suggested,
};

/// Throws InputError(where, what, ...) unless perm is a permutation of 0..n−1.
void check_permutation(const std::vector<int>& perm, int n, const std::string& where, const std::string& what);

/// A cholmod_common started with the project's settings: supernodal LLᵀ and relaxed supernode
/// amalgamation (CHOLMOD's defaults nrelax 4/16/48, zrelax 0.8/0.1/0.05 become 16/48/128 and
/// 0.9/0.3/0.1: larger dense blocks for BLAS at the cost of a few explicit zeros, a faster
/// numeric factorization of mesh Laplacians; README, "Speed"; above 1M columns SparseCholesky
/// keeps CHOLMOD's defaults: less memory). Not copyable or movable (CHOLMOD
/// objects keep pointers into it).
class CholmodContext {
 public:
  CholmodContext();
  ~CholmodContext();
  CholmodContext(const CholmodContext&) = delete;
  CholmodContext& operator=(const CholmodContext&) = delete;
  cholmod_common* get() { return &cc_; }
  const cholmod_common* get() const { return &cc_; }

 private:
  cholmod_common cc_{};
};

/// A fixed-pattern SPD matrix, its symbolic analysis and its numeric factor.
class SparseCholesky {
 public:
  /// n×n upper triangle in CSC form: column j holds rows col_rows[col_start[j] .. col_start[j+1])
  /// (sorted, all <= j, the diagonal included). The analysis runs here and, up to 768 MiB, the
  /// factor's numeric memory is allocated and touched up front (transparent huge pages): every
  /// factorization then reuses warm memory (on this VM a first touch during the factorization
  /// costs about as much as the factorization). A larger factor gets it the same way at its first
  /// factorize(): two such factors analyzed at once are not both resident before they are used. permutation: for Ordering::Given and Suggested, checked by check_permutation().
  /// where names the caller in error messages ("propagation/label_propagation").
  /// reserve_at_analysis_bytes: the largest numeric factor allocated at the analysis (tests pass
  /// 0 to take a small factor down the large factors' path).
  SparseCholesky(int n, const std::vector<int>& col_start, const std::vector<int>& col_rows, Ordering ordering,
                 const std::vector<int>& permutation, std::string where,
                 size_t reserve_at_analysis_bytes = kReserveAtAnalysisBytes);
  /// A factor whose numeric values take at most this many bytes gets them at the analysis (in the
  /// caller's background thread, overlapping other work); a larger one at its first factorize()
  /// (or fill_factor_values()), so that two large factors analyzed side by side (the field's and
  /// the propagation system's) are not both resident before either is needed (README, "Speed,
  /// measured": 6.4M faces).
  static constexpr size_t kReserveAtAnalysisBytes = size_t(768) << 20;
  ~SparseCholesky();
  SparseCholesky(const SparseCholesky&) = delete;
  SparseCholesky& operator=(const SparseCholesky&) = delete;

  int size() const { return n_; }
  /// The matrix values, one per pattern entry (in col_rows order): fill before factorize().
  double* values();
  const int* col_start() const;
  const int* col_rows() const;
  size_t num_entries() const;

  /// Numeric factorization of the current values. Throws SolverError when CHOLMOD fails or the
  /// matrix is not positive definite (an internal error: the callers build SPD systems).
  /// `system` names the matrix in the message ("the propagation matrix").
  void factorize(const char* system);
  /// factorize() by supernodal_factorize() (independent subtrees in parallel; the same factor up
  /// to rounding) when `parallel` and BLAS is found, else by CHOLMOD. factorize() takes the
  /// parallel one above kParallelFactorColumns columns: below, results are CHOLMOD's, bit for bit.
  void factorize_with(const char* system, bool parallel);
  static constexpr int kParallelFactorColumns = 1000000;
  bool factorized() const { return factorized_; }
  /// The numeric factor's values (supernodal L, xsize doubles) and their count, e.g. to save them.
  const double* factor_values() const { return static_cast<const double*>(factor_->x); }
  size_t factor_size() const { return factor_->xsize; }
  size_t num_supernodes() const { return factor_->nsuper; }
  /// Takes saved factor values (of this analysis: same order, same pattern) as the factorization
  /// of the current matrix instead of computing it (allocating the factor's numeric memory if the
  /// analysis did not). False (nothing changed) on a size mismatch.
  bool set_factor_values(const double* x, size_t count, size_t nsuper);
  /// The same, the values written by fill(dst) straight into the factor's own numeric memory
  /// (count doubles; e.g. read from a file into it: no second copy of the factor is resident).
  /// False (fill not called) on a size mismatch; an exception from fill leaves no factorization.
  bool fill_factor_values(size_t count, size_t nsuper, const std::function<void(double*)>& fill);
  /// X = A⁻¹ B, B and X dense column-major n × k.
  void solve(const double* B, int k, double* X);

  /// The fill-reducing order (#n: position → column) and its inverse (column → position).
  std::vector<int> ordering() const;
  const std::vector<int>& inverse_ordering() const { return iperm_; }
  /// The flops of one numeric factorization (from the analysis).
  double factorization_flops() const { return flops_; }
  /// The bytes of the factor's numeric values (from the analysis), resident once factorized.
  size_t numeric_bytes() const { return numeric_bytes_; }
  /// The supernodal LLᵀ factor after factorize() (for the supernodal kernels).
  const cholmod_factor* factor() const { return factor_; }

 private:
  void check(const char* what) const;
  /// Allocates the numeric values of the factor unless it has them, and touches them (zeros).
  void reserve_numeric(bool touch = true);
  std::string where_;
  int n_ = 0;
  CholmodContext context_;
  cholmod_sparse* A_ = nullptr;
  cholmod_factor* factor_ = nullptr;
  std::vector<int> iperm_;
  double flops_ = 0;
  size_t numeric_bytes_ = 0;
  bool factorized_ = false;
};

}  // namespace polychrome::numerics
