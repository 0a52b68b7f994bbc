// Offscreen rendering: framing, colors, shading, view conventions, depth, PNG round trips.
#include <algorithm>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>

#include "polychrome/error.h"
#include "render_mesh.h"
#include "test_support.h"

using namespace polychrome;
namespace fs = std::filesystem;

namespace {

struct Picture {
  std::vector<uint8_t> rgba;
  int w = 0, h = 0;
  const uint8_t* at(int x, int y) const { return &rgba[(static_cast<size_t>(y) * w + x) * 4]; }
  bool is_background(int x, int y, int r = 255, int g = 255, int b = 255) const {
    const uint8_t* p = at(x, y);
    return p[0] == r && p[1] == g && p[2] == b;
  }
  int brightness(int x, int y) const { return at(x, y)[0] + at(x, y)[1] + at(x, y)[2]; }
};

Picture draw(const Mesh& m, const std::vector<Vec3>* colors, const RenderOptions& o) {
  Picture p;
  p.rgba = render_rgba(m, colors, o, &p.w, &p.h);
  return p;
}

RenderOptions small(int w = 160, int h = 120) {
  RenderOptions o;
  o.width = w;
  o.height = h;
  return o;
}

/// Red where the coordinate `axis` is positive, blue where it is negative.
std::vector<Vec3> split_colors(const Mesh& m, int axis) {
  std::vector<Vec3> c;
  for (const Vec3& p : m.positions) c.push_back(p[axis] > 0 ? Vec3(1, 0, 0) : Vec3(0, 0, 1));
  return c;
}
bool reddish(const uint8_t* p) { return p[0] > 2 * p[2] + 20; }
bool bluish(const uint8_t* p) { return p[2] > 2 * p[0] + 20; }

}  // namespace

TEST(Render, RedIcosphereIsRedInTheMiddleBackgroundAtTheCornersAndShaded) {
  Mesh m = test::icosphere(3);
  std::vector<Vec3> red(m.num_vertices(), Vec3(1, 0, 0));
  Picture p = draw(m, &red, small(200, 160));
  ASSERT_EQ(p.w, 200);
  ASSERT_EQ(p.h, 160);
  ASSERT_EQ(p.rgba.size(), size_t(200) * 160 * 4);
  const uint8_t* c = p.at(100, 80);
  EXPECT_GT(c[0], 120);
  EXPECT_LT(c[1], 10);
  EXPECT_LT(c[2], 10);
  for (auto [x, y] : {std::pair{0, 0}, {199, 0}, {0, 159}, {199, 159}}) EXPECT_TRUE(p.is_background(x, y)) << x << "," << y;
  // Shading: over the sphere's pixels the red channel spans a wide range (Lambert falls off
  // toward the silhouette), and all of them are red-dominant.
  int lo = 255, hi = 0, covered = 0;
  for (int y = 0; y < p.h; ++y)
    for (int x = 0; x < p.w; ++x) {
      const uint8_t* q = p.at(x, y);
      if (p.is_background(x, y) || q[1] > 40) continue;  // background or antialiased rim
      lo = std::min<int>(lo, q[0]), hi = std::max<int>(hi, q[0]), ++covered;
      EXPECT_LT(q[2], q[0] / 2 + 5);
    }
  EXPECT_GT(hi - lo, 80);
  EXPECT_GT(covered, 0.5 * 3.14159 * 70 * 70);  // a disc of radius ~ 0.46 × 160 is mostly covered
  // The key light comes from the upper left: that quadrant is brighter than the lower right.
  EXPECT_GT(p.at(75, 55)[0], p.at(125, 105)[0] + 20);
  for (uint8_t a : {p.at(0, 0)[3], p.at(100, 80)[3]}) EXPECT_EQ(a, 255);
}

TEST(Render, CameraIsFittedToTheMeshWithTheMargin) {
  // A unit sphere in a 200×100 picture: its height fills (1 − 2 margin) of the picture,
  // centered, whatever its position and size in the world.
  for (double scale : {1e-3, 1.0, 1e4}) {
    Mesh m = test::icosphere(3, scale);
    for (Vec3& q : m.positions) q += Vec3(7, -3, 2) * scale;
    RenderOptions o = small(200, 100);
    o.margin = 0.1;
    Picture p = draw(m, nullptr, o);
    int x0 = p.w, x1 = -1, y0 = p.h, y1 = -1;
    for (int y = 0; y < p.h; ++y)
      for (int x = 0; x < p.w; ++x)
        if (!p.is_background(x, y)) x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    EXPECT_NEAR(y1 - y0 + 1, 80, 3) << scale;
    EXPECT_NEAR(x1 - x0 + 1, 80, 3) << scale;
    EXPECT_NEAR(0.5 * (x0 + x1), 99.5, 2) << scale;
    EXPECT_NEAR(0.5 * (y0 + y1), 49.5, 2) << scale;
  }
}

