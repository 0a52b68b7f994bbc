#include "render_mesh.h"

#include <GL/osmesa.h>
#include <GL/gl.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <limits>
#include <mutex>

#include "polychrome/error.h"

#ifdef __SANITIZE_ADDRESS__
#include <sanitizer/lsan_interface.h>
#endif

namespace polychrome {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxSide = 16384;  // OSMESA_MAX_WIDTH / HEIGHT of Mesa's llvmpipe

/// OSMesa keeps one current context per thread and Mesa's state is not meant to be shared, so
/// every drawing goes through this lock.
std::mutex& render_mutex() {
  static std::mutex m;
  return m;
}

/// One context for the whole process, made on first use and kept (call under render_mutex()).
/// Mesa's OSMesa leaks a framebuffer and some bookkeeping for every context destroyed, and making
/// a context costs 20-150 ms (llvmpipe setup); a kept context reuses its framebuffer, which
/// OSMesa matches by pixel format and resizes to each new buffer.
OSMesaContext shared_context() {
  static OSMesaContext ctx = [] {
#ifdef __SANITIZE_ADDRESS__
    // Mesa loses ~300 bytes of its own bookkeeping once per context: not ours to report.
    __lsan_disable();
#endif
    OSMesaContext c = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
#ifdef __SANITIZE_ADDRESS__
    __lsan_enable();
#endif
    return c;
  }();
  return ctx;
}

struct Camera {
  Vec3 right, up, back;  // eye axes in world coordinates (back points toward the viewer)
};

Camera camera_for(double azimuth_deg, double elevation_deg) {
  const double az = azimuth_deg * kPi / 180.0, el = elevation_deg * kPi / 180.0;
  Camera c;
  c.back = Vec3(std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az));
  // d(back)/d(elevation): the world's +y tilted with the camera, well defined at the poles too.
  c.up = Vec3(-std::sin(el) * std::sin(az), std::cos(el), -std::sin(el) * std::cos(az));
  c.right = c.up.cross(c.back);
  return c;
}

/// Smooth vertex normals: the sum of the incident triangles' unnormalized normals (area
/// weighted), normalized; +z (toward a front camera) where they cancel.
std::vector<float> vertex_normals(const Mesh& mesh) {
  std::vector<Vec3> n(mesh.positions.size(), Vec3::Zero());
  for (const Tri& t : mesh.triangles) {
    const Vec3& a = mesh.positions[t[0]];
    Vec3 fn = (mesh.positions[t[1]] - a).cross(mesh.positions[t[2]] - a);
    if (!fn.allFinite()) continue;
    for (int k = 0; k < 3; ++k) n[t[k]] += fn;
  }
  std::vector<float> out(3 * n.size());
  for (size_t v = 0; v < n.size(); ++v) {
    double len = n[v].norm();
    Vec3 u = len > 0 && std::isfinite(len) ? Vec3(n[v] / len) : Vec3(0, 0, 1);
    for (int k = 0; k < 3; ++k) out[3 * v + k] = static_cast<float>(u[k]);
  }
  return out;
}

void check_options(const RenderOptions& o) {
  auto bad = [](const std::string& what) { throw InputError("render", "options", what); };
  if (o.width < 1 || o.width > kMaxSide || o.height < 1 || o.height > kMaxSide)
    bad("size " + std::to_string(o.width) + "x" + std::to_string(o.height) + " is outside 1x1 .. 16384x16384");
  if (o.supersample < 1 || o.supersample > 8) bad("supersample must be 1 .. 8");
  if (!(o.margin >= 0 && o.margin < 0.5)) bad("margin must be in [0, 0.5)");
  if (o.azimuth_deg.has_value() != o.elevation_deg.has_value()) bad("give both azimuth and elevation, or neither");
  if ((o.azimuth_deg && !std::isfinite(*o.azimuth_deg)) || (o.elevation_deg && !std::isfinite(*o.elevation_deg)))
    bad("camera angles must be finite");
  for (const Vec3* c : {&o.background, &o.default_color})
    if (!c->allFinite() || c->minCoeff() < 0 || c->maxCoeff() > 1) bad("colors must be in [0, 1]");
}

std::array<GLfloat, 4> rgba4(double r, double g, double b, double a = 1.0) {
  return {static_cast<GLfloat>(r), static_cast<GLfloat>(g), static_cast<GLfloat>(b), static_cast<GLfloat>(a)};
}

}  // namespace

View parse_view(const std::string& name) {
  std::string s;
  for (char ch : name) s += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (s == "front") return View::Front;
  if (s == "back") return View::Back;
  if (s == "left") return View::Left;
  if (s == "right") return View::Right;
  if (s == "top") return View::Top;
  if (s == "bottom") return View::Bottom;
  if (s == "iso") return View::Iso;
  throw InputError("--view", "", "'" + name + "' is not one of front, back, left, right, top, bottom, iso");
}

