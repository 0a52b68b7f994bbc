// polychrome server — one colorization session: a mesh, its Colorizer (preprocessed in a
// background thread), the current scribbles with an undo/redo history, the current colors,
// and the scribble file saved atomically after every change.
//
// Every public method is safe to call from several threads at once (one mutex around the
// session; the preprocessing itself runs without it, so status() answers while it runs).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "polychrome/mesh.h"
#include "polychrome/multires/band_refinement.h"
#include "polychrome/propagation/colorizer.h"
#include "polychrome/scribbles.h"

namespace polychrome::server {

struct SessionOptions {
  std::string mesh_name = "mesh";  ///< shown in the status and in download file names
  std::string session_dir;         ///< scribbles.json is saved here after each change ("": not saved)
  ColorizerOptions colorizer;      ///< method and weights; `progress` is chained after the session's own
  size_t history_limit = 1000;     ///< scribble states kept for undo
  /// > 0: the session works through a proxy of this many triangles (src/multires, README "The
  /// interactive app"): the proxy is preprocessed, each change is solved on it and transferred to
  /// every vertex (a *preview* version), and the idle thread re-solves the band around the region
  /// borders at input resolution and publishes that as a later *full-resolution* version (what
  /// `colorize --proxy` writes). 0: everything at full resolution.
  int proxy_faces = 0;
  BandOptions band;  ///< the full-resolution band of the proxy path
  /// Tests only: called in the requesting thread just before the face labels' cut runs, outside
  /// the session's lock (other requests are answered meanwhile), with the version being cut.
  std::function<void(long version)> before_face_label_cut;
  /// Tests only: called in the requesting thread just before uncertainty_json() computes its
  /// margins, outside the session's lock, with the version whose margins are computed.
  std::function<void(long version)> before_uncertainty;
  /// Tests only: called in the idle thread just before the full-resolution band is solved,
  /// outside the lock, so that a test can see the preview before the band replaces it
  /// (`polychrome serve` sets it from POLYCHROME_TEST_HOLD_BAND_MS for the browser tests).
  std::function<void()> before_band;
  /// Through a proxy: the band runs at a low CPU priority in one thread of its own (Linux:
  /// nice 10, its parallel loops in that thread too), so that the next stroke's answer does not
  /// share the cores with it; false: at normal priority on every core (the bench's comparison).
  bool idle_band = true;
};

/// Where the preprocessing is.
enum class SessionState { Preprocessing, Ready, Error };

/// Thrown when an operation needs the preprocessing to be finished (HTTP 503).
class NotReadyError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Thrown for undo/redo with nothing to undo or redo (HTTP 409).
class HistoryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Thrown for a change made against a version that is no longer the current one (HTTP 409):
/// another page or client changed the scribbles in between.
class VersionConflict : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Any version: the change applies to whatever is current.
constexpr long kAnyVersion = -1;

class Session {
 public:
  /// Validates `initial` against the mesh (InputError) and keeps it as the first history state.
  /// Nothing is computed until start() or preprocess().
  Session(Mesh mesh, Scribbles initial, SessionOptions options);
  ~Session();  ///< waits for a running preprocessing to finish
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  /// Starts the preprocessing in a background thread (returns at once).
  void start();
  /// Runs the preprocessing in this thread (tests, batch use). Throws what the Colorizer throws.
  void preprocess();
  /// Waits until the state is Ready or Error, at most `timeout_seconds`; true when Ready.
  bool wait_ready(double timeout_seconds) const;
  SessionState state() const;

  /// The status as a JSON object: state, stage, progress, counts, timings, history, saving.
  std::string status_json() const;

  /// The current scribbles in the version-1 format.
  std::string scribbles_json() const;
  Scribbles scribbles() const;