TEST(Render, WideMeshFillsTheWidth) {
  Mesh m = test::strip(10);  // 10 × 1 in the xy plane, facing +z
  RenderOptions o = small(300, 300);
  o.margin = 0;
  Picture p = draw(m, nullptr, o);
  EXPECT_FALSE(p.is_background(1, 150));
  EXPECT_FALSE(p.is_background(298, 150));
  EXPECT_TRUE(p.is_background(150, 150 - 20));  // 1/10 of the width tall: ±15 px
  EXPECT_TRUE(p.is_background(150, 150 + 20));
}

TEST(Render, FlatGrayWithoutColors) {
  Mesh m = test::icosphere(2);
  Picture p = draw(m, nullptr, small());
  const uint8_t* c = p.at(80, 60);
  EXPECT_NEAR(c[0], c[1], 1);
  EXPECT_NEAR(c[1], c[2], 1);
  // #c8c8c8 (200) under lights that add up to about 1 where the surface faces the key light.
  int brightest = 0;
  for (int y = 0; y < p.h; ++y)
    for (int x = 0; x < p.w; ++x)
      if (!p.is_background(x, y)) brightest = std::max<int>(brightest, p.at(x, y)[0]);
  EXPECT_NEAR(brightest, 200, 25);
}

TEST(Render, MeshColorsAreUsedWhenNoneArePassed) {
  Mesh m = test::icosphere(2);
  m.colors = std::vector<Vec3>(m.num_vertices(), Vec3(0, 1, 0));
  Picture p = draw(m, nullptr, small());
  const uint8_t* c = p.at(80, 60);
  EXPECT_GT(c[1], 100);
  EXPECT_LT(c[0], 10);
  std::vector<Vec3> blue(m.num_vertices(), Vec3(0, 0, 1));
  Picture q = draw(m, &blue, small());  // an explicit color list wins
  EXPECT_GT(q.at(80, 60)[2], 100);
  EXPECT_LT(q.at(80, 60)[1], 10);
}

TEST(Render, ViewConventions) {
  Mesh m = test::icosphere(3);
  const std::vector<Vec3> by_x = split_colors(m, 0), by_y = split_colors(m, 1), by_z = split_colors(m, 2);
  auto view = [&](View v, const std::vector<Vec3>& c) {
    RenderOptions o = small(120, 120);
    o.view = v;
    return draw(m, &c, o);
  };
  // front: from +z, +x to the right, +y up
  Picture f = view(View::Front, by_x);
  EXPECT_TRUE(reddish(f.at(90, 60)));
  EXPECT_TRUE(bluish(f.at(30, 60)));
  Picture fy = view(View::Front, by_y);
  EXPECT_TRUE(reddish(fy.at(60, 30)));
  EXPECT_TRUE(bluish(fy.at(60, 90)));
  // back: +x to the left
  Picture b = view(View::Back, by_x);
  EXPECT_TRUE(reddish(b.at(30, 60)));
  EXPECT_TRUE(bluish(b.at(90, 60)));
  // right: from +x (all red in the middle); left: from −x
  EXPECT_TRUE(reddish(view(View::Right, by_x).at(60, 60)));
  EXPECT_TRUE(bluish(view(View::Left, by_x).at(60, 60)));
  // right: +z (the front) to the left of the picture
  Picture rz = view(View::Right, by_z);
  EXPECT_TRUE(reddish(rz.at(30, 60)));
  EXPECT_TRUE(bluish(rz.at(90, 60)));
  // top: from +y, the front (+z) at the bottom, +x to the right
  EXPECT_TRUE(reddish(view(View::Top, by_y).at(60, 60)));
  Picture tz = view(View::Top, by_z);
  EXPECT_TRUE(reddish(tz.at(60, 90)));
  EXPECT_TRUE(bluish(tz.at(60, 30)));
  Picture tx = view(View::Top, by_x);
  EXPECT_TRUE(reddish(tx.at(90, 60)));
  // bottom: from −y, the front at the top
  EXPECT_TRUE(bluish(view(View::Bottom, by_y).at(60, 60)));
  Picture bz = view(View::Bottom, by_z);
  EXPECT_TRUE(reddish(bz.at(60, 30)));
  EXPECT_TRUE(bluish(bz.at(60, 90)));
}

TEST(Render, AnglesMatchTheNamedViews) {
  Mesh m = test::icosphere(2);
  const std::vector<Vec3> c = split_colors(m, 0);
  for (View v : {View::Right, View::Top, View::Iso, View::Back}) {
    RenderOptions named = small(64, 64);
    named.view = v;
    RenderOptions angles = small(64, 64);
    double az, el;
    view_angles(v, &az, &el);
    angles.azimuth_deg = az + 360;  // a full turn changes nothing
    angles.elevation_deg = el;
    Picture a = draw(m, &c, named), b = draw(m, &c, angles);
    int differing = 0;
    for (size_t i = 0; i < a.rgba.size(); ++i) differing += std::abs(a.rgba[i] - b.rgba[i]) > 2;
    EXPECT_LT(differing, 20) << static_cast<int>(v);
  }
}