void view_angles(View view, double* azimuth_deg, double* elevation_deg) {
  double az = 0, el = 0;
  switch (view) {
    case View::Front: break;
    case View::Back: az = 180; break;
    case View::Left: az = -90; break;
    case View::Right: az = 90; break;
    case View::Top: el = 90; break;
    case View::Bottom: el = -90; break;
    case View::Iso: az = 45; el = 30; break;
  }
  *azimuth_deg = az;
  *elevation_deg = el;
}

Vec3 parse_hex_color(const std::string& text) {
  std::string s = !text.empty() && text[0] == '#' ? text.substr(1) : text;
  bool ok = s.size() == 6 && std::all_of(s.begin(), s.end(), [](char ch) { return std::isxdigit(static_cast<unsigned char>(ch)); });
  if (!ok) throw InputError("color", "", "'" + text + "' is not #rrggbb");
  Vec3 c;
  for (int k = 0; k < 3; ++k) c[k] = std::stoi(s.substr(2 * k, 2), nullptr, 16) / 255.0;
  return c;
}

std::vector<uint8_t> render_rgba(const Mesh& mesh, const std::vector<Vec3>* colors, const RenderOptions& o, int* w,
                                 int* h) {
  check_options(o);
  const int nv = mesh.num_vertices();
  if (!colors && mesh.colors) colors = &*mesh.colors;
  if (colors && static_cast<int>(colors->size()) != nv)
    throw InputError("render", "colors", std::to_string(colors->size()) + " colors for " + std::to_string(nv) + " vertices");
  for (const Tri& t : mesh.triangles)
    for (int v : t)
      if (v < 0 || v >= nv) throw InputError("render", "triangles", "vertex id " + std::to_string(v) + " out of range");

  double az, el;
  view_angles(o.view, &az, &el);
  if (o.azimuth_deg) az = *o.azimuth_deg, el = *o.elevation_deg;
  const Camera cam = camera_for(az, el);

  // Vertices move to the bounding-box center and unit scale so single precision is plenty.
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const Vec3& p : mesh.positions)
    if (p.allFinite()) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const Vec3 center = nv > 0 && lo.allFinite() ? Vec3(0.5 * (lo + hi)) : Vec3::Zero();
  double scale = nv > 0 && lo.allFinite() ? 0.5 * (hi - lo).norm() : 1.0;
  if (!(scale > 0)) scale = 1.0;

  std::vector<float> pos(3 * static_cast<size_t>(nv)), col(3 * static_cast<size_t>(nv));
  // Eye-space extent of the mesh, to fit the orthographic box tightly to this view.
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0, z0 = 0, z1 = 0;
  bool first = true;
  for (int v = 0; v < nv; ++v) {
    Vec3 p = (mesh.positions[v] - center) / scale;
    if (!p.allFinite()) p.setZero();
    const Vec3 c = colors ? (*colors)[v].cwiseMax(0.0).cwiseMin(1.0) : o.default_color;
    for (int k = 0; k < 3; ++k) {
      pos[3 * v + k] = static_cast<float>(p[k]);
      col[3 * v + k] = std::isfinite(c[k]) ? static_cast<float>(c[k]) : 0.5f;
    }
    double x = p.dot(cam.right), y = p.dot(cam.up), z = p.dot(cam.back);
    if (first) x0 = x1 = x, y0 = y1 = y, z0 = z1 = z, first = false;
    x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    z0 = std::min(z0, z), z1 = std::max(z1, z);
  }
  const std::vector<float> nrm = vertex_normals(mesh);
  std::vector<GLuint> idx;
  idx.reserve(3 * mesh.triangles.size());
  for (const Tri& t : mesh.triangles)
    for (int v : t) idx.push_back(static_cast<GLuint>(v));

  // Picture size and the box that holds the mesh with the margin on every side.
  int ss = o.supersample;
  while (ss > 1 && (o.width * ss > kMaxSide || o.height * ss > kMaxSide)) --ss;
  const int W = o.width * ss, H = o.height * ss;
  const double aspect = static_cast<double>(o.width) / o.height;
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
  double half_h = std::max(0.5 * (y1 - y0), 0.5 * (x1 - x0) / aspect);
  if (!(half_h > 1e-9)) half_h = 1.0;
  half_h /= (1.0 - 2.0 * o.margin);
  const double half_w = half_h * aspect;

  std::vector<uint8_t> big(static_cast<size_t>(W) * H * 4);
  {
    std::lock_guard<std::mutex> lock(render_mutex());
    OSMesaContext ctx = shared_context();
    if (!ctx) throw OutputError("render: OSMesa could not create an offscreen GL context");
    // Released on every exit, so the next call may come from another thread.
    struct Release {
      ~Release() { OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0); }
    } release;
    if (!OSMesaMakeCurrent(ctx, big.data(), GL_UNSIGNED_BYTE, W, H))
      throw OutputError("render: OSMesa could not bind a " + std::to_string(W) + "x" + std::to_string(H) + " buffer");
    OSMesaPixelStore(OSMESA_Y_UP, 0);  // row 0 of the buffer is the top of the picture

    glViewport(0, 0, W, H);
    glClearColor(static_cast<GLfloat>(o.background[0]), static_cast<GLfloat>(o.background[1]),
                 static_cast<GLfloat>(o.background[2]), 1.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LEQUAL);
    glDisable(GL_CULL_FACE);
    glShadeModel(GL_SMOOTH);

    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    const double pad = 0.01 * (z1 - z0) + 1e-3;
    glOrtho(cx - half_w, cx + half_w, cy - half_h, cy + half_h, -z1 - pad, -z0 + pad);

    // Lights are placed with an identity modelview: their directions are in eye space.
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
    glEnable(GL_LIGHTING);
    glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_TRUE);
    auto amb = rgba4(o.ambient, o.ambient, o.ambient);
    glLightModelfv(GL_LIGHT_MODEL_AMBIENT, amb.data());
    auto light = [](GLenum id, Vec3 dir, double intensity) {
      dir.normalize();
      auto d = rgba4(dir[0], dir[1], dir[2], 0.0);  // w = 0: directional
      auto c = rgba4(intensity, intensity, intensity);
      auto zero = rgba4(0, 0, 0);
      glEnable(id);
      glLightfv(id, GL_POSITION, d.data());
      glLightfv(id, GL_DIFFUSE, c.data());
      glLightfv(id, GL_AMBIENT, zero.data());
      glLightfv(id, GL_SPECULAR, zero.data());
    };
    light(GL_LIGHT0, Vec3(-0.45, 0.55, 1.0), o.key_light);
    light(GL_LIGHT1, Vec3(0.6, -0.15, 0.8), o.fill_light);
    auto black = rgba4(0, 0, 0);
    glMaterialfv(GL_FRONT_AND_BACK, GL_SPECULAR, black.data());
    glMaterialfv(GL_FRONT_AND_BACK, GL_EMISSION, black.data());
    glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
    glEnable(GL_COLOR_MATERIAL);

    // World → eye: a rotation, so normals stay unit length.
    const GLdouble m[16] = {cam.right[0], cam.up[0], cam.back[0], 0, cam.right[1], cam.up[1], cam.back[1], 0,
                            cam.right[2], cam.up[2], cam.back[2], 0, 0,            0,         0,           1};
    glLoadMatrixd(m);

    if (!idx.empty()) {
      glEnableClientState(GL_VERTEX_ARRAY);
      glEnableClientState(GL_NORMAL_ARRAY);
      glEnableClientState(GL_COLOR_ARRAY);
      glVertexPointer(3, GL_FLOAT, 0, pos.data());
      glNormalPointer(GL_FLOAT, 0, nrm.data());
      glColorPointer(3, GL_FLOAT, 0, col.data());
      // In chunks: some drivers choke on one enormous draw call.
      const size_t chunk = size_t(3) << 20;
      for (size_t i = 0; i < idx.size(); i += chunk)
        glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(std::min(chunk, idx.size() - i)), GL_UNSIGNED_INT,
                       idx.data() + i);
      glDisableClientState(GL_COLOR_ARRAY);
      glDisableClientState(GL_NORMAL_ARRAY);
      glDisableClientState(GL_VERTEX_ARRAY);
    }
    glFinish();
    if (glGetError() == GL_OUT_OF_MEMORY) throw OutputError("render: OSMesa ran out of memory");
  }

  // Box filter ss×ss → 1 (alpha forced to 255: the picture is opaque).
  std::vector<uint8_t> out(static_cast<size_t>(o.width) * o.height * 4);
  const int n = ss * ss;
  for (int y = 0; y < o.height; ++y)
    for (int x = 0; x < o.width; ++x) {
      int sum[3] = {0, 0, 0};
      for (int dy = 0; dy < ss; ++dy)
        for (int dx = 0; dx < ss; ++dx) {
          const uint8_t* p = &big[(static_cast<size_t>(y * ss + dy) * W + (x * ss + dx)) * 4];
          sum[0] += p[0], sum[1] += p[1], sum[2] += p[2];
        }
      uint8_t* q = &out[(static_cast<size_t>(y) * o.width + x) * 4];
      for (int k = 0; k < 3; ++k) q[k] = static_cast<uint8_t>((sum[k] + n / 2) / n);
      q[3] = 255;
    }
  *w = o.width;
  *h = o.height;
  return out;
}

}  // namespace polychrome
