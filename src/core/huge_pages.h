// polychrome — internal: a hint to back large buffers with transparent huge pages.
#pragma once

#include <cstddef>

namespace polychrome::detail {

/// Asks the kernel to back [p, p + bytes) with huge pages where it allows (Linux THP in
/// "madvise" mode). Page faults dominate filling a large fresh buffer when every 4 KiB page traps
/// (≈ 35 µs each on the project's VMs: 0.6 s for 64 MB); 2 MiB pages cut that ~500-fold.
/// Only a hint: does nothing for ranges under 2 MiB or where unsupported.
void advise_huge_pages(const void* p, size_t bytes);

}  // namespace polychrome::detail
