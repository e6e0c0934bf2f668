#pragma once
// HTTP message types of grainflowd and the JSON response helpers every route uses.
#include <optional>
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

// Reads a JSON request body: 415 unless Content-Type is application/json, 400 when it does not parse.
// Returns the error response, or std::nullopt with `body` filled.
std::optional<Response> parse_json_body(const Request& request, nlohmann::json& body);

// Path without the query string, and one query parameter's value ("" when absent).
std::string_view request_path(const Request& request);
std::string query_parameter(const Request& request, std::string_view name);

}  // namespace grainflow::server
