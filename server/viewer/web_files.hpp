// The built web app (web/dist) served as files: which URL paths may name a file, content
// types, and the page shown when the app was never built.
#pragma once

#include <optional>
#include <string>

namespace rmgs::viewer {

struct WebFile {
  std::string body;
  std::string content_type;
};

enum class WebFileError { kNotFound, kNotBuilt };

// The file under `web_root` for the URL path `path` (already percent-decoded, no query; "/"
// is index.html). Only a regular file whose canonical path (symlinks followed) lies inside
// the canonical web root is ever read. Everything else is kNotFound, never a read outside:
// a path not starting with '/', an empty segment ("//", a trailing '/'), a segment "." or
// "..", a hidden segment (".x"), a backslash, a NUL or another control character, a
// symlink that leads out of the root, a directory, a file over 64 MiB. kNotBuilt when
// `web_root` holds no index.html. Reads the whole file (the app is a few MB).
struct WebFileResult {
  std::optional<WebFile> file;
  WebFileError error = WebFileError::kNotFound;
};
WebFileResult read_web_file(const std::string& web_root, const std::string& path);

// The path relative to the web root that the URL path `path` names ("index.html" for "/"),
// or nullopt when the rules above refuse it. Pure string work, no file system access.
std::optional<std::string> web_relative_path(const std::string& path);

// Content type by extension (html, js, mjs, css, json, wasm, svg, png, jpg, ico, map,
// txt, woff2); application/octet-stream otherwise.
std::string content_type_of(const std::string& path);

// The 503 page for a missing build: says to run `npm run build` in web/. It names no
// server-side path (the server's log does).
std::string not_built_page();

// The default web root: $RMGS_WEB_ROOT, else <exe dir>/../share/rmgs/web (installed), else
// the source tree's web/dist (RMGS_SOURCE_WEB_DIST, compiled in). May not exist.
std::string default_web_root();

}  // namespace rmgs::viewer
