#include "viewer/web_files.hpp"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace rmgs::viewer {
namespace fs = std::filesystem;

std::string content_type_of(const std::string& path) {
  const std::string ext = fs::path(path).extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".json" || ext == ".map") return "application/json";
  if (ext == ".wasm") return "application/wasm";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".png") return "image/png";
  if (ext == ".jpg" || ext == ".jpeg") return "image/jpeg";
  if (ext == ".ico") return "image/x-icon";
  if (ext == ".txt") return "text/plain; charset=utf-8";
  if (ext == ".woff2") return "font/woff2";
  return "application/octet-stream";
}

WebFileResult read_web_file(const std::string& web_root, const std::string& path) {
  WebFileResult r;
  if (path.empty() || path[0] != '/' || path.find("..") != std::string::npos ||
      path.find('\\') != std::string::npos || path.find('\0') != std::string::npos) {
    r.error = WebFileError::kBadPath;
    return r;
  }
  std::error_code ec;
  if (web_root.empty() || !fs::is_regular_file(fs::path(web_root) / "index.html", ec)) {
    r.error = WebFileError::kNotBuilt;
    return r;
  }
  const std::string rel = path == "/" ? "index.html" : path.substr(1);
  const fs::path file = fs::path(web_root) / rel;
  if (!fs::is_regular_file(file, ec)) {
    r.error = WebFileError::kNotFound;
    return r;
  }
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  if (!in.good() && !in.eof()) {
    r.error = WebFileError::kNotFound;
    return r;
  }
  r.file = WebFile{s.str(), content_type_of(file.string())};
  return r;
}

std::string not_built_page(const std::string& web_root) {
  return "<!doctype html><html><head><meta charset=\"utf-8\"><title>RMGS viewer not built"
         "</title></head><body><h1>The RMGS web viewer is not built</h1><p>No <code>"
         "index.html</code> in <code>" +
         (web_root.empty() ? std::string("(no web root)") : web_root) +
         "</code>. Run <code>npm ci &amp;&amp; npm run build</code> in <code>web/</code> "
         "(or pass <code>--web-root</code> to rmgs-server). The JSON API under "
         "<code>/api/v1/</code> and the WebSocket <code>/ws</code> work without it.</p>"
         "</body></html>\n";
}

std::string default_web_root() {
  if (const char* env = std::getenv("RMGS_WEB_ROOT"); env && *env) return env;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path() / ".." / "share" / "rmgs" / "web";
    if (fs::is_regular_file(installed / "index.html", ec)) return installed.lexically_normal();
  }
#ifdef RMGS_SOURCE_WEB_DIST
  return RMGS_SOURCE_WEB_DIST;
#else
  return "";
#endif
}

}  // namespace rmgs::viewer
