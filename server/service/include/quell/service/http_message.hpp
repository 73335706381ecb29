// Plain request/response values between the HTTP layer (Beast) and the service's routing, so
// that routing is unit-testable without sockets and Beast stays out of the service's files.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace quell::service {

struct HttpRequest {
  using Headers = std::vector<std::pair<std::string, std::string>>;

  std::string method;  ///< "GET", "POST", ...
  std::string target;  ///< as sent: "/api/v1/jobs?limit=5" (percent-encoded)
  Headers headers;     ///< names in lower case
  std::string body;

  /// The first header named `name` (lower case), or nullopt.
  std::optional<std::string_view> header(std::string_view name) const;
};

struct HttpResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::vector<std::pair<std::string, std::string>> headers;  ///< extra: Retry-After, Allow, ...
  std::string body;
  /// Non-empty: the body is this file's content instead, streamed by the HTTP layer with a
  /// bounded buffer (large stored results).
  std::filesystem::path file;
  std::string route;       ///< route template for metrics and logs: "/api/v1/jobs/{id}"
  std::string error_code;  ///< the error's code for the log line; empty on success
  bool head_only = false;  ///< the answer to HEAD: the GET's headers and length, no body
};

/// `body` serialized, content type application/json.
HttpResponse json_response(int status, const nlohmann::json& body);

/// {"error": {"code", "field", "message"}} (C5 error shape; "field" is "" when not about one).
HttpResponse error_response(int status, std::string code, std::string field, std::string message);

}  // namespace quell::service
