#include "http/router.hpp"

namespace grainflow::server {
namespace {

std::vector<std::string> split_path(std::string_view path) {
  std::vector<std::string> segments;
  std::size_t start = 0;
  while (start < path.size()) {
    if (path[start] == '/') {
      ++start;
      continue;
    }
    const std::size_t end = path.find('/', start);
    segments.emplace_back(path.substr(start, end == std::string_view::npos ? path.npos : end - start));
    if (end == std::string_view::npos) break;
    start = end;
  }
  return segments;
}

bool match(const std::vector<std::string>& pattern, const std::vector<std::string>& path,
           PathParams& params) {
  if (pattern.size() != path.size()) return false;
  PathParams found;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    const std::string& p = pattern[i];
    if (p.size() > 2 && p.front() == '{' && p.back() == '}')
      found[p.substr(1, p.size() - 2)] = path[i];
    else if (p != path[i])
      return false;
  }
  params = std::move(found);
  return true;
}

}  // namespace

void Router::add(http::verb method, std::string pattern, Handler handler) {
  add_stream(method, std::move(pattern), [h = std::move(handler)](const Request& r, const PathParams& p) {
    return Reply{h(r, p), nullptr};
  });
}

void Router::add_stream(http::verb method, std::string pattern, StreamHandler handler) {
  auto segments = split_path(pattern);
  routes_.push_back(Route{method, std::move(pattern), std::move(segments), std::move(handler)});
}

Reply Router::dispatch(const Request& request) const {
  Reply reply = route(request);
  answer_head(request, reply);
  return reply;
}

Reply Router::route(const Request& request) const {
  // split_path() skips empty segments: only a canonical path may reach the matching below.
  if (const std::string problem = non_canonical_path(request_path(request)); !problem.empty())
    return {error_response(request, http::status::bad_request, problem), nullptr};
  // Every route reads its parameters through query_parameter(): a malformed query is refused here, once.
  if (const std::string error = query_error(request); !error.empty())
    return {error_response(request, http::status::bad_request, error), nullptr};
  const auto path = split_path(request_path(request));
  std::string allowed;
  for (const auto& route : routes_) {
    PathParams params;
    if (!match(route.segments, path, params)) continue;
    if (route.method == request.method() ||
        (request.method() == http::verb::head && route.method == http::verb::get))
      return route.handler(request, params);
    allowed += (allowed.empty() ? "" : ", ") + std::string(http::to_string(route.method));
  }
  if (!allowed.empty()) {
    Response r =
        error_response(request, http::status::method_not_allowed,
                       std::string(request.method_string()) + " is not allowed here; allowed: " + allowed);
    r.set(http::field::allow, allowed);
    return {std::move(r), nullptr};
  }
  return {error_response(request, http::status::not_found,
                         "no such resource: " + std::string(request_path(request))),
          nullptr};
}

std::vector<std::string> Router::routes() const {
  std::vector<std::string> out;
  for (const auto& r : routes_) out.push_back(std::string(http::to_string(r.method)) + " " + r.pattern);
  return out;
}

}  // namespace grainflow::server
