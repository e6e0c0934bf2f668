#include "http/message.hpp"

namespace grainflow::server {

Response json_response(const Request& request, http::status status, const nlohmann::json& body) {
  Response response{status, request.version()};
  response.set(http::field::server, "grainflowd");
  response.set(http::field::content_type, "application/json");
  response.set(http::field::cache_control, "no-store");
  response.keep_alive(request.keep_alive());
  response.body() = body.dump() + "\n";
  response.prepare_payload();
  return response;
}

Response error_response(const Request& request, http::status status, std::string_view message,
                        const nlohmann::json& extra) {
  nlohmann::json body = extra;
  body["error"] = std::string(message);
  return json_response(request, status, body);
}

std::optional<Response> parse_json_body(const Request& request, nlohmann::json& body) {
  const auto type = request[http::field::content_type];
  const std::string_view value(type.data(), type.size());
  if (value.substr(0, value.find(';')) != "application/json")
    return error_response(request, http::status::unsupported_media_type,
                          "the request body must be JSON (Content-Type: application/json)");
  try {
    body = nlohmann::json::parse(request.body());
  } catch (const nlohmann::json::parse_error& e) {
    return error_response(request, http::status::bad_request,
                          std::string("the request body is not valid JSON: ") + e.what());
  }
  return std::nullopt;
}

std::string_view request_path(const Request& request) {
  const std::string_view target(request.target().data(), request.target().size());
  return target.substr(0, target.find('?'));
}

std::string query_parameter(const Request& request, std::string_view name) {
  const std::string_view target(request.target().data(), request.target().size());
  const std::size_t q = target.find('?');
  if (q == std::string_view::npos) return {};
  std::string_view query = target.substr(q + 1);
  while (!query.empty()) {
    const std::size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    const std::size_t eq = pair.find('=');
    if (pair.substr(0, eq) == name)
      return std::string(eq == std::string_view::npos ? "1" : pair.substr(eq + 1));
    if (amp == std::string_view::npos) break;
    query.remove_prefix(amp + 1);
  }
  return {};
}

}  // namespace grainflow::server
