#include "http/server.hpp"

#include "http/request_reader.hpp"

#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <iostream>

#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/write.hpp>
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

// Held by each open connection: the listener's count of them goes down when the connection is gone.
class ConnectionSlot {
 public:
  explicit ConnectionSlot(std::shared_ptr<std::atomic<int>> count) : count_(std::move(count)) { ++*count_; }
  ~ConnectionSlot() { --*count_; }
  ConnectionSlot(const ConnectionSlot&) = delete;
  ConnectionSlot& operator=(const ConnectionSlot&) = delete;

 private:
  std::shared_ptr<std::atomic<int>> count_;
};

class Session : public std::enable_shared_from_this<Session> {
 public:
  Session(tcp::socket&& socket, std::shared_ptr<const RequestHandler> handler, HttpLimits limits,
          std::shared_ptr<std::atomic<int>> connections)
      : slot_(std::move(connections)),
        stream_(std::move(socket)),
        handler_(std::move(handler)),
        limits_(limits),
        timer_(stream_.get_executor()) {}
  ~Session() {
    if (events_) events_->abort();  // the producers see the reader gone
  }

  void run() {
    asio::dispatch(stream_.get_executor(), beast::bind_front_handler(&Session::read, shared_from_this()));
  }

 private:
  // One request: the idle timeout before its first byte (the first request of a connection gets the read
  // timeout), then the whole request must arrive within that time (a slow client cannot hold a connection
  // forever). Bytes left over from a pipelined request are parsed first.
  void read() {
    reader_.emplace(RequestLimits{limits_.header_limit_bytes, limits_.body_limit_bytes});
    stream_.expires_after(
        std::chrono::seconds(first_request_ ? limits_.read_timeout_s : limits_.idle_timeout_s));
    first_request_ = false;
    if (buffer_.size() > 0) return parse_buffered();
    read_some();
  }

  void read_some() {
    stream_.async_read_some(buffer_.prepare(read_chunk_bytes),
                            beast::bind_front_handler(&Session::on_read_some, shared_from_this()));
  }

  void on_read_some(beast::error_code ec, std::size_t bytes) {
    if (ec == asio::error::eof) {
      const auto outcome = reader_->finish_at_eof();
      if (outcome.state == RequestReader::State::done) return handle(reader_->release(), true);
      if (outcome.state == RequestReader::State::failed && buffer_.size() > 0) return refuse(outcome);
      return close();
    }
    if (ec) {
      fail(ec, "read");
      return close();
    }
    buffer_.commit(bytes);
    parse_buffered();
  }

  void parse_buffered() {
    const auto data = buffer_.data();
    const auto outcome = reader_->feed(std::string_view(static_cast<const char*>(data.data()), data.size()));
    buffer_.consume(outcome.consumed);
    switch (outcome.state) {
      case RequestReader::State::need_more:
        return read_some();
      case RequestReader::State::failed:
        return refuse(outcome);
      case RequestReader::State::done:
        return handle(reader_->release(), false);
    }
  }

  // A request that cannot be read: answered as HTTP/1.1 with the reader's status, then the connection is
  // closed (what follows in the stream cannot be trusted to start a request).
  void refuse(const RequestReader::Outcome& outcome) {
    Request unparsed;
    unparsed.version(11);
    unparsed.keep_alive(false);
    buffer_.consume(buffer_.size());
    send(error_response(unparsed, outcome.status, outcome.message));
  }

  void handle(Request request, bool peer_closed) {
    if (peer_closed) request.keep_alive(false);
    Reply reply;
    try {
      reply = (*handler_)(request);
    } catch (const std::exception& e) {
      reply.response = error_response(request, http::status::internal_server_error,
                                      std::string("internal error: ") + e.what());
      reply.stream.reset();
    } catch (...) {
      reply.response = error_response(request, http::status::internal_server_error, "internal error");
      reply.stream.reset();
    }
    answer_head(request, reply);
    if (reply.stream) return start_stream(std::move(reply));
    send(std::move(reply.response));
  }

