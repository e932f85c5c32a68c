// The viewer's plain HTTP answers (web/PROTOCOL.md "HTTP" and "Authentication"): the web
// app's files without a token, the JSON API under /api/v1/ with it. The WebSocket upgrade
// is decided by the server (http_server.cpp), which uses authorized() and split_target()
// from here too.
#pragma once

#include <boost/beast/http.hpp>
#include <map>
#include <string>

#include "viewer/catalog.hpp"

namespace rmgs::viewer {

namespace http = boost::beast::http;
using HttpRequest = http::request<http::string_body>;
using HttpResponse = http::response<http::string_body>;

struct HttpOptions {
  std::string token;     // empty: no authentication
  std::string web_root;  // the built web app (web/dist)
};

// A request target split into its path and its query parameters (percent-decoded; a
// malformed escape is kept literally).
struct SplitTarget {
  std::string path;
  std::map<std::string, std::string> query;
};
SplitTarget split_target(const std::string& target);

// Whether the request carries the token (`Authorization: Bearer TOKEN` or `token=TOKEN`);
// always true when `token` is empty. Compared in constant time.
bool authorized(const HttpRequest& req, const std::string& token);

// The answer to a plain (non-upgrade) request. Catalog failures become 500 with the
// message; never throws.
HttpResponse answer_http(const HttpRequest& req, Catalog& catalog, const HttpOptions& options);

// A JSON response with `status`.
HttpResponse json_response(const HttpRequest& req, http::status status, const nlohmann::json& body);

}  // namespace rmgs::viewer
