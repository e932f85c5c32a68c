// The built web app (web/dist) served as files: path checks, content types, and the page
// shown when the app was never built.
#pragma once

#include <optional>
#include <string>

namespace rmgs::viewer {

struct WebFile {
  std::string body;
  std::string content_type;
};

enum class WebFileError { kBadPath, kNotFound, kNotBuilt };

// The file for the URL path `path` (no query; "/" is index.html) under `web_root`.
// kBadPath for a path with "..", a backslash, a NUL or not starting with '/'; kNotBuilt
// when `web_root` holds no index.html; kNotFound otherwise when no such regular file.
// Reads the whole file (the app is a few MB at most).
struct WebFileResult {
  std::optional<WebFile> file;
  WebFileError error = WebFileError::kNotFound;
};
WebFileResult read_web_file(const std::string& web_root, const std::string& path);

// Content type by extension (html, js, mjs, css, json, wasm, svg, png, jpg, ico, map,
// txt, woff2); application/octet-stream otherwise.
std::string content_type_of(const std::string& path);

// The 503 page for a missing build: says to run `npm run build` in web/.
std::string not_built_page(const std::string& web_root);

// The default web root: $RMGS_WEB_ROOT, else <exe dir>/../share/rmgs/web (installed), else
// the source tree's web/dist (RMGS_SOURCE_WEB_DIST, compiled in). May not exist.
std::string default_web_root();

}  // namespace rmgs::viewer