  /// Replaces the scribbles: parses (InputError on bad JSON or format), validates against the
  /// mesh (InputError on out-of-range ids), solves when ready (the previous state is kept when
  /// anything throws), pushes a history state and saves. Returns the new version number.
  /// `base_version` (when not kAnyVersion) is the version the change was made against: another
  /// one is refused with VersionConflict and nothing changes.
  long set_scribbles_json(const std::string& json_text, const std::string& source = "request body",
                          long base_version = kAnyVersion);
  long set_scribbles(const Scribbles& s, const std::string& source = "request body", long base_version = kAnyVersion);
  /// Steps through the history (HistoryError when there is nothing to undo / redo;
  /// VersionConflict as set_scribbles).
  long undo(long base_version = kAnyVersion);
  long redo(long base_version = kAnyVersion);
  /// Switches between the Section 3 ("basic") and the full method and re-solves.
  void set_method(Method m);
  Method method() const;

  /// Monotone counter of committed changes (scribbles, undo, redo, method) and of answers
  /// published later for the same scribbles (exact after approximate, full resolution after a preview).
  long version() const;
  /// Through a proxy: whether the colors shown are the full-resolution answer (false: the proxy's
  /// preview, the full-resolution one is being computed). Always true at full resolution.
  bool full_resolution(long* version = nullptr) const;
  /// Waits until the colors shown are the full-resolution answer of the current scribbles, at
  /// most `timeout_seconds`; true when they are.
  bool wait_full_resolution(double timeout_seconds) const;
  /// #V × 3 bytes: the current vertex colors as RGB8 (the mesh's own / #808080 without strokes).
  std::vector<std::uint8_t> colors_rgb8(long* version = nullptr) const;
  /// The current colors in [0,1], as written by the CLI.
  std::vector<Vec3> colors() const;
  /// #V leading label per vertex (0..K-1, -1 where no stroke reaches; all -1 without strokes),
  /// for the label_colors of the status; *version receives the version they belong to.
  std::vector<std::int32_t> vertex_labels(long* version = nullptr) const;
  /// The mesh's content hash (mesh_content_hash) as 16 hex digits, recorded in the session folder.
  const std::string& mesh_hash() const;
  /// {"version", "labels": [label k's color], "face_labels": [#F label or -1]} of the current
  /// propagation (the CLI's --face-labels; empty without strokes). NotReadyError while preprocessing.
  std::string labels_json() const;
  /// {"version", "threshold", "margin": [#V margin or null], "regions": [{"center", "vertex",
  /// "radius", "area", "min_margin", "labels": [the two labels' colors, the leading one at the
  /// centre first]}]}: propagation/label_margin.h of the current propagation, largest region first
  /// (empty without strokes). with_vertices: each region also lists its "vertices". NotReadyError while
  /// preprocessing. per_label_pair: MarginOptions::per_label_pair (one region per border band;
  /// the robot user's comparison, scripts/psb-noc --hint-regions bands).
  std::string uncertainty_json(bool with_vertices = false, bool per_label_pair = false) const;
  /// The triangles a valley (or a hand-drawn feature line) passes through, sorted (NotReadyError).
  std::vector<int> valley_triangles() const;
  /// The colored mesh as "ply" | "glb" | "obj" | "off" bytes (write_mesh_to_string).
  std::string export_mesh(const std::string& format) const;
  /// Binary geometry for the app, little-endian: header u32 × 6 = {0x4D4F4547 'GEOM', 1, V, T, F, 0},
  /// then f32 positions[3V], u32 triangles[3T], u32 triangle_face[T].
  std::string geometry_binary() const;

  /// What the region exports (server/exports.cpp) need, copied under the lock: the current
  /// propagation's probabilities (#V × K; K = 0 without strokes), the K label colors (stroke
  /// colors in order of first appearance) and the vertex colors. NotReadyError while
  /// preprocessing or when the current scribbles could not be propagated.
  struct RegionsInput {
    LabelProbabilities probabilities;
    std::vector<int> face_labels;  ///< #F, what `colorize` writes (after label_refinement's cut); empty without strokes
    std::vector<Vec3> label_rgb;
    std::vector<Vec3> colors;
    long version = 0;
  };
  RegionsInput regions_input() const;

  const Mesh& mesh() const { return mesh_; }
  const SessionOptions& options() const { return options_; }
  /// The file the scribbles are saved to ("" when not saved).
  std::string scribbles_path() const;

 private:
  struct Impl;
  const Mesh mesh_;
  const SessionOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace polychrome::server
