// polychrome — internal: the numeric supernodal LLᵀ factorization of a CHOLMOD analysis with
// independent subtrees of the elimination tree in parallel. CHOLMOD 3 (SuiteSparse 5.12) runs its
// supernodes one after the other and leaves parallelism to BLAS, which only helps on the few large
// dense blocks near the root: at 6.4M faces its factorization used one of the two cores for most
// of its 16 s (README, "Speed, measured": "Preprocessing at 6.4M, session 6").
#pragma once

#include <cholmod.h>

namespace polychrome::numerics {

/// Whether the BLAS and LAPACK routines this needs (dgemm, dsyrk, dtrsm, dpotrf: those CHOLMOD is
/// linked with, found at run time) are there; without them supernodal_factorize() returns false.
bool supernodal_factorization_available();

/// Factorizes the symmetric matrix A (upper triangle in CSC, stype > 0, real, the pattern L was
/// analyzed for) into L, a supernodal LLᵀ factor with its numeric memory (CHOLMOD_REAL, is_super,
/// is_ll): the left-looking supernodal method of CHOLMOD's cholmod_super_numeric, with the same
/// layout and the same values up to rounding. Each supernode takes its descendants' updates in
/// ascending order, whichever thread runs it, so the result does not depend on the scheduling.
/// Independent subtrees run as TBB tasks; large dense blocks are split over tasks; BLAS runs
/// single-threaded meanwhile. Returns false (L's values undefined) when the routines are missing.
/// Sets *not_posdef to the first column (factor order) whose pivot is not positive, or to L->n.
bool supernodal_factorize(const cholmod_sparse* A, cholmod_factor* L, size_t* not_posdef);

}  // namespace polychrome::numerics
