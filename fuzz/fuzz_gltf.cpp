// libFuzzer target: the glTF reader, .glb containers and .gltf JSON alike (see fuzz_mesh.h).
#include "fuzz_mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return polychrome::fuzz::fuzz_read(data, size, "fuzz.gltf");
}
