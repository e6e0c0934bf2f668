#pragma once
// The HTTP/1.1 server of grainflowd on Boost.Beast: one strand per connection, a body limit and a read
// timeout per message, an idle timeout between keep-alive requests, and one request in flight per
// connection (requests pipelined behind it wait in the socket: the pipeline is bounded by construction).
// Connections are capped (HttpLimits::max_connections); when accept() fails for lack of descriptors or
// memory (EMFILE, ENFILE, ENOBUFS, ENOMEM) the listener backs off (10 ms doubling to 1 s) instead of
// retrying at once, and logs such failures once per 10 s with a count.
// A reply with a stream turns the connection into a one-way event stream: headers, then the stream's
// chunks as they come, a keepalive comment when idle, each write within the read timeout (a reader that
// stops reading is dropped), and the connection closes when the stream ends or the client leaves.
#include <functional>
#include <memory>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>

#include "http/message.hpp"
#include "http/stream.hpp"

namespace grainflow::server {

struct HttpLimits {
  std::size_t body_limit_bytes = 1024 * 1024;
  int read_timeout_s = 30;
  int idle_timeout_s = 60;
  std::size_t header_limit_bytes = 16 * 1024;
  // Open connections at most (event streams included). One more is accepted only to be answered 503 and
  // closed, so a flood cannot take every file descriptor of the process.
  int max_connections = 1000;
};

using RequestHandler = std::function<Reply(const Request&)>;

class HttpServer {
 public:
  HttpServer(boost::asio::io_context& io, const boost::asio::ip::tcp::endpoint& endpoint,
             RequestHandler handler, HttpLimits limits);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  void start();  // begins accepting
  void stop();   // stops accepting; open connections finish their current request
  boost::asio::ip::tcp::endpoint local_endpoint() const;
  int open_connections() const;

 private:
  struct Listener;
  std::shared_ptr<Listener> listener_;
};

}  // namespace grainflow::server
