#include "viewer/web_files.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>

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

namespace {

constexpr std::uintmax_t kMaxWebFileBytes = 64u << 20;

bool allowed_segment(const std::string& s) {
  if (s.empty() || s[0] == '.') return false;  // "//", ".", "..", hidden files
  for (const char c : s)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f || c == '\\') return false;
  return true;
}

// Whether `inner` is `outer` or below it, component by component (both canonical).
bool lies_within(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i)
    if (i == inner.end() || *i != *o) return false;
  return true;
}

// The whole regular file at `file`, or nullopt (not a regular file, too big, unreadable).
// O_NOFOLLOW: the canonical path has no symlink left, so one appearing now is refused.
std::optional<std::string> read_regular_file(const fs::path& file) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) return std::nullopt;
  struct stat st {};
  std::optional<std::string> body;
  if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) &&
      std::uintmax_t(st.st_size) <= kMaxWebFileBytes) {
    std::string bytes(std::size_t(st.st_size), '\0');
    std::size_t got = 0;
    while (got < bytes.size()) {
      const ssize_t n = ::read(fd, bytes.data() + got, bytes.size() - got);
      if (n <= 0) break;
      got += std::size_t(n);
    }
    if (got == bytes.size()) body = std::move(bytes);
  }
  ::close(fd);
  return body;
}

}  // namespace

std::optional<std::string> web_relative_path(const std::string& path) {
  if (path.empty() || path[0] != '/') return std::nullopt;
  if (path == "/") return std::string("index.html");
  std::string rel;
  std::size_t at = 1;
  for (;;) {
    const std::size_t slash = path.find('/', at);
    const std::string segment = path.substr(at, slash == std::string::npos ? slash : slash - at);
    if (!allowed_segment(segment)) return std::nullopt;
    rel += (rel.empty() ? "" : "/") + segment;
    if (slash == std::string::npos) return rel;
    at = slash + 1;
  }
}

WebFileResult read_web_file(const std::string& web_root, const std::string& path) {
  WebFileResult r;
  std::error_code ec;
  const fs::path root = web_root.empty() ? fs::path() : fs::canonical(web_root, ec);
  if (web_root.empty() || ec || !fs::is_regular_file(root / "index.html", ec)) {
    r.error = WebFileError::kNotBuilt;
    return r;
  }
  const std::optional<std::string> rel = web_relative_path(path);
  if (!rel) return r;
  const fs::path file = fs::canonical(root / *rel, ec);
  if (ec || !lies_within(file, root)) return r;
  if (std::optional<std::string> body = read_regular_file(file))
    r.file = WebFile{std::move(*body), content_type_of(file.string())};
  return r;
}

std::string not_built_page() {
  return "<!doctype html><html><head><meta charset=\"utf-8\"><title>RMGS viewer not built"
         "</title></head><body><h1>The RMGS web viewer is not built</h1><p>The server's web "
         "root holds no <code>index.html</code> (its log names the folder). Run <code>npm ci "
         "&amp;&amp; npm run build</code> in <code>web/</code> "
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
