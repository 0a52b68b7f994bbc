// polychrome server — the browser app's files, served from one folder and nothing else.
#pragma once

#include <string>

namespace polychrome::server {

/// The folder holding the built app (web/dist, with index.html). The first of: `explicit_dir`,
/// $POLYCHROME_WEB_DIR, <binary's folder>/web, <binary's folder>/../share/polychrome/web, and
/// the source tree's web/dist (compiled in) that has an index.html; "" when none has.
std::string find_web_dir(const std::string& explicit_dir = "");

/// Maps a decoded URL path ("/", "/app.js") to a regular file inside `web_dir`, or "" when it
/// is not one. Refuses empty, "." and ".." segments, hidden names, backslashes, NUL and
/// control bytes, and anything whose canonical path leaves the folder (symlinks included):
/// percent-decoding happens before, so %2e%2e and %2f arrive here as ".." and "/".
std::string resolve_static_path(const std::string& web_dir, const std::string& url_path);

/// Content-Type by extension (text/html, application/javascript, ...; octet-stream otherwise).
std::string mime_type(const std::string& path);

}  // namespace polychrome::server
