// The random walker with prior models (propagation/prior_propagation) on a plate of two feature
// values: 40 columns of 4 vertices, columns 0-9 and 30-39 of feature 0, columns 10-29 of feature
// 1; label A's stroke is the whole column 2, label B's the whole column 12. The far block 30-39
// looks like A's stroke but is reached from it only through B's stroke (a column that absorbs
// every walk): the harmonic values give all of it to B (exactly: P_B = 1 beyond column 12). With
// the prior (γ = 0.1 × the mean degree: a screening length of ~3 columns) the block's inside
// takes A and B keeps its own columns.
#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "polychrome/error.h"
#include "polychrome/propagation/colorizer.h"
#include "polychrome/propagation/label_propagation.h"
#include "polychrome/propagation/prior_propagation.h"
#include "test_support.h"

using namespace polychrome;

namespace {

struct PriorPlate {
  Mesh mesh;
  Topology topo;
  std::vector<int> column, vertices, labels;
  std::vector<double> feature;
};

PriorPlate prior_plate() {
  PriorPlate s;
  s.mesh = test::height_field(39, 3, 39.0, 3.0, [](double, double) { return 0.0; });
  s.topo = build_topology(s.mesh);
  for (int v = 0; v < s.mesh.num_vertices(); ++v) {
    const int c = static_cast<int>(std::lround(s.mesh.positions[v].x()));
    s.column.push_back(c);
    s.feature.push_back(c >= 10 && c < 30 ? 1.0 : 0.0);
    if (c == 2 || c == 12) s.vertices.push_back(v), s.labels.push_back(c == 2 ? 0 : 1);
  }
  return s;
}

std::vector<std::vector<int>> stroke_samples(const PriorPlate& s) {
  std::vector<std::vector<int>> samples(2);
  for (size_t q = 0; q < s.vertices.size(); ++q) samples[s.labels[q]].push_back(s.vertices[q]);
  return samples;
}

int leading(const LabelProbabilities& lp, int v) { return lp.p[2 * size_t(v)] >= lp.p[2 * size_t(v) + 1] ? 0 : 1; }

}  // namespace

TEST(PriorPropagation, LikelihoodsFollowTheStrokesFeatures) {
  const PriorPlate s = prior_plate();
  const std::vector<double> lambda = label_likelihoods({s.feature}, stroke_samples(s), {0.25});
  ASSERT_EQ(lambda.size(), 2 * s.column.size());
  for (size_t v = 0; v < s.column.size(); ++v) {
    const bool like_a = s.feature[v] == 0;
    // A sample's own value: the kernel's peak (1, to the grid's interpolation); the other value
    // lies 2 σ = 8 kernel widths away: exp(−32).
    EXPECT_NEAR(lambda[2 * v + (like_a ? 0 : 1)], 1.0, 0.01) << v;
    EXPECT_LT(lambda[2 * v + (like_a ? 1 : 0)], 1e-6) << v;
  }
  EXPECT_THROW(label_likelihoods({s.feature}, stroke_samples(s), {0.0}), InputError);
  EXPECT_THROW(label_likelihoods({s.feature}, {{-1}}, {0.25}), InputError);
}

