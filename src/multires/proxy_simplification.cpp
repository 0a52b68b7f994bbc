// polychrome — the proxy mesh (proxy_simplification.h).
//
// meshopt_simplify collapses edges in order of quadric error and returns an index buffer into
// the input's vertex array: the proxy's vertices are input vertices, unmoved. It works on float
// positions (the input's doubles rounded; only the choice of collapses depends on them, the
// proxy keeps the double positions). A closed component small against the target can collapse
// to nothing; those components keep their input triangles, so that no part of the mesh loses
// its colors (the label of a small part is the user's business, not the simplifier's).
#include "polychrome/multires/proxy_simplification.h"

#include <meshoptimizer.h>

#include <chrono>
#include <numeric>
#include <string>

#include "polychrome/error.h"
#include "../core/union_find.h"

namespace polychrome {

Proxy simplify_to_proxy(const Mesh& mesh, const ProxyOptions& options) {
  if (options.target_faces < 1)
    throw InputError("multires/proxy", "target_faces", "must be at least 1 (got " + std::to_string(options.target_faces) + ")");
  const auto t0 = std::chrono::steady_clock::now();
  const int nv = mesh.num_vertices(), nt = mesh.num_triangles();
  Proxy out;
  std::vector<unsigned> indices(size_t(3) * nt);
  for (int t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) indices[size_t(3) * t + k] = static_cast<unsigned>(mesh.triangles[t][k]);
  std::vector<unsigned> kept_indices;
  if (nt > options.target_faces) {
    std::vector<float> xyz(size_t(3) * nv);
    for (int v = 0; v < nv; ++v)
      for (int k = 0; k < 3; ++k) xyz[size_t(3) * v + k] = static_cast<float>(mesh.positions[v][k]);
    kept_indices.resize(indices.size());
    float err = 0;
    const size_t n = meshopt_simplify(kept_indices.data(), indices.data(), indices.size(), xyz.data(), size_t(nv),
                                      3 * sizeof(float), size_t(3) * size_t(options.target_faces),
                                      static_cast<float>(options.max_relative_error), 0, &err);
    kept_indices.resize(n);
    kept_indices.shrink_to_fit();
    out.relative_error = err;
  } else {
    kept_indices = indices;
  }

  // Components of the input (union-find over triangle corners); count what each keeps.
  std::vector<int> parent(nv);
  std::iota(parent.begin(), parent.end(), 0);
  for (const Tri& t : mesh.triangles)
    for (int k = 1; k < 3; ++k) {
      const int a = find_root(parent, t[0]), b = find_root(parent, t[k]);
      if (a != b) parent[a] = b;
    }
  std::vector<int> kept_count(nv, 0), input_count(nv, 0);
  for (const Tri& t : mesh.triangles) ++input_count[find_root(parent, t[0])];
  for (size_t i = 0; i < kept_indices.size(); i += 3) ++kept_count[find_root(parent, int(kept_indices[i]))];
  std::vector<char> restore(nv, 0);
  for (int r = 0; r < nv; ++r)
    if (input_count[r] > 0 && kept_count[r] < std::min(options.min_component_triangles, input_count[r])) {
      restore[r] = 1;
      ++out.restored_components;
    }
  if (out.restored_components > 0) {
    std::vector<unsigned> merged;
    merged.reserve(kept_indices.size());
    for (size_t i = 0; i < kept_indices.size(); i += 3)
      if (!restore[find_root(parent, int(kept_indices[i]))]) merged.insert(merged.end(), &kept_indices[i], &kept_indices[i] + 3);
    for (int t = 0; t < nt; ++t)
      if (restore[find_root(parent, mesh.triangles[t][0])]) merged.insert(merged.end(), &indices[size_t(3) * t], &indices[size_t(3) * t] + 3);
    kept_indices = std::move(merged);
  }
  indices.clear();
  indices.shrink_to_fit();

  // Compact the kept vertices, in input order.
  out.proxy_of.assign(nv, -1);
  for (unsigned i : kept_indices) out.proxy_of[i] = 0;
  for (int v = 0; v < nv; ++v)
    if (out.proxy_of[v] == 0) {
      out.proxy_of[v] = static_cast<int>(out.full_of.size());
      out.full_of.push_back(v);
    }
  std::vector<Vec3> positions(out.full_of.size());
  for (size_t p = 0; p < out.full_of.size(); ++p) positions[p] = mesh.positions[out.full_of[p]];
  std::vector<Tri> tris(kept_indices.size() / 3);
  for (size_t t = 0; t < tris.size(); ++t)
    for (int k = 0; k < 3; ++k) tris[t][k] = out.proxy_of[kept_indices[3 * t + k]];
  kept_indices.clear();
  kept_indices.shrink_to_fit();
  out.mesh = Mesh::from_triangles(std::move(positions), std::move(tris));
  if (mesh.colors && static_cast<int>(mesh.colors->size()) == nv) {
    std::vector<Vec3> c(out.full_of.size());
    for (size_t p = 0; p < out.full_of.size(); ++p) c[p] = (*mesh.colors)[out.full_of[p]];
    out.mesh.colors = std::move(c);
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace polychrome
