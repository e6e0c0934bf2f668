#pragma once
// Route table: method + path pattern ("/api/v1/jobs/{id}") -> handler. Handling a request is a pure
// function from request to response, so routes are tested without sockets.
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "http/message.hpp"
#include "http/stream.hpp"

namespace grainflow::server {

using PathParams = std::map<std::string, std::string>;
using Handler = std::function<Response(const Request&, const PathParams&)>;
// A route that may answer with a stream (Server-Sent Events).
using StreamHandler = std::function<Reply(const Request&, const PathParams&)>;

class Router {
 public:
  void add(http::verb method, std::string pattern, Handler handler);
  void add_stream(http::verb method, std::string pattern, StreamHandler handler);
  // 404 for an unknown path, 405 (with Allow) for a known path with another method.
  Reply dispatch(const Request& request) const;
  // dispatch() without the stream (a streaming route answers its headers only): for route tests.
  Response handle(const Request& request) const { return dispatch(request).response; }
  // Every registered "METHOD pattern", for the OpenAPI consistency test.
  std::vector<std::string> routes() const;

 private:
  struct Route {
    http::verb method;
    std::string pattern;
    std::vector<std::string> segments;
    StreamHandler handler;
  };
  Reply route(const Request& request) const;  // dispatch() before answer_head()
  std::vector<Route> routes_;
};

}  // namespace grainflow::server
