// polychrome server — where a session's scribbles live between runs of `polychrome serve`.
//
//   $XDG_STATE_HOME/polychrome/sessions/<fingerprint>/scribbles.json
//   (~/.local/state/polychrome/sessions/... when XDG_STATE_HOME is unset or not absolute)
//
// The fingerprint names the mesh by its absolute path and its bytes, so the same file resumes
// its scribbles and an edited file (whose face ids may mean something else) starts afresh.
#pragma once

#include <optional>
#include <string>

#include "polychrome/mesh.h"
#include "polychrome/scribbles.h"

namespace polychrome::server {

/// FNV-1a (64 bit) over the absolute path, a NUL and the file's bytes, as 16 hex digits.
/// Throws InputError when the file cannot be read.
std::string mesh_fingerprint(const std::string& mesh_path);

/// The state folder that holds every session ($XDG_STATE_HOME/polychrome/sessions, or
/// $HOME/.local/state/polychrome/sessions; "./.polychrome-sessions" when neither is set).
std::string sessions_root();

/// sessions_root() / mesh_fingerprint(mesh_path).
std::string default_session_dir(const std::string& mesh_path);

/// The mesh content hash recorded in <dir>/session.json ("" when there is none).
std::string recorded_mesh_hash(const std::string& dir);

/// Reads <dir>/scribbles.json when it exists. When <dir>/session.json records another mesh's
/// content hash (mesh_content_hash), the file is moved to scribbles.mesh-<hash>.json, *warning
/// says so and nullopt is returned: another mesh's strokes are never resumed. A file that does not parse or does not fit the
/// mesh is renamed to scribbles.json.unusable (kept, never deleted), *warning says so, and
/// nullopt is returned; nullopt without a warning when there is no file.
std::optional<Scribbles> resume_scribbles(const std::string& dir, const Mesh& mesh, std::string* warning);

/// Copies <dir>/scribbles.json to <dir>/scribbles.previous.json (before a run that was given
/// other scribbles overwrites it). Returns the copy's path, or "" when there was nothing to copy.
std::string keep_previous_scribbles(const std::string& dir);

}  // namespace polychrome::server
