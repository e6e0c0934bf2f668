// Fuzz target: the daemon's request routing and query decoding, without sockets. The input is split into a
// request: the first byte picks the method (and, with its high bit, HTTP/1.0), the first line is the target,
// the following lines up to an empty one are "Name: value" headers, the rest is the body. The route table
// is the daemon's: the real spec and static routes (a small dashboard fixture), /healthz, and stubs at the
// real patterns of the job, sweep, result and event routes that read the query parameters and the body the
// way those routes do before they reach the job store. Checked: nothing throws, no 5xx, a JSON response's
// body parses (an error is {"error": string}), Content-Length is the body's size, HEAD has no body, a 405
// lists Allow; and the free functions of http/message.hpp agree with each other.
#include <array>
#include <charconv>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <memory>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "grainflow/api/presets.hpp"
#include "grainflow/api/spec_io.hpp"
#include "http/message.hpp"
#include "http/router.hpp"
#include "routes/spec_routes.hpp"
#include "routes/static_routes.hpp"

namespace {

using namespace grainflow::server;
namespace api = grainflow::api;
using nlohmann::json;

void check(bool condition, const char* invariant) {
  if (condition) return;
  std::fprintf(stderr, "fuzz_router: invariant broken: %s\n", invariant);
  std::abort();
}

// A number query parameter as the job list reads it; the raw text is quoted in the error.
void number_parameter(const Request& request, const std::string& name, std::string& error) {
  const std::string text = query_parameter(request, name);
  if (text.empty()) return;
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || ptr != text.data() + text.size())
    error = name + ": \"" + text + "\" is not a number";
}

// POST /api/v1/jobs, POST /api/v1/sweeps: the body through the spec reader, answered as ?dry_run=1 is.
Response submit_stub(const Request& request) {
  json body;
  if (auto failure = parse_json_body(request, body)) return *failure;
  api::SpecRequest spec_request;
  api::SpecReport report = api::request_from_json(body, spec_request);
  api::JobSpec spec;
  if (report.ok()) report.merge(api::build_spec(spec_request, spec));
  if (!report.ok())
    return error_response(request, http::status::bad_request, "the job spec is invalid", report.to_json());
  const bool dry_run = query_parameter(request, "dry_run") == "1";
  const bool force = query_parameter(request, "force") == "1";
  return json_response(request, dry_run ? http::status::ok : http::status::created,
                       {{"valid", true},
                        {"spec", api::to_json(spec)},
                        {"spec_hash", api::spec_hash(spec)},
                        {"force", force},
                        {"warnings", report.to_json()["warnings"]}});
}

// GET /api/v1/jobs: the filters of the job list; a bad value is quoted back in a 400.
Response list_stub(const Request& request) {
  std::string error;
  if (const auto status = query_parameter(request, "status"); !status.empty() && status != "queued")
    error = "status: \"" + status + "\" is not one of queued, running, succeeded, failed, cancelled";
  (void)query_parameter(request, "preset");
  (void)query_parameter(request, "sweep");
  for (const char* name :
       {"min_aspect_ratio", "max_aspect_ratio", "created_after", "created_before", "limit", "offset"})
    number_parameter(request, name, error);
  if (const auto sub = query_parameter(request, "submerged"); !sub.empty() && sub != "true" && sub != "false")
    error = "submerged: \"" + sub + "\" is not true or false";
  if (!error.empty()) return error_response(request, http::status::bad_request, error);
  return json_response(request, http::status::ok, {{"jobs", json::array()}, {"total", 0}});
}

// Any route with an {id}: the store has no jobs, so the id (a raw path segment) is quoted in a 404.
Response no_such_stub(const Request& request, const PathParams& params, std::string_view what) {
  std::string message = std::string(what);
  for (const auto& [name, value] : params) message += " " + name + "=" + value;
  (void)query_parameter(request, "format");
  return error_response(request, http::status::not_found, message);
}

