#pragma once
// Reading one HTTP/1.1 request from a connection's bytes, with the daemon's limits. The connection code
// (http/server.cpp) and the HTTP fuzz target feed it the same way: whatever the bytes are, feed() returns
// an outcome and never throws, so no parser failure can leave a connection's handler.
//
// Limits: the request line and headers within header_limit_bytes (431 beyond), the decoded body within
// body_limit_bytes (413), and the raw bytes of one message (chunk framing and trailers included) within
// body_limit_bytes + header_limit_bytes + framing_allowance_bytes (413), so chunked framing cannot carry
// an unbounded trailer or an unbounded number of empty chunks. Transfer codings other than "chunked"
// (gzip, deflate, ...) are refused with 501: the body would otherwise be read as if it were plain.
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include <boost/beast/http.hpp>

namespace grainflow::server {

struct RequestLimits {
  std::size_t header_limit_bytes = 16 * 1024;
  std::size_t body_limit_bytes = 1024 * 1024;
  std::size_t framing_allowance_bytes = 64 * 1024;
};

class RequestReader {
 public:
  using Request = boost::beast::http::request<boost::beast::http::string_body>;

  enum class State { need_more, done, failed };
  struct Outcome {
    State state = State::need_more;
    std::size_t consumed = 0;  // bytes of the input taken (the rest belongs to the next request)
    // With State::failed: the status to answer with, and why.
    boost::beast::http::status status = boost::beast::http::status::bad_request;
    std::string message;
  };

  explicit RequestReader(const RequestLimits& limits);

  // Feeds bytes; consumes what belongs to this request. After `done`, release() gives the request; after
  // `failed`, the connection is to be answered with the outcome's status and closed.
  Outcome feed(std::string_view bytes);
  // The peer closed its side: a request cut short is a failure (need_more when nothing had arrived).
  Outcome finish_at_eof();
  // True once any byte of a request has arrived.
  bool started() const { return seen_bytes_; }
  Request release();

 private:
  Outcome fail(boost::beast::http::status status, std::string message);
  std::optional<Outcome> check_header();

  RequestLimits limits_;
  std::optional<boost::beast::http::request_parser<boost::beast::http::string_body>> parser_;
  std::size_t raw_bytes_ = 0;
  bool seen_bytes_ = false;
  bool header_checked_ = false;
  bool failed_ = false;
};

}  // namespace grainflow::server
