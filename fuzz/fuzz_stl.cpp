// libFuzzer target: the .stl reader (see fuzz_mesh.h).
#include "fuzz_mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return polychrome::fuzz::fuzz_read(data, size, "fuzz.stl");
}