Reply stream_stub(const Request& request, const PathParams& params) {
  (void)query_parameter(request, "sweep");
  (void)query_parameter(request, "last_event_id");
  if (!params.empty()) return {no_such_stub(request, params, "no job"), nullptr};
  Response head{http::status::ok, request.version()};
  head.set(http::field::content_type, "text/event-stream");
  head.keep_alive(false);
  auto stream = std::make_shared<StreamQueue>(4096);
  stream->push(": hello\n\n");
  return {std::move(head), std::move(stream)};
}

struct Service {
  StaticFiles files{GRAINFLOW_FUZZ_DASHBOARD_DIR};
  Router router;

  Service() {
    router.add(http::verb::get, "/healthz", [](const Request& request, const PathParams&) {
      return json_response(request, http::status::ok, {{"status", "ok"}});
    });
    add_spec_routes(router);
    add_static_routes(router, files);
    router.add(http::verb::get, "/metrics", [](const Request& request, const PathParams&) {
      Response r{http::status::ok, request.version()};
      r.set(http::field::content_type, "text/plain; version=0.0.4");
      r.body() = "grainflow_workers_busy 0\n";
      r.prepare_payload();
      return r;
    });
    const auto submit = [](const Request& request, const PathParams&) { return submit_stub(request); };
    const auto missing = [](const Request& request, const PathParams& params) {
      return no_such_stub(request, params, "no such job or sweep:");
    };
    router.add(http::verb::post, "/api/v1/jobs", submit);
    router.add(http::verb::get, "/api/v1/jobs",
               [](const Request& request, const PathParams&) { return list_stub(request); });
    router.add(http::verb::post, "/api/v1/sweeps", submit);
    for (const char* pattern :
         {"/api/v1/jobs/{id}", "/api/v1/jobs/{id}/series", "/api/v1/jobs/{id}/snapshots",
          "/api/v1/jobs/{id}/snapshots/{k}", "/api/v1/jobs/{id}/profiles", "/api/v1/jobs/{id}/result.h5",
          "/api/v1/sweeps/{id}"})
      router.add(http::verb::get, pattern, missing);
    router.add(http::verb::post, "/api/v1/jobs/{id}/cancel", missing);
    router.add_stream(http::verb::get, "/api/v1/events", stream_stub);
    router.add_stream(http::verb::get, "/api/v1/jobs/{id}/events", stream_stub);
  }
};

constexpr std::array<http::verb, 8> methods = {http::verb::get,   http::verb::head,    http::verb::post,
                                               http::verb::put,   http::verb::delete_, http::verb::options,
                                               http::verb::patch, http::verb::connect};

http::verb method_of(unsigned char byte) {
  switch (byte & 0x7f) {
    case 'G':
      return http::verb::get;
    case 'H':
      return http::verb::head;
    case 'P':
      return http::verb::post;
    case 'U':
      return http::verb::put;
    case 'D':
      return http::verb::delete_;
    case 'O':
      return http::verb::options;
    default:
      return methods[(byte & 0x7f) % methods.size()];
  }
}

bool token_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
         std::string_view("!#$%&'*+-.^_`|~").find(c) != std::string_view::npos;
}

// Takes one line (without "\n" and a trailing "\r") off the front of `rest`.
std::string_view take_line(std::string_view& rest) {
  const std::size_t nl = rest.find('\n');
  std::string_view line = rest.substr(0, nl);
  rest = nl == std::string_view::npos ? std::string_view{} : rest.substr(nl + 1);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  return line;
}

