// Helpers for the io tests: byte builders for hand-made binary files, error expectations.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "polychrome/error.h"
#include "polychrome/io/read_mesh.h"

namespace polychrome::test {

/// The vertex indices of face f, in the file's order.
inline std::vector<int> face(const Mesh& m, int f) {
  return {m.face_vertices.begin() + m.face_offsets[f], m.face_vertices.begin() + m.face_offsets[f + 1]};
}

/// Appends v's bytes in little (big = false) or big endian order.
template <typename T>
void put(std::string& s, T v, bool big = false) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  // The tests run on little-endian hosts (x86-64, arm64); reverse for big endian.
  if (big)
    for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  s.append(reinterpret_cast<const char*>(b), sizeof(T));
}

/// The message of the InputError that reading `bytes` as `name` throws ("" if none was thrown;
/// any other exception fails the test).
inline std::string read_error(const std::string& bytes, const std::string& name, const ReadOptions& options = {}) {
  try {
    read_mesh_from_memory(bytes, name, options);
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not an InputError: " << e.what();
    return "";
  }
  return "";
}

}  // namespace polychrome::test

/// Reading `bytes` as `name` throws an InputError whose one-line message starts with the name
/// and names `place` ("line 3", "element 'face' 1", "header").
#define EXPECT_REFUSED(bytes, name, place)                                                  \
  do {                                                                                      \
    const std::string msg_ = ::polychrome::test::read_error((bytes), (name));               \
    EXPECT_FALSE(msg_.empty()) << "accepted: " << (name);                                   \
    EXPECT_EQ(msg_.rfind(std::string(name) + ": ", 0), 0u) << msg_;                         \
    EXPECT_NE(msg_.find(std::string(": ") + (place)), std::string::npos) << msg_;           \
    EXPECT_EQ(msg_.find('\n'), std::string::npos) << msg_;                                  \
  } while (0)