TEST(PriorPropagation, TheFarBlockThatLooksLikeItsStrokeIsWonWithoutAPath) {
  const PriorPlate s = prior_plate();
  const int nv = s.mesh.num_vertices();
  const std::vector<double> w(s.topo.edges.size(), 1.0);
  const std::vector<double> lambda = label_likelihoods({s.feature}, stroke_samples(s), {0.25});
  // Strength 0: the harmonic values, as LabelPropagator's.
  const LabelProbabilities harmonic = propagate_with_priors(s.topo, nv, w, s.vertices, s.labels, 2, lambda, 0.0);
  PropagationWeights pw;
  pw.symmetric = true;
  pw.edge = w;
  LabelPropagator reference(s.topo, nv, pw);
  const LabelProbabilities want = reference.solve(s.vertices, s.labels, 2);
  for (size_t i = 0; i < want.p.size(); ++i) EXPECT_NEAR(harmonic.p[i], want.p[i], 1e-9);
  int block_as_a = 0;
  for (int v = 0; v < nv; ++v) block_as_a += s.column[v] >= 30 && leading(harmonic, v) == 0;
  EXPECT_EQ(block_as_a, 0);  // the harmonic values: all 40 of the block's vertices are B's
  const LabelProbabilities prior = propagate_with_priors(s.topo, nv, w, s.vertices, s.labels, 2, lambda, 0.1);
  for (int v = 0; v < nv; ++v) {
    const int c = s.column[v];
    if (c >= 31) {
      EXPECT_EQ(leading(prior, v), 0) << "column " << c;          // the block's inside: A
    }
    if (c >= 13 && c <= 28) {
      EXPECT_EQ(leading(prior, v), 1) << "column " << c;  // B's own columns
    }
    if (c < 10) {
      EXPECT_EQ(leading(prior, v), 0) << "column " << c;
    }
    EXPECT_NEAR(prior.p[2 * size_t(v)] + prior.p[2 * size_t(v) + 1], 1.0, 1e-9);
    EXPECT_GE(std::min(prior.p[2 * size_t(v)], prior.p[2 * size_t(v) + 1]), 0.0);
  }
  for (size_t q = 0; q < s.vertices.size(); ++q) EXPECT_EQ(prior.p[2 * size_t(s.vertices[q]) + s.labels[q]], 1.0);
  EXPECT_EQ(prior.uncolored, 0);
}

TEST(PriorPropagation, TheColorizerOptionWinsTheBlock) {
  // End to end: the plate's feature as the shape diameter the caller gives (1 and e), the
  // Colorizer's own weights (the shape diameter's factor weakens the two steps alike).
  const PriorPlate s = prior_plate();
  ColorizerOptions o;
  o.method = Method::Basic;
  auto sdf = std::make_shared<std::vector<double>>();
  for (double f : s.feature) sdf->push_back(std::exp(f));
  o.shape_diameter.given = sdf;
  Constraints k;
  k.vertices = s.vertices;
  k.labels = s.labels;
  std::vector<size_t> order(k.vertices.size());
  for (size_t q = 0; q < order.size(); ++q) order[q] = q;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return s.vertices[a] < s.vertices[b]; });
  for (size_t q = 0; q < order.size(); ++q) k.vertices[q] = s.vertices[order[q]], k.labels[q] = s.labels[order[q]];
  k.label_colors = {"#ff0000", "#0000ff"};
  k.label_rgb = {Vec3(1, 0, 0), Vec3(0, 0, 1)};
  auto block_as_a = [&](const Coloring& out) {
    int n = 0;
    for (size_t v = 0; v < s.column.size(); ++v) n += s.column[v] >= 31 && out.vertex_labels[v] == 0;
    return n;
  };
  Colorizer without(s.mesh, o);
  EXPECT_EQ(block_as_a(without.solve(k)), 0);
  o.prior.strength = 0.1;
  // Not gated: the block's harmonic values are exact indicators (B's stroke absorbs every walk),
  // which the default gate (a vertex the harmonic values are sure of pulled less) would leave alone.
  o.prior.gate = 0;
  Colorizer with(s.mesh, o);
  const Coloring out = with.solve(k);
  EXPECT_EQ(block_as_a(out), 36);  // columns 31-39, 4 vertices each
  for (size_t v = 0; v < s.column.size(); ++v)
    if (s.column[v] >= 13 && s.column[v] <= 28) {
      EXPECT_EQ(out.vertex_labels[v], 1) << v;
    }
}

TEST(PriorPropagation, RejectsBadInput) {
  const PriorPlate s = prior_plate();
  const int nv = s.mesh.num_vertices();
  const std::vector<double> w(s.topo.edges.size(), 1.0);
  const std::vector<double> lambda(2 * size_t(nv), 0.5);
  EXPECT_THROW(propagate_with_priors(s.topo, nv, w, s.vertices, s.labels, 2, lambda, -1.0), InputError);
  EXPECT_THROW(propagate_with_priors(s.topo, nv, w, s.vertices, s.labels, 2, {0.5}, 0.1), InputError);
  std::vector<int> bad = s.labels;
  bad[0] = 2;
  EXPECT_THROW(propagate_with_priors(s.topo, nv, w, s.vertices, bad, 2, lambda, 0.1), InputError);
  ColorizerOptions o;
  o.prior.bandwidth = 0;
  EXPECT_THROW(check_options(o), InputError);
}
