// polychrome — refuse meshes too large for the machine before starting, instead of being
// killed by the kernel halfway through.
#pragma once

#include <cstddef>
#include <string>

#include "polychrome/mesh.h"

namespace polychrome {

/// Bytes of memory this machine can still give the process: the smaller of MemAvailable
/// (/proc/meminfo) and the address-space limit (RLIMIT_AS) minus what is mapped already.
size_t available_memory_bytes();

/// Peak bytes the full pipeline (preprocessing + one solve with `labels` labels) needs for a
/// mesh of this size, measured with bench/ (peak RSS per face, with a safety margin).
size_t estimated_pipeline_bytes(size_t vertices, size_t triangles, int labels = 8);

/// Throws InputError("<source>: <N> faces need about X GiB, this machine has Y GiB available")
/// when the estimate exceeds what is available.
void check_memory_budget(const Mesh& mesh, const std::string& source, int labels = 8);

}  // namespace polychrome
