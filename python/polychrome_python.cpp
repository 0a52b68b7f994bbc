// polychrome — the Python module: colorize(), Session, read_mesh(), write_mesh().
//
// Arrays go out without copies: results are moved into heap objects that numpy arrays keep
// alive through a capsule; a Session's properties are read-only views of its last result
// (each solve makes a new result, so a view taken earlier stays valid). Arrays coming in are
// copied once into the Mesh the engine owns. InputError becomes ValueError with the same
// one-line message the CLI prints; the GIL is released while the engine computes.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "io/mesh_writers.h"  // to_byte: the PLY writer's rounding of colors
#include "polychrome/error.h"
#include "polychrome/io/read_mesh.h"
#include "polychrome/io/write_mesh.h"
#include "polychrome/propagation/colorizer.h"
#include "polychrome/propagation/label_refinement.h"
#include "polychrome/scribbles/scribble_constraints.h"
#include "polychrome/scribbles/scribbles_format.h"

namespace py = pybind11;

namespace polychrome::python {
namespace {

using Positions = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Indices = py::array_t<int64_t, py::array::c_style | py::array::forcecast>;

/// A numpy array over `data`, kept alive by `owner` (a heap object freed with the array).
template <class T, class Owner>
py::array_t<T> array_over(std::unique_ptr<Owner> owner, const T* data, std::vector<py::ssize_t> shape,
                          bool writeable) {
  Owner* raw = owner.release();
  py::capsule keep(raw, [](void* p) { delete static_cast<Owner*>(p); });
  py::array_t<T> a(shape, data, keep);
  if (!writeable) a.attr("setflags")(py::arg("write") = false);
  return a;
}

/// Moves a vector into the array it returns (no copy).
template <class T>
py::array_t<T> owned(std::vector<T>&& v, std::vector<py::ssize_t> shape) {
  auto heap = std::make_unique<std::vector<T>>(std::move(v));
  const T* data = heap->data();
  return array_over<T>(std::move(heap), data, std::move(shape), true);
}

void check_shape(const py::array& a, const char* name) {
  if (a.ndim() != 2 || a.shape(1) != 3) {
    std::string got = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) {
      if (i > 0) got.append(", ");
      got.append(std::to_string(a.shape(i)));
    }
    got.append(a.ndim() == 1 ? ",)" : ")");
    throw InputError(name, "", "expected an array of shape (n, 3), got " + got);
  }
}

/// The triangle mesh (one input face per triangle) of V (n, 3) and F (m, 3), checked.
Mesh mesh_from_arrays(const Positions& V, const Indices& F) {
  check_shape(V, "V");
  check_shape(F, "F");
  const py::ssize_t n = V.shape(0), m = F.shape(0);
  if (m == 0) throw InputError("F", "", "no triangles");
  std::vector<Vec3> positions(n);
  auto v = V.unchecked<2>();
  for (py::ssize_t i = 0; i < n; ++i) {
    positions[i] = Vec3(v(i, 0), v(i, 1), v(i, 2));
    if (!positions[i].allFinite()) throw InputError("V", "row " + std::to_string(i), "non-finite coordinate");
  }
  std::vector<Tri> triangles(m);
  auto f = F.unchecked<2>();
  for (py::ssize_t t = 0; t < m; ++t)
    for (int k = 0; k < 3; ++k) {
      const int64_t id = f(t, k);
      if (id < 0 || id >= n)
        throw InputError("F", "row " + std::to_string(t),
                         "vertex index " + std::to_string(id) + " out of range (" + std::to_string(n) + " vertices)");
      triangles[t][k] = static_cast<int>(id);
    }
  return Mesh::from_triangles(std::move(positions), std::move(triangles));
}

/// numpy scalars and arrays inside a scribble dict, as JSON.
py::object to_json_value(py::handle o) {
  if (py::hasattr(o, "tolist")) return o.attr("tolist")();
  throw py::type_error("scribbles: " + py::str(py::type::handle_of(o)).cast<std::string>() + " is not JSON");
}

/// A dict in the scribble-file format, or a path to a scribble file. *source names it in errors.
Scribbles scribbles_from(const py::object& s, std::string* source) {
  if (py::isinstance<py::dict>(s)) {
    *source = "<scribbles>";
    const std::string text =
        py::module_::import("json").attr("dumps")(s, py::arg("default") = py::cpp_function(to_json_value)).cast<std::string>();
    return parse_scribbles(text, *source);
  }
  if (py::isinstance<py::str>(s) || py::hasattr(s, "__fspath__")) {
    *source = py::module_::import("os").attr("fspath")(s).cast<std::string>();
    return read_scribbles(*source);
  }
  throw py::type_error("scribbles: expected a dict in the scribble-file format or a path");
}

Method method_from(const std::string& m) {
  if (m == "full") return Method::Full;
  if (m == "basic") return Method::Basic;
  throw InputError("method", "", "expected 'full' or 'basic', got '" + m + "'");
}

ColorizerOptions options_for(const std::string& method, const std::string& weights) {
  ColorizerOptions o;
  o.method = method_from(method);
  if (weights == "global") o.weights.mode = WeightMode::Global;
  else if (weights == "literal") o.weights.mode = WeightMode::Literal;
  else throw InputError("weights", "", "expected 'global' or 'literal', got '" + weights + "'");
  return o;
}

std::vector<uint8_t> color_bytes(const std::vector<Vec3>& colors) {
  std::vector<uint8_t> out(colors.size() * 3);
  for (size_t v = 0; v < colors.size(); ++v)
    for (int k = 0; k < 3; ++k) out[3 * v + k] = io_detail::to_byte(colors[v][k]);
  return out;
}

py::tuple colorize(const Positions& V, const Indices& F, const py::object& scribbles, const std::string& method,
                   const std::string& weights) {
  const ColorizerOptions options = options_for(method, weights);
  Mesh mesh = mesh_from_arrays(V, F);
  std::string source;
  const Scribbles s = scribbles_from(scribbles, &source);
  validate_scribbles(s, mesh, source);
  if (s.strokes.empty()) throw InputError(source, "strokes", "no strokes: nothing to propagate");
  Coloring out;
  {
    py::gil_scoped_release unlocked;
    Colorizer c(mesh, options);
    out = c.colorize(s);
  }
  const auto nv = static_cast<py::ssize_t>(mesh.num_vertices()), nf = static_cast<py::ssize_t>(mesh.num_faces());
  return py::make_tuple(owned(color_bytes(out.vertex_colors), {nv, 3}), owned(std::move(out.vertex_labels), {nv}),
                        owned(std::move(out.face_labels), {nf}));
}

/// One solve's outputs, shared by the views a Session hands out. The face labels after the cut
/// (label_refinement) are computed when first read: a solve is an incremental update, the cut
/// costs more, and colors and vertex labels do not depend on it.
struct Result {
  std::vector<uint8_t> colors;        // #V × 3
  std::vector<int> vertex_labels;     // #V
  std::vector<int> face_labels;       // #F: as propagated, then (once `cut` has run) after the cut
  LabelProbabilities probabilities;   // #V × K
  Constraints constraints;            // what they were solved for (the cut's stroke guard)
  std::vector<char> corrections;      // per constrained vertex: its stroke is a correction (the cut's)
  int labels = 0;
  std::vector<std::string> label_colors;
  mutable std::once_flag cut;
};

/// Preprocesses once; each change of the scribbles is answered incrementally (Colorizer::solve).
class Session {
 public:
  Session(const Positions& V, const Indices& F, const std::string& method, const std::string& weights)
      : mesh_(mesh_from_arrays(V, F)) {
    ColorizerOptions options = options_for(method, weights);
    refinement_ = options.refinement;
    options.refinement.enabled = false;  // the cut when face labels are read (Result)
    {
      py::gil_scoped_release unlocked;
      colorizer_ = std::make_unique<Colorizer>(mesh_, options);
    }
    history_.emplace_back();
    solve();
  }

