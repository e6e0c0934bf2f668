#pragma once
// The CLI's HTTP client for grainflowd: Boost.Beast over one keep-alive TCP connection, http:// only,
// a timeout on every connect, write and read, and errors that say what to do about them.
#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace grainflow::cli {

// http://host[:port][/] — the only form accepted (no TLS, no path prefix, no user info).
struct ServerUrl {
  std::string host;
  std::string port = "80";
  std::string text() const { return "http://" + host + ":" + port; }
};
// Returns std::nullopt and a reason naming what is wrong with `text`.
std::optional<ServerUrl> parse_server_url(std::string_view text, std::string& reason);

// A transport failure: the daemon could not be reached, did not answer in time, or answered garbage.
class TransportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct HttpReply {
  unsigned status = 0;
  std::string content_type;  // without parameters ("application/json")
  std::string body;
};

class HttpClient {
 public:
  HttpClient(ServerUrl url, std::string token, std::chrono::seconds timeout = std::chrono::seconds(30));
  ~HttpClient();
  HttpClient(const HttpClient&) = delete;
  HttpClient& operator=(const HttpClient&) = delete;

  const ServerUrl& url() const { return url_; }

  // One request with a string body and any further header fields; the whole reply in memory. Throws
  // TransportError.
  HttpReply request(std::string_view method, const std::string& target, const std::string& body = "",
                    const std::string& content_type = "application/json",
                    const std::vector<std::pair<std::string, std::string>>& headers = {});

  // A GET whose body is handed over in pieces as it arrives. `on_header(status, content_type)` is called
  // first; when it returns false the body is collected into the returned reply instead of `on_data`.
  // `idle_timeout` bounds the wait for each piece (an event stream's keep-alives arrive every 15 s).
  // `on_data` returns false to stop reading early (the connection is then closed).
  HttpReply stream(const std::string& target, const std::string& accept,
                   const std::function<bool(unsigned, const std::string&)>& on_header,
                   const std::function<bool(const char*, std::size_t)>& on_data,
                   std::chrono::seconds idle_timeout);

 private:
  struct Connection;
  void connect();
  std::string unreachable(const std::string& what) const;

  ServerUrl url_;
  std::string token_;
  std::chrono::seconds timeout_;
  std::unique_ptr<Connection> connection_;
};

// Server-Sent Events, parsed incrementally (https://html.spec.whatwg.org/multipage/server-sent-events.html):
// `id:`, `event:`, `data:` fields, comment lines starting with ':', an empty line dispatches the event.
struct SseEvent {
  std::string id, event = "message", data;
};
class SseParser {
 public:
  // Feeds bytes; calls `on_event` for each complete event.
  void feed(std::string_view bytes, const std::function<void(const SseEvent&)>& on_event);
  std::size_t comments() const { return comments_; }

 private:
  void line(std::string_view text, const std::function<void(const SseEvent&)>& on_event);
  std::string pending_;
  SseEvent current_;
  bool has_data_ = false;
  std::size_t comments_ = 0;
};

// Percent-encodes a query parameter value (RFC 3986 unreserved characters pass through).
std::string url_encode(std::string_view text);

}  // namespace grainflow::cli
