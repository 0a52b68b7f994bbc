#include "test_support.h"

#include "polychrome/topology.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

namespace polychrome::test {

namespace fs = std::filesystem;

Mesh icosphere(int levels, double r) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3> p = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<Tri> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                        {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                        {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                        {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& q : p) q.normalize();
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      p.push_back((p[a] + p[b]).normalized());
      return mid[key] = static_cast<int>(p.size()) - 1;
    };
    std::vector<Tri> g;
    for (auto& tri : f) {
      int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      g.push_back({tri[0], a, c});
      g.push_back({tri[1], b, a});
      g.push_back({tri[2], c, b});
      g.push_back({a, b, c});
    }
    f.swap(g);
  }
  for (auto& q : p) q *= r;
  return Mesh::from_triangles(std::move(p), std::move(f));
}

Mesh cylinder(double r, double h, int nu, int nv) {
  std::vector<Vec3> p;
  std::vector<Tri> f;
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i < nu; ++i) {
      double a = 2 * M_PI * i / nu;
      p.push_back({r * std::cos(a), r * std::sin(a), h * j / nv});
    }
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      int a = j * nu + i, b = j * nu + (i + 1) % nu, c = a + nu, d = b + nu;
      f.push_back({a, b, d});
      f.push_back({a, d, c});
    }
  return Mesh::from_triangles(std::move(p), std::move(f));
}

Mesh torus(double R, double r, int nu, int nv) {
  std::vector<Vec3> p;
  std::vector<Tri> f;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      double u = 2 * M_PI * i / nu, phi = 2 * M_PI * j / nv;
      double rr = R + r * std::cos(phi);
      p.push_back({rr * std::cos(u), rr * std::sin(u), r * std::sin(phi)});
    }
  auto id = [&](int i, int j) { return ((i + nu) % nu) * nv + (j + nv) % nv; };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      f.push_back({a, b, c});
      f.push_back({a, c, d});
    }
  return Mesh::from_triangles(std::move(p), std::move(f));
}

Mesh height_field(int nx, int ny, double sx, double sy, const std::function<double(double, double)>& h) {
  std::vector<Vec3> p;
  std::vector<Tri> f;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      double x = sx * i / nx, y = sy * j / ny;
      p.push_back({x, y, h(x, y)});
    }
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 1, d = c + 1;
      // alternate the diagonal so the triangulation has no global bias
      if ((i + j) % 2 == 0) {
        f.push_back({a, b, d});
        f.push_back({a, d, c});
      } else {
        f.push_back({a, b, c});
        f.push_back({b, d, c});
      }
    }
  return Mesh::from_triangles(std::move(p), std::move(f));
}

Mesh strip(int n) { return height_field(n, 1, n, 1, [](double, double) { return 0.0; }); }

Mesh midpoint_subdivide(const Mesh& m) {
  const Topology topo = build_topology(m);
  std::vector<Vec3> p = m.positions;
  const int nv = m.num_vertices();
  for (const auto& e : topo.edges) p.push_back(0.5 * (m.positions[e[0]] + m.positions[e[1]]));
  std::vector<Tri> t;
  for (int f = 0; f < m.num_triangles(); ++f) {
    const Tri& a = m.triangles[f];
    const auto& te = topo.triangle_edges[f];
    if (te[0] < 0 || te[1] < 0 || te[2] < 0) continue;  // degenerate
    const int m0 = nv + te[0], m1 = nv + te[1], m2 = nv + te[2];  // opposite corners 0, 1, 2
    t.push_back({a[0], m2, m1});
    t.push_back({a[1], m0, m2});
    t.push_back({a[2], m1, m0});
    t.push_back({m0, m1, m2});
  }
  return Mesh::from_triangles(std::move(p), std::move(t));
}

std::string shared_data(const std::string& relative) {
  fs::path p = fs::path(POLYCHROME_SHARED_DIR) / "data" / relative;
  return fs::exists(p) ? p.string() : std::string();
}

std::string temp_dir() {
  static std::mt19937_64 rng{std::random_device{}()};
  fs::path p = fs::temp_directory_path() / ("polychrome-test-" + std::to_string(rng()));
  fs::create_directories(p);
  return p.string();
}

int run(const std::string& command, std::string* output) {
  std::string cmd = command + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return -1;
  std::array<char, 4096> buf;
  std::string out;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
  int status = pclose(pipe);
  if (output) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<int> read_ints(const std::string& path) {
  std::ifstream in(path);
  std::vector<int> v;
  int x;
  while (in >> x) v.push_back(x);
  return v;
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

bool file_exists(const std::string& path) { return fs::exists(path); }

}  // namespace polychrome::test