  // ---- streaming responses (Server-Sent Events) ------------------------------------------------------
  // Headers, then the queue's chunks as they come; the body ends when the connection closes.
  void start_stream(Reply&& reply) {
    events_ = std::move(reply.stream);
    // A fixed, modest kernel send buffer (no autotuning up to megabytes): a reader that stops reading then
    // fills it and the bounded queue soon, and is dropped, instead of the kernel hiding its lag.
    beast::error_code ignored;
    stream_.socket().set_option(asio::socket_base::send_buffer_size(64 * 1024), ignored);
    keepalive_ = std::chrono::seconds(std::max(1, reply.keepalive_s));
    response_ = std::make_shared<Response>(std::move(reply.response));
    response_->erase(http::field::content_length);
    response_->erase(http::field::transfer_encoding);
    response_->keep_alive(false);
    serializer_.emplace(*response_);
    stream_.expires_after(std::chrono::seconds(limits_.read_timeout_s));
    http::async_write_header(stream_, *serializer_,
                             beast::bind_front_handler(&Session::on_stream_header, shared_from_this()));
  }

  void on_stream_header(beast::error_code ec, std::size_t) {
    if (ec) {
      fail(ec, "write");
      return end_stream(true);
    }
    watch_client();
    pump();
  }

  // The client sends nothing more on a stream: a read that completes with an error means it left. The raw
  // socket is read (not the timed stream) so that no read timeout applies.
  void watch_client() {
    watching_ = true;
    stream_.socket().async_read_some(asio::buffer(discard_),
                                     [self = shared_from_this()](beast::error_code ec, std::size_t) {
                                       if (!ec && !self->ended_) return self->watch_client();
                                       self->watching_ = false;
                                       self->end_stream(true);
                                     });
  }

  void pump() {
    if (writing_ || ended_) return;
    std::string out;
    std::weak_ptr<Session> weak = shared_from_this();
    auto waker = [weak] {
      if (auto self = weak.lock())
        asio::post(self->stream_.get_executor(), [self] {
          self->timer_.cancel();
          self->pump();
        });
    };
    switch (events_->take(out, std::move(waker))) {
      case StreamQueue::Take::data:
        return write_chunk(std::move(out));
      case StreamQueue::Take::empty:
        timer_.expires_after(keepalive_);
        timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
          if (ec || self->ended_ || self->writing_) return;
          self->write_chunk(": keepalive\n\n");
        });
        return;
      case StreamQueue::Take::ended:
        return end_stream(false);
    }
  }

  // Each write must finish within the read timeout: a client that stops reading is disconnected.
  void write_chunk(std::string data) {
    writing_ = true;
    chunk_ = std::move(data);
    stream_.expires_after(std::chrono::seconds(limits_.read_timeout_s));
    asio::async_write(stream_, asio::buffer(chunk_),
                      [self = shared_from_this()](beast::error_code ec, std::size_t) {
                        self->writing_ = false;
                        if (ec) {
                          fail(ec, "write");
                          return self->end_stream(true);
                        }
                        self->pump();
                      });
  }

  void end_stream(bool client_gone) {
    if (ended_) return;
    ended_ = true;
    events_->abort();
    timer_.cancel();
    beast::error_code ec;
    if (client_gone || !watching_) {
      stream_.socket().close(ec);
      return;
    }
    // Server-side end: send FIN and give the client a moment to close first (then the watch read ends).
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    timer_.expires_after(std::chrono::seconds(2));
    timer_.async_wait([self = shared_from_this()](beast::error_code) {
      beast::error_code ignored;
      self->stream_.socket().close(ignored);
    });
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

  static constexpr std::size_t read_chunk_bytes = 16 * 1024;
  ConnectionSlot slot_;
  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<RequestReader> reader_;
  std::shared_ptr<Response> response_;
  std::shared_ptr<const RequestHandler> handler_;
  HttpLimits limits_;
  bool first_request_ = true;
  // Streaming state (only after a reply with a stream).
  asio::steady_timer timer_;
  std::shared_ptr<StreamQueue> events_;
  std::optional<http::response_serializer<http::string_body>> serializer_;
  std::chrono::seconds keepalive_{15};
  std::string chunk_;
  bool writing_ = false, watching_ = false, ended_ = false;
  std::array<char, 4096> discard_{};
};