TEST(Render, NearerSurfaceHidesTheFartherOne) {
  // Two unit squares facing +z: red at z = 1, blue at z = 0. From the front red is seen,
  // from the back blue, although blue is drawn last.
  Mesh m = Mesh::from_triangles({{0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}, {0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}},
                                {{0, 1, 2}, {0, 2, 3}, {4, 5, 6}, {4, 6, 7}});
  std::vector<Vec3> c = {{1, 0, 0}, {1, 0, 0}, {1, 0, 0}, {1, 0, 0}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
  RenderOptions o = small(80, 80);
  EXPECT_TRUE(reddish(draw(m, &c, o).at(40, 40)));
  o.view = View::Back;  // the back side is lit too (two-sided lighting)
  const Picture back = draw(m, &c, o);
  EXPECT_TRUE(bluish(back.at(40, 40)));
  EXPECT_GT(back.at(40, 40)[2], 100);
}

TEST(Render, BackgroundColorAndNoSupersampling) {
  Mesh m = test::icosphere(1);
  RenderOptions o = small(50, 40);
  o.background = parse_hex_color("#102030");
  o.supersample = 1;
  Picture p = draw(m, nullptr, o);
  EXPECT_TRUE(p.is_background(0, 0, 0x10, 0x20, 0x30));
  EXPECT_TRUE(p.is_background(49, 39, 0x10, 0x20, 0x30));
  EXPECT_FALSE(p.is_background(25, 20, 0x10, 0x20, 0x30));
}

TEST(Render, EmptyMeshGivesTheBackground) {
  Mesh m;
  Picture p = draw(m, nullptr, small(10, 10));
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x) EXPECT_TRUE(p.is_background(x, y));
}

TEST(Render, RejectsBadInput) {
  Mesh m = test::icosphere(1);
  int w, h;
  std::vector<Vec3> few(3, Vec3(1, 0, 0));
  EXPECT_THROW(render_rgba(m, &few, small(), &w, &h), InputError);
  for (auto [W, H] : {std::pair{0, 10}, {10, -1}, {20000, 10}}) {
    RenderOptions o = small(W, H);
    EXPECT_THROW(render_rgba(m, nullptr, o, &w, &h), InputError) << W << "x" << H;
  }
  RenderOptions o = small();
  o.azimuth_deg = 10;  // without an elevation
  EXPECT_THROW(render_rgba(m, nullptr, o, &w, &h), InputError);
  Mesh bad = m;
  bad.triangles[0][1] = m.num_vertices();
  EXPECT_THROW(render_rgba(bad, nullptr, small(), &w, &h), InputError);
}

TEST(Render, ParsesViewsAndColors) {
  EXPECT_EQ(parse_view("front"), View::Front);
  EXPECT_EQ(parse_view("ISO"), View::Iso);
  EXPECT_THROW(parse_view("sideways"), InputError);
  EXPECT_EQ(parse_hex_color("#ff8000"), Vec3(1, 128 / 255.0, 0));
  EXPECT_EQ(parse_hex_color("00FF00"), Vec3(0, 1, 0));
  for (const char* bad : {"", "#ff80", "#gg0000", "#ff00000"}) EXPECT_THROW(parse_hex_color(bad), InputError) << bad;
}

TEST(Png, RoundTripsOpaqueAndTranslucentPictures) {
  const std::string dir = test::temp_dir();
  std::mt19937 rng(7);
  for (bool opaque : {true, false}) {
    const int w = 37, h = 23;
    std::vector<uint8_t> rgba(size_t(w) * h * 4);
    for (size_t i = 0; i < rgba.size(); ++i) rgba[i] = (opaque && i % 4 == 3) ? 255 : static_cast<uint8_t>(rng());
    const std::string path = dir + "/p.png";
    write_png(path, rgba, w, h);
    int rw, rh;
    std::vector<uint8_t> back = read_png(path, &rw, &rh);
    EXPECT_EQ(rw, w);
    EXPECT_EQ(rh, h);
    if (opaque) {
      EXPECT_EQ(back, rgba);
    } else {  // libpng's simplified reader un-premultiplies nothing for 8-bit RGBA: exact too
      EXPECT_EQ(back, rgba);
    }
  }
  // Nothing but the picture is left in the folder.
  int files = 0;
  for (auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
  fs::remove_all(dir);
}

TEST(Png, FailuresLeaveNothingBehind) {
  const std::string dir = test::temp_dir();
  std::vector<uint8_t> rgba(4 * 4 * 4, 255);
  EXPECT_THROW(write_png(dir + "/no-such-folder/p.png", rgba, 4, 4), OutputError);
  EXPECT_THROW(write_png(dir + "/p.png", rgba, 4, 5), InputError);
  // Replacing an existing file is atomic: a failed write keeps the old one.
  write_png(dir + "/p.png", rgba, 4, 4);
  EXPECT_THROW(write_png(dir + "/p.png", rgba, 0, 0), InputError);
  int w, h;
  EXPECT_EQ(read_png(dir + "/p.png", &w, &h).size(), rgba.size());
  test::write_text(dir + "/not.png", "hello");
  EXPECT_THROW(read_png(dir + "/not.png", &w, &h), InputError);
  EXPECT_THROW(read_png(dir + "/absent.png", &w, &h), InputError);
  int files = 0;
  for (auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 2);  // p.png, not.png
  fs::remove_all(dir);
}