  void set_scribbles(const py::object& scribbles) {
    std::string source;
    Scribbles s = scribbles_from(scribbles, &source);
    validate_scribbles(s, mesh_, source);
    push(std::move(s));
  }

  void add_stroke(const std::string& color, const py::object& points) {
    py::list pts;
    const bool point_dicts = py::isinstance<py::list>(points) || py::isinstance<py::tuple>(points)
                                 ? py::len(points) > 0 && py::isinstance<py::dict>(points[py::int_(0)])
                                 : false;
    if (point_dicts) {
      pts = py::list(points);
    } else {  // positions, snapped to the surface
      const Positions p = Positions::ensure(points);
      if (!p) throw InputError("add_stroke", "points", "expected point dicts or an array of positions (k, 3)");
      check_shape(p, "add_stroke: points");
      auto a = p.unchecked<2>();
      for (py::ssize_t i = 0; i < p.shape(0); ++i) {
        py::dict d;
        d["position"] = py::make_tuple(a(i, 0), a(i, 1), a(i, 2));
        pts.append(d);
      }
    }
    py::dict stroke;
    stroke["color"] = color;
    stroke["points"] = pts;
    py::dict file;
    file["format"] = "polychrome-scribbles";
    file["version"] = 1;
    file["strokes"] = py::make_tuple(stroke);
    std::string source;
    Scribbles one = scribbles_from(file, &source);
    validate_scribbles(one, mesh_, "add_stroke");
    Scribbles s = history_.back();
    s.strokes.push_back(std::move(one.strokes.front()));
    push(std::move(s));
  }

