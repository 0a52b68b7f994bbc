// ProxyColorizer::preview (the app's per-stroke answer) gives the colors of solve() without
// transferring the probabilities, and the probabilities it transfers later are solve()'s.
#include <gtest/gtest.h>

#include "polychrome/multires/proxy_colorizer.h"
#include "test_support.h"

namespace polychrome::test {
namespace {

Scribbles three_strokes(const Mesh& m) {
  Scribbles s;
  const char* colors[] = {"#ff0000", "#00ff00", "#0000ff"};
  for (int i = 0; i < 3; ++i) {
    Stroke st;
    st.color = colors[i];
    for (int j = 0; j < 4; ++j) {
      ScribblePoint p;
      p.kind = ScribblePoint::Kind::Vertex;
      p.vertex = (i * m.num_vertices()) / 3 + 7 * j;
      st.points.push_back(p);
    }
    s.strokes.push_back(st);
  }
  return s;
}

TEST(ProxyColorizer, PreviewHasTheColorsOfSolveAndItsProbabilitiesLater) {
  Mesh m = icosphere(4);
  for (Vec3& p : m.positions) p *= 1.0 + 0.15 * std::sin(5 * p.x()) * std::cos(4 * p.y());
  ProxyPathOptions po;
  po.simplification.target_faces = 1280;
  ProxyColorizer a(m, {}, po), b(m, {}, po), c(m, {}, po);
  const Scribbles s = three_strokes(m);
  const Coloring solved = a.solve(s);
  const Coloring previewed = b.preview(s);
  ASSERT_EQ(previewed.vertex_colors.size(), solved.vertex_colors.size());
  for (size_t v = 0; v < solved.vertex_colors.size(); ++v)
    ASSERT_LT((previewed.vertex_colors[v] - solved.vertex_colors[v]).norm(), 1e-12) << "vertex " << v;
  EXPECT_EQ(previewed.uncolored_vertices, solved.uncolored_vertices);
  const LabelProbabilities& pa = a.probabilities();
  const LabelProbabilities& pb = b.probabilities();  // transferred now
  ASSERT_EQ(pa.p.size(), pb.p.size());
  for (size_t i = 0; i < pa.p.size(); ++i) ASSERT_NEAR(pa.p[i], pb.p[i], 1e-12);
  // The band from a preview's copy (the proxy's probabilities, transferred by refine) equals the
  // band after solve().
  c.preview(s);
  const Coloring ra = a.refine();
  const Coloring rb = c.refine(c.band_input());
  for (size_t v = 0; v < ra.vertex_colors.size(); ++v)
    ASSERT_LT((ra.vertex_colors[v] - rb.vertex_colors[v]).norm(), 1e-9) << "vertex " << v;
}

}  // namespace
}  // namespace polychrome::test
