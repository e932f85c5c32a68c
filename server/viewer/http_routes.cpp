#include "viewer/http_routes.hpp"

#include <exception>

#include "core/log.hpp"
#include "core/remote_text.hpp"
#include "core/secret.hpp"
#include "viewer/web_files.hpp"

namespace rmgs::viewer {
namespace {

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// `plus_is_space`: a query's form encoding; in a path '+' is itself.
std::string percent_decode(const std::string& s, bool plus_is_space) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '+' && plus_is_space) {
      out += ' ';
    } else if (s[i] == '%' && i + 2 < s.size() && hex_digit(s[i + 1]) >= 0 &&
               hex_digit(s[i + 2]) >= 0) {
      out += char(hex_digit(s[i + 1]) * 16 + hex_digit(s[i + 2]));
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

HttpResponse text_response(const HttpRequest& req, http::status status, std::string body,
                           const std::string& type) {
  HttpResponse res{status, req.version()};
  res.set(http::field::server, "rmgs-server");
  res.set(http::field::content_type, type);
  res.set(http::field::cache_control, "no-store");
  res.set("X-Content-Type-Options", "nosniff");
  res.keep_alive(req.keep_alive());
  res.body() = std::move(body);
  res.prepare_payload();
  return res;
}

HttpResponse error_json(const HttpRequest& req, http::status status, const std::string& what) {
  return json_response(req, status, {{"error", what}});
}

HttpResponse answer_api(const HttpRequest& req, const std::string& path, Catalog& catalog) {
  using nlohmann::json;
  const std::string sessions_prefix = "/api/v1/sessions/";
  if (path == "/api/v1/sessions")
    return json_response(req, http::status::ok, {{"sessions", catalog.sessions()}});
  if (path == "/api/v1/maps")
    return json_response(req, http::status::ok, {{"maps", catalog.maps()}});
  if (path == "/api/v1/default") {
    json body = json::object();
    if (const auto t = catalog.default_target())
      body[t->kind == Target::Kind::kSession ? "session" : "map"] = t->id;
    return json_response(req, http::status::ok, body);
  }
  if (path.compare(0, sessions_prefix.size(), sessions_prefix) == 0 &&
      path.size() > sessions_prefix.size()) {
    const std::string id = path.substr(sessions_prefix.size());
    if (const auto s = catalog.session(id)) return json_response(req, http::status::ok, *s);
    return error_json(req, http::status::not_found, "unknown session " + id);
  }
  return error_json(req, http::status::not_found, "no API endpoint " + path);
}

}  // namespace

SplitTarget split_target(const std::string& target) {
  SplitTarget t;
  const auto q = target.find('?');
  t.path = percent_decode(target.substr(0, q), false);
  if (q == std::string::npos) return t;
  const std::string query = target.substr(q + 1);
  std::size_t at = 0;
  while (at <= query.size()) {
    const auto amp = query.find('&', at);
    const std::string part = query.substr(at, amp == std::string::npos ? amp : amp - at);
    if (!part.empty()) {
      const auto eq = part.find('=');
      t.query[percent_decode(part.substr(0, eq), true)] =
          eq == std::string::npos ? "" : percent_decode(part.substr(eq + 1), true);
    }
    if (amp == std::string::npos) break;
    at = amp + 1;
  }
  return t;
}

bool authorized(const HttpRequest& req, const std::string& token) {
  if (token.empty()) return true;
  const auto auth = req.find(http::field::authorization);
  if (auth != req.end()) {
    const std::string v(auth->value());
    const std::string bearer = "Bearer ";
    if (v.compare(0, bearer.size(), bearer) == 0 &&
        core::equal_secret(v.substr(bearer.size()), token))
      return true;
  }
  const SplitTarget t = split_target(std::string(req.target()));
  const auto q = t.query.find("token");
  return q != t.query.end() && core::equal_secret(q->second, token);
}

HttpResponse json_response(const HttpRequest& req, http::status status,
                           const nlohmann::json& body) {
  // replace: a request path that is not UTF-8 is echoed in errors; it must not make the
  // answer itself fail (the fuzz target found that as a 500).
  return text_response(req, status,
                       body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n",
                       "application/json");
}

HttpResponse answer_http(const HttpRequest& req, Catalog& catalog, const HttpOptions& options) {
  try {
    const SplitTarget t = split_target(std::string(req.target()));
    const bool api = t.path.compare(0, 5, "/api/") == 0;
    if (req.method() != http::verb::get)
      return error_json(req, http::status::method_not_allowed, "only GET is served");
    if (api) {
      if (!authorized(req, options.token))
        return error_json(req, http::status::unauthorized, "missing or wrong token");
      return answer_api(req, t.path, catalog);
    }
    const WebFileResult f = read_web_file(options.web_root, t.path);
    if (f.file) return text_response(req, http::status::ok, f.file->body, f.file->content_type);
    if (f.error == WebFileError::kNotBuilt)
      return text_response(req, http::status::service_unavailable, not_built_page(),
                           "text/html; charset=utf-8");
    // The same answer for a missing file and a refused path: nothing to learn from it.
    return text_response(req, http::status::not_found, "not found\n", "text/plain");
  } catch (const std::exception& e) {
    spdlog::warn("viewer: {} {}: {}", std::string(req.method_string()), std::string(req.target()),
                 e.what());
    return error_json(req, http::status::internal_server_error, core::without_paths(e.what()));
  }
}

}  // namespace rmgs::viewer