  void remove_stroke(int index) {
    Scribbles s = history_.back();
    const int n = static_cast<int>(s.strokes.size());
    if (index < 0) index += n;
    if (index < 0 || index >= n)
      throw InputError("remove_stroke", "", "stroke " + std::to_string(index) + " out of range (" + std::to_string(n) + " strokes)");
    s.strokes.erase(s.strokes.begin() + index);
    push(std::move(s));
  }

  void undo() {
    if (history_.size() < 2) throw InputError("undo", "", "nothing to undo");
    Scribbles current = std::move(history_.back());
    history_.pop_back();
    try {
      solve();
    } catch (...) {
      history_.push_back(std::move(current));
      throw;
    }
  }

  int num_strokes() const { return static_cast<int>(history_.back().strokes.size()); }
  py::object scribbles() const {
    return py::module_::import("json").attr("loads")(scribbles_to_json(history_.back()));
  }
  const std::vector<std::string>& label_colors() const { return result_->label_colors; }

  py::array_t<uint8_t> colors() const { return view(result_->colors, {nv(), 3}); }
  py::array_t<int> vertex_labels() const { return view(result_->vertex_labels, {nv()}); }
  py::array_t<int> face_labels() const {
    std::shared_ptr<const Result> r = result_;  // this solve's, even if another thread solves meanwhile
    {
      py::gil_scoped_release unlocked;
      // Once per solve, before any view of its face labels exists (another thread reading them
      // meanwhile waits here). The Result was made non-const (solve()).
      Result& w = const_cast<Result&>(*r);
      std::call_once(w.cut, [&] {
        if (w.labels >= 2 && refinement_.enabled)
          w.face_labels = refine_face_labels(colorizer_->mesh(), colorizer_->topology(), w.probabilities, w.face_labels,
                                             refinement_, colorizer_->cut_factors(), &w.constraints, w.corrections);
      });
    }
    const int* data = r->face_labels.data();
    return array_over<int>(std::make_unique<std::shared_ptr<const Result>>(std::move(r)), data, {mesh_.num_faces()},
                           false);
  }
  py::array_t<double> probabilities() const { return view(result_->probabilities.p, {nv(), result_->labels}); }

 private:
  py::ssize_t nv() const { return mesh_.num_vertices(); }

  template <class T>
  py::array_t<T> view(const std::vector<T>& v, std::vector<py::ssize_t> shape) const {
    auto keep = std::make_unique<std::shared_ptr<const Result>>(result_);
    return array_over<T>(std::move(keep), v.data(), std::move(shape), false);
  }

