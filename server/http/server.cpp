#include "http/server.hpp"

#include <array>
#include <chrono>
#include <iostream>

#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>

namespace grainflow::server {
namespace {

namespace beast = boost::beast;
namespace asio = boost::asio;
using tcp = asio::ip::tcp;

// The one place where connection-level failures are reported.
void fail(beast::error_code ec, const char* what) {
  if (ec == asio::error::operation_aborted || ec == http::error::end_of_stream ||
      ec == beast::error::timeout || ec == asio::error::connection_reset || ec == asio::error::eof)
    return;
  std::cerr << "grainflowd: " << what << ": " << ec.message() << "\n";
}

class Session : public std::enable_shared_from_this<Session> {
 public:
  Session(tcp::socket&& socket, std::shared_ptr<const RequestHandler> handler, HttpLimits limits)
      : stream_(std::move(socket)), handler_(std::move(handler)), limits_(limits) {}

  void run() {
    asio::dispatch(stream_.get_executor(), beast::bind_front_handler(&Session::read, shared_from_this()));
  }

 private:
  void read() {
    parser_.emplace();
    parser_->body_limit(limits_.body_limit_bytes);
    // Before the first byte of a request: the idle timeout; the whole request must then arrive within the
    // read timeout (a slow client cannot hold a connection forever).
    stream_.expires_after(
        std::chrono::seconds(first_request_ ? limits_.read_timeout_s : limits_.idle_timeout_s));
    http::async_read(stream_, buffer_, *parser_,
                     beast::bind_front_handler(&Session::on_read, shared_from_this()));
  }

  void on_read(beast::error_code ec, std::size_t) {
    first_request_ = false;
    if (ec == http::error::body_limit) {
      Request unparsed;  // no request was parsed: answer as HTTP/1.1 and close
      unparsed.version(11);
      unparsed.keep_alive(false);
      return send(error_response(unparsed, http::status::payload_too_large,
                                 "the request body is larger than the limit of " +
                                     std::to_string(limits_.body_limit_bytes) + " bytes"));
    }
    if (ec == http::error::end_of_stream) return close();
    if (ec) {
      if (ec != beast::error::timeout &&
          ec.category() == http::make_error_code(http::error::bad_target).category()) {
        Request unparsed;  // no request was parsed: answer as HTTP/1.1 and close
        unparsed.version(11);
        unparsed.keep_alive(false);
        return send(
            error_response(unparsed, http::status::bad_request, "malformed HTTP request: " + ec.message()));
      }
      fail(ec, "read");
      return close();
    }
    Request request = parser_->release();
    Response response;
    try {
      response = (*handler_)(request);
    } catch (const std::exception& e) {
      response = error_response(request, http::status::internal_server_error,
                                std::string("internal error: ") + e.what());
    }
    send(std::move(response));
  }

  void send(Response&& response) {
    response_ = std::make_shared<Response>(std::move(response));
    stream_.expires_after(std::chrono::seconds(limits_.read_timeout_s));
    http::async_write(
        stream_, *response_,
        beast::bind_front_handler(&Session::on_write, shared_from_this(), response_->need_eof()));
  }

  void on_write(bool close_after, beast::error_code ec, std::size_t) {
    if (ec) {
      fail(ec, "write");
      return close();
    }
    response_.reset();
    if (close_after) return close();
    read();
  }

  // Lingering close: stop sending, then discard what the client still sends (e.g. the rest of a body that
  // was refused) until it closes or a short timeout, so the kernel does not reset the connection before
  // the client has read the response.
  void close() {
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    if (ec) return;
    stream_.expires_after(std::chrono::seconds(2));
    drain();
  }

  void drain() {
    stream_.async_read_some(asio::buffer(discard_),
                            [self = shared_from_this()](beast::error_code ec, std::size_t) {
                              if (!ec) self->drain();
                            });
  }

  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  std::shared_ptr<Response> response_;
  std::shared_ptr<const RequestHandler> handler_;
  HttpLimits limits_;
  bool first_request_ = true;
  std::array<char, 4096> discard_{};
};

}  // namespace

struct HttpServer::Listener : std::enable_shared_from_this<HttpServer::Listener> {
  Listener(asio::io_context& io, const tcp::endpoint& endpoint, RequestHandler handler, HttpLimits limits)
      : io(io),
        acceptor(asio::make_strand(io)),
        handler(std::make_shared<const RequestHandler>(std::move(handler))),
        limits(limits) {
    acceptor.open(endpoint.protocol());
    acceptor.set_option(asio::socket_base::reuse_address(true));
    acceptor.bind(endpoint);
    acceptor.listen(asio::socket_base::max_listen_connections);
  }

  void accept() {
    // Each connection gets its own strand: its handlers never run concurrently.
    acceptor.async_accept(asio::make_strand(io),
                          [self = shared_from_this()](beast::error_code ec, tcp::socket s) {
                            if (ec) {
                              fail(ec, "accept");
                              if (ec == asio::error::operation_aborted || !self->acceptor.is_open()) return;
                            } else {
                              std::make_shared<Session>(std::move(s), self->handler, self->limits)->run();
                            }
                            self->accept();
                          });
  }

  asio::io_context& io;
  tcp::acceptor acceptor;
  std::shared_ptr<const RequestHandler> handler;
  HttpLimits limits;
};

HttpServer::HttpServer(asio::io_context& io, const tcp::endpoint& endpoint, RequestHandler handler,
                       HttpLimits limits)
    : listener_(std::make_shared<Listener>(io, endpoint, std::move(handler), limits)) {}

HttpServer::~HttpServer() = default;

void HttpServer::start() {
  listener_->accept();
}

void HttpServer::stop() {
  asio::post(listener_->acceptor.get_executor(), [l = listener_] {
    beast::error_code ec;
    l->acceptor.close(ec);
  });
}

tcp::endpoint HttpServer::local_endpoint() const {
  return listener_->acceptor.local_endpoint();
}

}  // namespace grainflow::server
