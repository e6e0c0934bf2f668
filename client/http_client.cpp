#include "http_client.hpp"

#include <cctype>
#include <cstdint>
#include <limits>

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

namespace grainflow::cli {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = asio::ip::tcp;

constexpr std::uint64_t max_reply_bytes = std::uint64_t{256} << 20;  // a reply kept in memory

std::string lower_first(std::string text) {
  if (!text.empty()) text[0] = static_cast<char>(std::tolower(static_cast<unsigned char>(text[0])));
  return text;
}

std::string media_type(std::string_view value) {
  std::string out(value.substr(0, value.find(';')));
  while (!out.empty() && out.back() == ' ') out.pop_back();
  for (auto& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// A closed or reset connection that was reused: the daemon dropped it while idle, so the request can
// be sent again on a fresh one (it was never read).
bool stale_connection(const beast::error_code& ec) {
  return ec == http::error::end_of_stream || ec == asio::error::connection_reset ||
         ec == asio::error::broken_pipe || ec == asio::error::eof;
}

}  // namespace

std::optional<ServerUrl> parse_server_url(std::string_view text, std::string& reason) {
  const std::string_view scheme = "http://";
  if (text.substr(0, 8) == "https://") {
    reason = "--server: " + std::string(text) +
             ": https is not supported; grainflowd speaks plain HTTP (use an SSH tunnel or a TLS proxy "
             "and give its http:// address)";
    return std::nullopt;
  }
  if (text.substr(0, scheme.size()) != scheme) {
    reason = "--server: \"" + std::string(text) + "\" is not of the form http://host:port";
    return std::nullopt;
  }
  std::string_view rest = text.substr(scheme.size());
  if (!rest.empty() && rest.back() == '/') rest.remove_suffix(1);
  if (rest.find_first_of("/?#@") != std::string_view::npos) {
    reason = "--server: \"" + std::string(text) + "\": give only http://host:port (no path, query or user)";
    return std::nullopt;
  }
  ServerUrl url;
  std::size_t colon = rest.rfind(':');
  if (!rest.empty() && rest.front() == '[') {  // [::1]:8080
    const std::size_t close = rest.find(']');
    if (close == std::string_view::npos) {
      reason = "--server: \"" + std::string(text) + "\": unterminated [IPv6 address]";
      return std::nullopt;
    }
    url.host = std::string(rest.substr(1, close - 1));
    colon = close + 1 < rest.size() && rest[close + 1] == ':' ? close + 1 : std::string_view::npos;
  } else {
    url.host = std::string(rest.substr(0, colon));
  }
  if (colon != std::string_view::npos) {
    const std::string_view port = rest.substr(colon + 1);
    int value = 0;
    for (const char c : port)
      value = std::isdigit(static_cast<unsigned char>(c)) ? value * 10 + (c - '0') : -1;
    if (port.empty() || port.size() > 5 || value < 1 || value > 65535) {
      reason = "--server: \"" + std::string(text) + "\": the port must be a number in [1, 65535]";
      return std::nullopt;
    }
    url.port = std::string(port);
  }
  if (url.host.empty()) {
    reason = "--server: \"" + std::string(text) + "\" has no host";
    return std::nullopt;
  }
  return url;
}

struct HttpClient::Connection {
  asio::io_context io;
  beast::tcp_stream stream{io};
  beast::flat_buffer buffer;
  bool open = false;

  // Runs one asynchronous operation to completion under a deadline (the way Beast's timeouts work).
  template <class Start>
  beast::error_code run(std::chrono::seconds timeout, Start&& start) {
    beast::error_code result;
    stream.expires_after(timeout);
    start([&result](beast::error_code ec, auto&&...) { result = ec; });
    io.restart();
    io.run();
    return result;
  }

  void close() {
    beast::error_code ignored;
    stream.socket().shutdown(tcp::socket::shutdown_both, ignored);
    stream.close();
    buffer.clear();
    open = false;
  }
};

HttpClient::HttpClient(ServerUrl url, std::string token, std::chrono::seconds timeout)
    : url_(std::move(url)), token_(std::move(token)), timeout_(timeout) {}

HttpClient::~HttpClient() {
  if (connection_ && connection_->open) connection_->close();
}

std::string HttpClient::unreachable(const std::string& what) const {
  return "cannot reach grainflowd at " + url_.text() + ": " + what +
         " (start it with deploy/run.sh or pass --server)";
}

void HttpClient::connect() {
  connection_ = std::make_unique<Connection>();
  tcp::resolver resolver(connection_->io);
  beast::error_code ec;
  tcp::resolver::results_type endpoints;
  resolver.async_resolve(url_.host, url_.port, [&](beast::error_code e, tcp::resolver::results_type r) {
    ec = e;
    endpoints = std::move(r);
  });
  connection_->io.run();
  if (ec) throw TransportError(unreachable("cannot resolve " + url_.host + ": " + lower_first(ec.message())));
  ec = connection_->run(timeout_,
                        [&](auto handler) { connection_->stream.async_connect(endpoints, handler); });
  if (ec == beast::error::timeout)
    throw TransportError(unreachable("no answer within " + std::to_string(timeout_.count()) + " s"));
  if (ec) throw TransportError(unreachable(lower_first(ec.message())));
  connection_->open = true;
}

HttpReply HttpClient::request(std::string_view method, const std::string& target, const std::string& body,
                              const std::string& content_type,
                              const std::vector<std::pair<std::string, std::string>>& headers) {
  const http::verb verb = http::string_to_verb(beast::string_view(method.data(), method.size()));
  if (verb == http::verb::unknown) throw std::invalid_argument("unknown HTTP method " + std::string(method));
  for (int attempt = 0;; ++attempt) {
    const bool reused = connection_ && connection_->open;
    if (!reused) connect();
    Connection& c = *connection_;
    http::request<http::string_body> req{verb, target, 11};
    req.set(http::field::host, url_.host + ":" + url_.port);
    req.set(http::field::user_agent, "grainflow-cli");
    req.set(http::field::accept, "application/json");
    if (!token_.empty()) req.set(http::field::authorization, "Bearer " + token_);
    for (const auto& [name, value] : headers) req.set(name, value);
    if (!body.empty() || verb == http::verb::post) {
      req.set(http::field::content_type, content_type);
      req.body() = body;
    }
    req.keep_alive(true);
    req.prepare_payload();
    beast::error_code ec = c.run(timeout_, [&](auto handler) { http::async_write(c.stream, req, handler); });
    http::response_parser<http::string_body> parser;
    parser.body_limit(max_reply_bytes);
    if (!ec)
      ec = c.run(timeout_, [&](auto handler) { http::async_read(c.stream, c.buffer, parser, handler); });
    if (ec) {
      c.close();
      if (reused && attempt == 0 && stale_connection(ec)) continue;
      if (ec == beast::error::timeout)
        throw TransportError("grainflowd at " + url_.text() + " did not answer " + std::string(method) + " " +
                             target + " within " + std::to_string(timeout_.count()) + " s");
      throw TransportError("the connection to grainflowd at " + url_.text() + " failed during " +
                           std::string(method) + " " + target + ": " + lower_first(ec.message()));
    }
    auto res = parser.release();
    if (!res.keep_alive()) c.close();
    return {res.result_int(), media_type(std::string(res[http::field::content_type])), std::move(res.body())};
  }
}

HttpReply HttpClient::stream(const std::string& target, const std::string& accept,
                             const std::function<bool(unsigned, const std::string&)>& on_header,
                             const std::function<bool(const char*, std::size_t)>& on_data,
                             std::chrono::seconds idle_timeout) {
  for (int attempt = 0;; ++attempt) {
    const bool reused = connection_ && connection_->open;
    if (!reused) connect();
    Connection& c = *connection_;
    http::request<http::empty_body> req{http::verb::get, target, 11};
    req.set(http::field::host, url_.host + ":" + url_.port);
    req.set(http::field::user_agent, "grainflow-cli");
    req.set(http::field::accept, accept);
    if (!token_.empty()) req.set(http::field::authorization, "Bearer " + token_);
    req.keep_alive(true);
    beast::error_code ec = c.run(timeout_, [&](auto handler) { http::async_write(c.stream, req, handler); });
    http::response_parser<http::buffer_body> parser;
    parser.body_limit(std::numeric_limits<std::uint64_t>::max());
    if (!ec)
      ec = c.run(timeout_,
                 [&](auto handler) { http::async_read_header(c.stream, c.buffer, parser, handler); });
    if (ec) {
      c.close();
      if (reused && attempt == 0 && stale_connection(ec)) continue;
      throw TransportError("grainflowd at " + url_.text() + " did not answer GET " + target + ": " +
                           (ec == beast::error::timeout
                                ? "no reply within " + std::to_string(timeout_.count()) + " s"
                                : lower_first(ec.message())));
    }
    HttpReply reply;
    reply.status = parser.get().result_int();
    reply.content_type = media_type(std::string(parser.get()[http::field::content_type]));
    const bool streaming = on_header(reply.status, reply.content_type);
    std::vector<char> piece(64 * 1024);
    while (!parser.is_done()) {
      parser.get().body().data = piece.data();
      parser.get().body().size = piece.size();
      ec = c.run(streaming ? idle_timeout : timeout_,
                 [&](auto handler) { http::async_read(c.stream, c.buffer, parser, handler); });
      if (ec == http::error::need_buffer) ec = {};
      if (ec) {
        c.close();
        throw TransportError("the reply of grainflowd at " + url_.text() + " to GET " + target +
                             " broke off: " +
                             (ec == beast::error::timeout
                                  ? "nothing arrived for " + std::to_string(idle_timeout.count()) + " s"
                                  : lower_first(ec.message())));
      }
      const std::size_t n = piece.size() - parser.get().body().size;
      if (streaming) {
        if (n > 0 && !on_data(piece.data(), n)) {
          c.close();
          return reply;
        }
      } else {
        if (reply.body.size() + n > max_reply_bytes) {
          c.close();
          throw TransportError("the reply of grainflowd at " + url_.text() + " to GET " + target +
                               " is larger than " + std::to_string(max_reply_bytes >> 20) + " MiB");
        }
        reply.body.append(piece.data(), n);
      }
    }
    if (!parser.keep_alive()) c.close();
    return reply;
  }
}

void SseParser::feed(std::string_view bytes, const std::function<void(const SseEvent&)>& on_event) {
  pending_.append(bytes);
  std::size_t start = 0;
  for (;;) {
    const std::size_t end = pending_.find_first_of("\r\n", start);
    if (end == std::string::npos) break;
    // "\r\n" is one line break; a lone '\r' at the end of the buffer may still be followed by '\n'.
    if (pending_[end] == '\r' && end + 1 == pending_.size()) break;
    line(std::string_view(pending_).substr(start, end - start), on_event);
    start = end + (pending_[end] == '\r' && pending_[end + 1] == '\n' ? 2 : 1);
  }
  pending_.erase(0, start);
}

void SseParser::line(std::string_view text, const std::function<void(const SseEvent&)>& on_event) {
  if (text.empty()) {
    if (has_data_) {
      if (!current_.data.empty() && current_.data.back() == '\n') current_.data.pop_back();
      on_event(current_);
    }
    const std::string id = current_.id;  // the last event id persists
    current_ = SseEvent{};
    current_.id = id;
    has_data_ = false;
    return;
  }
  if (text.front() == ':') {
    ++comments_;
    return;
  }
  const std::size_t colon = text.find(':');
  const std::string_view field = text.substr(0, colon);
  std::string_view value = colon == std::string_view::npos ? std::string_view() : text.substr(colon + 1);
  if (!value.empty() && value.front() == ' ') value.remove_prefix(1);
  if (field == "data") {
    current_.data.append(value);
    current_.data.push_back('\n');
    has_data_ = true;
  } else if (field == "event") {
    current_.event = std::string(value);
  } else if (field == "id") {
    current_.id = std::string(value);
  }  // "retry" and unknown fields are ignored, as the standard says
}

std::string url_encode(std::string_view text) {
  static const char* hex = "0123456789ABCDEF";
  std::string out;
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      out.push_back(ch);
    } else {
      out.push_back('%');
      out.push_back(hex[c >> 4]);
      out.push_back(hex[c & 15]);
    }
  }
  return out;
}

}  // namespace grainflow::cli