  /// Makes s the current state (kept only when its solve succeeds).
  void push(Scribbles s) {
    history_.push_back(std::move(s));
    try {
      solve();
    } catch (...) {
      history_.pop_back();
      throw;
    }
  }

  void solve() {
    const Scribbles& s = history_.back();
    auto r = std::make_shared<Result>();
    Coloring out;
    {
      py::gil_scoped_release unlocked;
      Colorizer& c = *colorizer_;
      if (s.strokes.empty()) {  // nothing to propagate: the mesh's colors (or grey), label -1
        c.set_feature_triangles(feature_line_triangles(c.mesh(), c.topology(), c.locator(), s));
        out.vertex_colors.assign(mesh_.num_vertices(), Vec3::Constant(128.0 / 255.0));
        out.vertex_labels.assign(mesh_.num_vertices(), -1);
        out.face_labels.assign(mesh_.num_faces(), -1);
      } else {
        Constraints k = scribble_constraints(c.mesh(), c.topology(), c.locator(), s);
        out = c.colorize(s);
        r->labels = k.num_labels();
        r->label_colors = k.label_colors;
        r->probabilities = c.last_probabilities();
        // While the colorizer is at this solve (leave-one-out updates of its factorization).
        if (needs_corrections(refinement_)) r->corrections = c.correction_strokes(k, refinement_.correction);
        r->constraints = std::move(k);
      }
    }
    r->colors = color_bytes(out.vertex_colors);
    r->vertex_labels = std::move(out.vertex_labels);
    r->face_labels = std::move(out.face_labels);
    result_ = std::move(r);
  }

  Mesh mesh_;
  RefinementOptions refinement_;
  std::unique_ptr<Colorizer> colorizer_;
  std::vector<Scribbles> history_;  // history_.back() is the current state; history_[0] is empty
  std::shared_ptr<const Result> result_;
};

py::tuple read_mesh_arrays(const py::object& path) {
  const std::string p = py::module_::import("os").attr("fspath")(path).cast<std::string>();
  auto mesh = std::make_unique<Mesh>();
  {
    py::gil_scoped_release unlocked;
    *mesh = read_mesh(p);
  }
  static_assert(sizeof(Vec3) == 3 * sizeof(double) && sizeof(Tri) == 3 * sizeof(int));
  auto shared = std::shared_ptr<Mesh>(std::move(mesh));
  const py::ssize_t n = shared->num_vertices(), m = shared->num_triangles();
  const double* pos = n ? shared->positions.front().data() : nullptr;
  const int* tri = m ? shared->triangles.front().data() : nullptr;
  auto V = array_over<double>(std::make_unique<std::shared_ptr<Mesh>>(shared), pos, {n, 3}, true);
  auto F = array_over<int>(std::make_unique<std::shared_ptr<Mesh>>(shared), tri, {m, 3}, true);
  return py::make_tuple(V, F);
}

void write_mesh_arrays(const py::object& path, const Positions& V, const Indices& F, const py::object& colors) {
  const std::string p = py::module_::import("os").attr("fspath")(path).cast<std::string>();
  Mesh mesh = mesh_from_arrays(V, F);
  std::vector<Vec3> cols;
  if (!colors.is_none()) {
    py::array a = py::array::ensure(colors);
    if (!a) throw InputError("colors", "", "expected an array of shape (n, 3)");
    check_shape(a, "colors");
    if (a.shape(0) != mesh.num_vertices())
      throw InputError("colors", "", std::to_string(a.shape(0)) + " rows for " + std::to_string(mesh.num_vertices()) + " vertices");
    const bool bytes = a.dtype().kind() == 'u' && a.itemsize() == 1;  // uint8: 0..255
    const Positions c = Positions::ensure(a);
    auto u = c.unchecked<2>();
    cols.resize(mesh.num_vertices());
    for (int v = 0; v < mesh.num_vertices(); ++v)
      for (int k = 0; k < 3; ++k) cols[v][k] = bytes ? u(v, k) / 255.0 : u(v, k);
  }
  py::gil_scoped_release unlocked;
  write_mesh(p, mesh, colors.is_none() ? nullptr : &cols);
}

}  // namespace
}  // namespace polychrome::python

