#pragma once
// Route table: method + path pattern ("/api/v1/jobs/{id}") -> handler. Handling a request is a pure
// function from request to response, so routes are tested without sockets.
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "http/message.hpp"

namespace grainflow::server {

using PathParams = std::map<std::string, std::string>;
using Handler = std::function<Response(const Request&, const PathParams&)>;

class Router {
 public:
  void add(http::verb method, std::string pattern, Handler handler);
  // 404 for an unknown path, 405 (with Allow) for a known path with another method.
  Response handle(const Request& request) const;
  // Every registered "METHOD pattern", for the OpenAPI consistency test.
  std::vector<std::string> routes() const;

 private:
  struct Route {
    http::verb method;
    std::string pattern;
    std::vector<std::string> segments;
    Handler handler;
  };
  std::vector<Route> routes_;
};

}  // namespace grainflow::server