bool out_of_resources(const beast::error_code& ec) {
  return ec == asio::error::no_descriptors || ec == asio::error::no_buffer_space ||
         ec == asio::error::no_memory || ec == beast::error_code(ENFILE, beast::system_category());
}

// Answers a connection over the cap with 503 and closes it, without waiting on the client: the reply is
// one small write into an empty socket buffer, and whatever cannot be written at once is dropped.
void turn_away(tcp::socket& socket, int max_connections) {
  const std::string body = "{\"error\":\"too many open connections (the limit is " +
                           std::to_string(max_connections) + "); retry later\"}\n";
  const std::string reply =
      "HTTP/1.1 503 Service Unavailable\r\nServer: grainflowd\r\nContent-Type: "
      "application/json\r\nRetry-After: 1\r\nConnection: close\r\nContent-Length: " +
      std::to_string(body.size()) + "\r\n\r\n" + body;
  beast::error_code ec;
  socket.non_blocking(true, ec);
  socket.write_some(asio::buffer(reply), ec);
  socket.shutdown(tcp::socket::shutdown_both, ec);
  socket.close(ec);
}

}  // namespace

struct HttpServer::Listener : std::enable_shared_from_this<HttpServer::Listener> {
  Listener(asio::io_context& io, const tcp::endpoint& endpoint, RequestHandler handler, HttpLimits limits)
      : io(io),
        acceptor(asio::make_strand(io)),
        backoff_timer(acceptor.get_executor()),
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
                            self->on_accept(ec, std::move(s));
                          });
  }

  void on_accept(beast::error_code ec, tcp::socket socket) {
    if (ec == asio::error::operation_aborted || !acceptor.is_open()) return;
    if (ec) {
      report_accept_failure(ec);
      if (out_of_resources(ec)) {
        // Retrying at once would spin: wait for descriptors to be freed, a little longer each time.
        backoff =
            std::min(backoff == std::chrono::milliseconds(0) ? std::chrono::milliseconds(10) : backoff * 2,
                     std::chrono::milliseconds(1000));
        backoff_timer.expires_after(backoff);
        backoff_timer.async_wait([self = shared_from_this()](beast::error_code wait_ec) {
          if (!wait_ec) self->accept();
        });
        return;
      }
      return accept();
    }
    backoff = std::chrono::milliseconds(0);
    if (connections->load() >= limits.max_connections) {
      turn_away(socket, limits.max_connections);
      ++turned_away;
    } else {
      std::make_shared<Session>(std::move(socket), handler, limits, connections)->run();
    }
    accept();
  }

  // At most one line per 10 s, with the count of the failures it stands for (EMFILE floods would
  // otherwise write megabytes of the same line).
  void report_accept_failure(const beast::error_code& ec) {
    ++failures_since_report;
    const auto now = std::chrono::steady_clock::now();
    if (last_report.time_since_epoch().count() != 0 && now - last_report < std::chrono::seconds(10)) return;
    std::cerr << "grainflowd: accept: " << ec.message();
    if (failures_since_report > 1)
      std::cerr << " (" << failures_since_report << " failures since the last report)";
    std::cerr << std::endl;
    failures_since_report = 0;
    last_report = now;
  }

  asio::io_context& io;
  tcp::acceptor acceptor;
  asio::steady_timer backoff_timer;
  std::shared_ptr<const RequestHandler> handler;
  HttpLimits limits;
  std::shared_ptr<std::atomic<int>> connections = std::make_shared<std::atomic<int>>(0);
  std::chrono::milliseconds backoff{0};
  std::chrono::steady_clock::time_point last_report{};
  long failures_since_report = 0;
  long turned_away = 0;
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

int HttpServer::open_connections() const {
  return listener_->connections->load();
}

}  // namespace grainflow::server
