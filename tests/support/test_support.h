// Shapes generated in code with known answers, and access to ../shared/data.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "polychrome/mesh.h"

namespace polychrome::test {

/// Icosahedron subdivided `levels` times, projected on a sphere of radius r (outward CCW).
Mesh icosphere(int levels, double r = 1.0);
/// Open cylinder of radius r, height h around the z axis; nu around, nv along.
Mesh cylinder(double r, double h, int nu, int nv);
/// Torus with major radius R, minor r; nu around the axis, nv around the tube. Vertex (i, j)
/// sits at angle u = 2πi/nu around the axis, φ = 2πj/nv around the tube (φ = 0 outermost).
Mesh torus(double R, double r, int nu, int nv);
/// Height field z = h(x, y) over [0, sx] × [0, sy] with nx × ny cells (two triangles each),
/// normals up (+z). Vertex (i, j) has index j * (nx + 1) + i.
Mesh height_field(int nx, int ny, double sx, double sy, const std::function<double(double, double)>& h);
/// A strip of n × 1 unit quads along x (2(n+1) vertices).
Mesh strip(int n);
/// 1 → 4 midpoint subdivision (new vertices at the edges' midpoints: the same surface), as the
/// bench programs build their large rows. The first #V vertices are the input's.
Mesh midpoint_subdivide(const Mesh& m);

/// Full path of a file in ../shared/data, or "" when the shared folder is absent.
std::string shared_data(const std::string& relative);
/// A fresh empty temporary directory for one test.
std::string temp_dir();
/// Runs a shell command, returns its exit status; stdout+stderr go to *output when given.
int run(const std::string& command, std::string* output = nullptr);
std::string read_text(const std::string& path);
/// The whitespace-separated integers of a text file (a label file: one per line).
std::vector<int> read_ints(const std::string& path);
void write_text(const std::string& path, const std::string& text);
bool file_exists(const std::string& path);

/// s in single quotes, for a shell command line (the tests' paths hold no quote).
inline std::string q(const std::string& s) { return "'" + s + "'"; }

/// The polychrome binary built with the tests.
inline std::string binary() { return POLYCHROME_BINARY; }

}  // namespace polychrome::test

/// Skips the test, saying so, when ../shared/data/<rel> is not there; else sets var to its path.
#define POLYCHROME_REQUIRE_SHARED(var, rel)                                                   \
  std::string var = ::polychrome::test::shared_data(rel);                                  \
  if (var.empty()) GTEST_SKIP() << "../shared/data/" << (rel) << " is absent: skipping"