// The request as the HTTP parser would hand it over: header names are tokens, values have no line breaks
// or surrounding blanks.
Request build_request(std::string_view input) {
  Request request;
  request.method(method_of(static_cast<unsigned char>(input.front())));
  request.version((static_cast<unsigned char>(input.front()) & 0x80) ? 10 : 11);
  input.remove_prefix(1);
  const std::string_view target = take_line(input);
  request.target(target.empty() ? boost::beast::string_view("/")
                                : boost::beast::string_view(target.data(), target.size()));
  for (int i = 0; i < 16 && !input.empty(); ++i) {
    const std::string_view line = take_line(input);
    if (line.empty()) break;
    const std::size_t colon = line.find(':');
    if (colon == 0 || colon == std::string_view::npos || colon > 64) continue;
    const std::string_view name = line.substr(0, colon);
    bool ok = true;
    for (const char c : name) ok = ok && token_char(c);
    if (!ok) continue;
    std::string_view value = line.substr(colon + 1);
    while (!value.empty() && (value.front() == ' ' || value.front() == '\t')) value.remove_prefix(1);
    while (!value.empty() && (value.back() == ' ' || value.back() == '\t')) value.remove_suffix(1);
    request.insert(boost::beast::string_view(name.data(), name.size()),
                   boost::beast::string_view(value.data(), value.size()));
  }
  request.body() = std::string(input);  // headers stay as sent (Content-Length, Transfer-Encoding)
  return request;
}

// The free functions of http/message.hpp on this request.
void check_message_functions(const Request& request) {
  const std::string_view target(request.target().data(), request.target().size());
  const std::string_view path = request_path(request);
  check(target.substr(0, path.size()) == path && path.find('?') == std::string_view::npos,
        "request_path is the target up to the query");
  try {
    const std::string decoded = url_decode(target, "target");
    check(decoded.size() <= target.size(), "url_decode never grows its input");
  } catch (const QueryError& e) {
    check(e.parameter() == "target", "QueryError names the parameter it was given");
  }
  const std::string error = query_error(request);
  const std::size_t q = target.find('?');
  std::string first_name = "dry_run";
  if (q != std::string_view::npos) {
    const std::string_view query = target.substr(q + 1);
    first_name = std::string(query.substr(0, std::min(query.find('&'), query.find('='))));
  }
  for (const std::string& name : {first_name, std::string("dry_run"), std::string("status")}) {
    try {
      (void)query_parameter(request, name);
    } catch (const QueryError&) {
      check(!error.empty(), "query_parameter throws only where query_error reports a problem");
    }
  }
  json body;
  if (auto failure = parse_json_body(request, body)) {
    const auto status = failure->result();
    check(status == http::status::bad_request || status == http::status::unsupported_media_type,
          "parse_json_body answers 400 or 415");
  }
}

void check_response(const Request& request, const Reply& reply) {
  const Response& response = reply.response;
  const unsigned status = response.result_int();
  check(status >= 200 && status < 500, "a status from 200 to 499");
  if (status == 405) check(!response[http::field::allow].empty(), "a 405 lists Allow");
  if (request.method() == http::verb::head) {
    check(response.body().empty() && !reply.stream, "HEAD has no body and no stream");
    return;
  }
  if (reply.stream) return;
  const auto length = response[http::field::content_length];
  if (status != 304)
    check(length == std::to_string(response.body().size()), "Content-Length is the body's size");
  const auto type = response[http::field::content_type];
  if (std::string_view(type.data(), type.size()) == "application/json") {
    const json body = json::parse(response.body(), nullptr, false);
    check(!body.is_discarded(), "a JSON response's body parses");
    if (status >= 400)
      check(body.is_object() && body.contains("error") && body["error"].is_string(),
            "an error is {\"error\": string}");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0 || size > 64 * 1024) return -1;  // -1: not added to the corpus
  static const Service service;
  const Request request = build_request(std::string_view(reinterpret_cast<const char*>(data), size));
  try {
    check_message_functions(request);
    Reply reply = service.router.dispatch(request);
    check_response(request, reply);
    if (reply.stream) reply.stream->abort();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_router: exception escaped: %s\n", e.what());
    std::abort();
  }
  return 0;
}
