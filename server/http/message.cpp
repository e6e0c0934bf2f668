#include "http/message.hpp"

#include <algorithm>
#include <cctype>

#include "grainflow/api/json_input.hpp"

namespace grainflow::server {

Response json_response(const Request& request, http::status status, const nlohmann::json& body) {
  Response response{status, request.version()};
  response.set(http::field::server, "grainflowd");
  response.set(http::field::content_type, "application/json");
  response.set(http::field::cache_control, "no-store");
  response.keep_alive(request.keep_alive());
  // Client text (a query value, a field name) can be invalid UTF-8: it is written with U+FFFD in its
  // place rather than making dump() throw.
  response.body() = body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  response.prepare_payload();
  return response;
}

Response error_response(const Request& request, http::status status, std::string_view message,
                        const nlohmann::json& extra) {
  nlohmann::json body = extra;
  body["error"] = std::string(message);
  return json_response(request, status, body);
}

bool is_json_media_type(std::string_view content_type) {
  std::string_view type = content_type.substr(0, content_type.find(';'));
  while (!type.empty() && (type.back() == ' ' || type.back() == '\t')) type.remove_suffix(1);
  while (!type.empty() && (type.front() == ' ' || type.front() == '\t')) type.remove_prefix(1);
  constexpr std::string_view json = "application/json";
  return type.size() == json.size() && std::equal(type.begin(), type.end(), json.begin(), [](char a, char b) {
           return std::tolower(static_cast<unsigned char>(a)) == b;
         });
}

std::optional<Response> parse_json_body(const Request& request, nlohmann::json& body) {
  const auto type = request[http::field::content_type];
  if (!is_json_media_type(std::string_view(type.data(), type.size())))
    return error_response(request, http::status::unsupported_media_type,
                          "the request body must be JSON (Content-Type: application/json)");
  try {
    body = api::parse_json_input(request.body());
  } catch (const api::JsonInputError& e) {
    return error_response(request, http::status::bad_request,
                          std::string("the request body is not valid JSON: ") + e.what());
  }
  return std::nullopt;
}

std::string_view request_path(const Request& request) {
  const std::string_view target(request.target().data(), request.target().size());
  return target.substr(0, target.find('?'));
}

namespace {

// The path with empty and "." segments dropped: what the client probably meant, for the message.
std::string suggested_path(std::string_view path) {
  std::string out;
  std::size_t start = 0;
  while (start <= path.size()) {
    const std::size_t end = std::min(path.find('/', start), path.size());
    const std::string_view segment = path.substr(start, end - start);
    if (!segment.empty() && segment != ".") out += "/" + std::string(segment);
    start = end + 1;
  }
  return out.empty() ? "/" : out;
}

}  // namespace

std::string non_canonical_path(std::string_view path) {
  constexpr std::size_t max_shown = 128;
  if (path.empty() || path.front() != '/')
    return "the request target must be a path starting with \"/\" (origin form)";
  for (const char c : path)
    if (static_cast<unsigned char>(c) <= 0x20 || static_cast<unsigned char>(c) >= 0x7f)
      return "the path holds a byte outside printable ASCII; escapes and such bytes are not used by any "
             "route";
  if (path == "/") return "";
  bool problem = path.back() == '/' || path.find("//") != std::string_view::npos;
  for (std::size_t start = 1; !problem && start <= path.size();) {
    const std::size_t end = std::min(path.find('/', start), path.size());
    const std::string_view segment = path.substr(start, end - start);
    problem = segment == "." || segment == "..";
    start = end + 1;
  }
  if (!problem) return "";
  if (path.find("..") != std::string_view::npos) return "the path holds a \"..\" segment";
  const std::string suggestion = suggested_path(path);
  return "the path is not in canonical form (an empty or \".\" segment, or a trailing \"/\"); did you mean " +
         (suggestion.size() <= max_shown ? suggestion : suggestion.substr(0, max_shown) + "...") + "?";
}

namespace {

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::string_view query_string(const Request& request) {
  const std::string_view target(request.target().data(), request.target().size());
  const std::size_t q = target.find('?');
  return q == std::string_view::npos ? std::string_view{} : target.substr(q + 1);
}

// Calls f(raw name, raw value, has "=") for every non-empty "&"-separated pair; stops when f returns true.
template <class F>
void for_each_pair(std::string_view query, F&& f) {
  while (!query.empty()) {
    const std::size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    if (!pair.empty()) {
      const std::size_t eq = pair.find('=');
      const std::string_view value = eq == std::string_view::npos ? std::string_view{} : pair.substr(eq + 1);
      if (f(pair.substr(0, eq), value, eq != std::string_view::npos)) return;
    }
    if (amp == std::string_view::npos) break;
    query.remove_prefix(amp + 1);
  }
}

// A name for messages: the raw text, shortened (it comes from the client).
std::string shown(std::string_view raw) {
  constexpr std::size_t max = 64;
  return raw.size() <= max ? std::string(raw) : std::string(raw.substr(0, max)) + "...";
}

}  // namespace

std::string url_decode(std::string_view text, std::string_view parameter) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '+') {
      out.push_back(' ');
    } else if (c == '%') {
      const int hi = i + 1 < text.size() ? hex_digit(text[i + 1]) : -1;
      const int lo = i + 2 < text.size() ? hex_digit(text[i + 2]) : -1;
      if (hi < 0 || lo < 0)
        throw QueryError(std::string(parameter),
                         "query parameter \"" + std::string(parameter) + "\": malformed escape \"" +
                             shown(text.substr(i, 3)) + "\" at offset " + std::to_string(i) +
                             " (a % must be followed by two hex digits, 0-9 A-F; write %25 for a literal %)");
      const char byte = static_cast<char>(hi * 16 + lo);
      if (byte == '\0')
        throw QueryError(std::string(parameter),
                         "query parameter \"" + std::string(parameter) + "\": %00 (NUL) is not allowed");
      out.push_back(byte);
      i += 2;
    } else {
      out.push_back(c);
    }
  }
  return out;
}

std::string query_error(const Request& request) {
  std::string error;
  for_each_pair(query_string(request), [&](std::string_view raw_name, std::string_view raw_value, bool) {
    try {
      const std::string name = url_decode(raw_name, shown(raw_name));
      url_decode(raw_value, shown(name));
    } catch (const QueryError& e) {
      error = e.what();
      return true;
    }
    return false;
  });
  return error;
}

std::string query_parameter(const Request& request, std::string_view name) {
  std::string found;
  for_each_pair(query_string(request),
                [&](std::string_view raw_name, std::string_view raw_value, bool has_eq) {
                  if (url_decode(raw_name, shown(raw_name)) != name) return false;
                  found = has_eq ? url_decode(raw_value, name) : std::string("1");
                  return true;
                });
  return found;
}

}  // namespace grainflow::server
