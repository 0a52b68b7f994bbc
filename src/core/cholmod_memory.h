// polychrome — internal: the numeric memory of a CHOLMOD factor, allocated and touched up front.
#pragma once

#include <cholmod.h>

namespace polychrome::detail {

/// Turns an analyzed (symbolic) factor into a supernodal LLᵀ one with its numeric memory
/// allocated, asks for transparent huge pages on it and touches every page. On this VM a first
/// touch during the factorization costs about as much as the factorization itself (0.82 s against
/// 0.43 s at 200K vertices); done here, every factorization reuses warm memory. Returns false when
/// CHOLMOD could not allocate (cc.status tells).
bool allocate_supernodal_factor(cholmod_factor* factor, cholmod_common& cc);

}  // namespace polychrome::detail