PYBIND11_MODULE(polychrome, m) {
  using namespace polychrome;
  using namespace polychrome::python;
  m.doc() =
      "polychrome: mesh colorization by scribbles (Leifman & Tal 2012).\n\n"
      "colorize(V, F, scribbles) colors a mesh in one call; Session(V, F) preprocesses once and\n"
      "answers each change of the strokes incrementally. Labels are the distinct stroke colors in\n"
      "order of first appearance, -1 where no scribble reaches (as the CLI writes them).";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const OutputError& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    } catch (const SolverError& e) {
      PyErr_SetString(PyExc_RuntimeError, e.what());
    }
  });

  m.def("colorize", &colorize, py::arg("V"), py::arg("F"), py::arg("scribbles"), py::arg("method") = "full",
        py::arg("weights") = "global",
        "colors, vertex_labels, face_labels = colorize(V, F, scribbles, method='full')\n\n"
        "V float (n, 3), F int (m, 3) triangles, scribbles a dict in the scribble-file format or a\n"
        "path to one; method 'full' (Sections 3 and 4) or 'basic' (Section 3). Returns uint8 (n, 3)\n"
        "colors, int32 (n,) vertex labels and int32 (m,) face labels. Raises ValueError with the\n"
        "CLI's one-line message on bad input.");

  py::class_<Session>(m, "Session",
                      "Session(V, F, method='full'): preprocesses the mesh once; every change of the strokes\n"
                      "is then solved incrementally. Starts without strokes (grey, label -1).")
      .def(py::init<const Positions&, const Indices&, const std::string&, const std::string&>(), py::arg("V"),
           py::arg("F"), py::arg("method") = "full", py::arg("weights") = "global")
      .def("set_scribbles", &Session::set_scribbles, py::arg("scribbles"),
           "Replaces all strokes (and feature lines) by a scribble dict or file.")
      .def("add_stroke", &Session::add_stroke, py::arg("color"), py::arg("points"),
           "Adds one stroke: color '#rrggbb', points a list of point dicts ({'face': f, 'bary': [a, b, c]},\n"
           "{'vertex': v}, {'position': [x, y, z]}) or an array (k, 3) of positions snapped to the surface.")
      .def("remove_stroke", &Session::remove_stroke, py::arg("index"), "Removes stroke `index` (negative: from the end).")
      .def("undo", &Session::undo, "Goes back to the strokes before the last change (ValueError when there is none).")
      .def_property_readonly("num_strokes", &Session::num_strokes)
      .def_property_readonly("scribbles", &Session::scribbles, "The current strokes as a scribble dict.")
      .def_property_readonly("label_colors", &Session::label_colors, "The K label colors, label order.")
      .def_property_readonly("colors", &Session::colors, "uint8 (n, 3), read-only view")
      .def_property_readonly("vertex_labels", &Session::vertex_labels, "int32 (n,), read-only view")
      .def_property_readonly("face_labels", &Session::face_labels,
                             "int32 (m,), read-only view: colorize()'s face labels, after the border cut, which\n"
                             "runs when they are first read after a change (the strokes' solves skip it)")
      .def_property_readonly("probabilities", &Session::probabilities,
                             "float64 (n, K): P_k(v), the propagated probability of each label; read-only view");

  m.def("read_mesh", &read_mesh_arrays, py::arg("path"),
        "V, F = read_mesh(path): float64 (n, 3) positions and int32 (m, 3) triangles (polygons\n"
        "fan-triangulated) of an .obj .ply .off .stl .gltf .glb file. ValueError on a malformed file.");
  m.def("write_mesh", &write_mesh_arrays, py::arg("path"), py::arg("V"), py::arg("F"), py::arg("colors") = py::none(),
        "write_mesh(path, V, F, colors=None): writes by extension (.ply .obj .off .glb .gltf); colors\n"
        "uint8 (n, 3) or float (n, 3) in [0, 1].");
}
