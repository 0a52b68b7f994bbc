// polychrome — how the programs ask glibc to keep freed memory.
#pragma once

namespace polychrome {

/// Every solve allocates and frees a few buffers of #V × K doubles (6 MB at 200K vertices).
/// glibc hands such blocks back to the kernel when they are freed, so each new one costs page
/// faults, which are slow on virtual machines (README, "Speed, measured"). This keeps freed
/// blocks in the process for reuse; the peak memory does not grow.
/// Call once at program start (the CLI, the server and the benchmark do); a no-op off glibc.
/// Linking it also replaces the global operator new with one that marks blocks of 2 MiB and
/// more for transparent huge pages before their first touch (src/core/allocator.cpp).
void keep_freed_memory();

}  // namespace polychrome
