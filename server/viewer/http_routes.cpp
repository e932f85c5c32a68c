#include "viewer/http_routes.hpp"

#include <exception>

#include "viewer/web_files.hpp"

namespace rmgs::viewer {
namespace {

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::string percent_decode(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '+') {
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

bool equal_constant_time(const std::string& a, const std::string& b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < a.size(); ++i)
    diff |= std::uint8_t(a[i]) ^ std::uint8_t(i < b.size() ? b[i] : 0);
  return diff == 0;
}

HttpResponse text_response(const HttpRequest& req, http::status status, std::string body,
                           const std::string& type) {
  HttpResponse res{status, req.version()};
  res.set(http::field::server, "rmgs-server");
  res.set(http::field::content_type, type);
  res.set(http::field::cache_control, "no-store");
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
  t.path = percent_decode(target.substr(0, q));
  if (q == std::string::npos) return t;
  const std::string query = target.substr(q + 1);
  std::size_t at = 0;
  while (at <= query.size()) {
    const auto amp = query.find('&', at);
    const std::string part = query.substr(at, amp == std::string::npos ? amp : amp - at);
    if (!part.empty()) {
      const auto eq = part.find('=');
      t.query[percent_decode(part.substr(0, eq))] =
          eq == std::string::npos ? "" : percent_decode(part.substr(eq + 1));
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
        equal_constant_time(v.substr(bearer.size()), token))
      return true;
  }
  const SplitTarget t = split_target(std::string(req.target()));
  const auto q = t.query.find("token");
  return q != t.query.end() && equal_constant_time(q->second, token);
}

HttpResponse json_response(const HttpRequest& req, http::status status,
                           const nlohmann::json& body) {
  return text_response(req, status, body.dump() + "\n", "application/json");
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
    switch (f.error) {
      case WebFileError::kBadPath:
        return text_response(req, http::status::bad_request, "bad path\n", "text/plain");
      case WebFileError::kNotBuilt:
        return text_response(req, http::status::service_unavailable,
                             not_built_page(options.web_root), "text/html; charset=utf-8");
      case WebFileError::kNotFound:
        break;
    }
    return text_response(req, http::status::not_found, "not found: " + t.path + "\n", "text/plain");
  } catch (const std::exception& e) {
    return error_json(req, http::status::internal_server_error, e.what());
  }
}

}  // namespace rmgs::viewer
