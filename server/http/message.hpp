#pragma once
// HTTP message types of grainflowd and the JSON response helpers every route uses.
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include <boost/beast/http.hpp>
#include <nlohmann/json.hpp>

namespace grainflow::server {

namespace http = boost::beast::http;
using Request = http::request<http::string_body>;
using Response = http::response<http::string_body>;

// A JSON response with the request's HTTP version and keep-alive.
Response json_response(const Request& request, http::status status, const nlohmann::json& body);

// {"error": message, ...extra} — the one shape of every error the API returns.
Response error_response(const Request& request, http::status status, std::string_view message,
                        const nlohmann::json& extra = nlohmann::json::object());

// True for "application/json" in any case, with or without parameters ("; charset=utf-8"): media types
// are case-insensitive (RFC 9110 8.3.1).
bool is_json_media_type(std::string_view content_type);

// Reads a JSON request body: 415 unless Content-Type is application/json, 400 when it does not parse,
// nests deeper than api::JsonInputLimits allows, or holds a number outside the double range.
// Returns the error response, or std::nullopt with `body` filled.
std::optional<Response> parse_json_body(const Request& request, nlohmann::json& body);

// Path without the query string.
std::string_view request_path(const Request& request);

// "" when `path` is in the one form that routing and every policy check (token, quota, space) compare
// against: it starts with "/", has no empty segment ("//", a trailing "/" after anything but the root), no
// "." or ".." segment and only printable ASCII. Otherwise what is wrong with it, for a 400: two spellings
// of one resource could otherwise be treated differently. Path segments are never %-decoded (the router
// compares them as sent and every path parameter is checked against its server-made form), so an escape
// names no other resource: "/api/v1/%6aobs" is 404, and "/api/v1/jobs/..%2Fx" is not a job id.
std::string non_canonical_path(std::string_view path);

// Query strings (application/x-www-form-urlencoded): "+" is a space and %XX a byte (hex digits of either
// case), in names and values alike. A malformed escape ("%" not followed by two hex digits) or an escaped
// NUL byte (%00) makes the query invalid.
class QueryError : public std::invalid_argument {
 public:
  QueryError(std::string parameter, const std::string& message)
      : std::invalid_argument(message), parameter_(std::move(parameter)) {}
  const std::string& parameter() const { return parameter_; }

 private:
  std::string parameter_;
};

// Decodes one name or value; throws QueryError naming `parameter` when malformed.
std::string url_decode(std::string_view text, std::string_view parameter);

// The first problem of the request's query string ("" when it decodes): the message names the parameter
// and says what is allowed. The router answers 400 with it before any route runs.
std::string query_error(const Request& request);

// One query parameter's decoded value: "" when absent, "1" when present without "=" (?force). The first
// occurrence wins. Throws QueryError when the query string is malformed.
std::string query_parameter(const Request& request, std::string_view name);

}  // namespace grainflow::server
