#include "http/request_reader.hpp"

#include <algorithm>
#include <cctype>
#include <stdexcept>

#include <boost/asio/buffer.hpp>

namespace grainflow::server {
namespace {

namespace http = boost::beast::http;

std::string lower(std::string_view text) {
  std::string out(text);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

std::string_view trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.remove_suffix(1);
  return text;
}

// A header value as the client sent it, shortened for messages.
std::string shown(std::string_view value) {
  constexpr std::size_t max = 64;
  std::string out(value.substr(0, max));
  for (char& c : out)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
  return value.size() <= max ? out : out + "...";
}

}  // namespace

RequestReader::RequestReader(const RequestLimits& limits) : limits_(limits) {
  parser_.emplace();
  parser_->header_limit(static_cast<std::uint32_t>(
      std::min<std::size_t>(limits_.header_limit_bytes, std::numeric_limits<std::uint32_t>::max())));
  parser_->body_limit(limits_.body_limit_bytes);
}

RequestReader::Outcome RequestReader::fail(http::status status, std::string message) {
  failed_ = true;
  Outcome out;
  out.state = State::failed;
  out.status = status;
  out.message = std::move(message);
  return out;
}

// Rules on the header that the parser does not apply, checked before any of the body is read.
std::optional<RequestReader::Outcome> RequestReader::check_header() {
  header_checked_ = true;
  const auto& request = parser_->get();
  const auto te = request[http::field::transfer_encoding];
  const std::string_view transfer_encoding(te.data(), te.size());
  if (!transfer_encoding.empty()) {
    // The only transfer coding implemented is chunked, alone: "gzip, chunked" would otherwise be
    // de-chunked and handed on as if the body were plain (RFC 9112 6.1: 501 for an unknown coding).
    if (lower(trim(transfer_encoding)) != "chunked")
      return fail(http::status::not_implemented,
                  "Transfer-Encoding \"" + shown(transfer_encoding) +
                      "\" is not supported; send the body with Content-Length or Transfer-Encoding: chunked");
    // A request with both is a smuggling vector (RFC 9112 6.3): refused rather than guessed.
    if (request.count(http::field::content_length) > 0)
      return fail(http::status::bad_request, "Content-Length and Transfer-Encoding must not both be sent");
  }
  const auto ce = request[http::field::content_encoding];
  const std::string_view content_encoding(ce.data(), ce.size());
  if (!content_encoding.empty() && lower(trim(content_encoding)) != "identity")
    return fail(http::status::unsupported_media_type, "Content-Encoding \"" + shown(content_encoding) +
                                                          "\" is not supported; send the body uncompressed");
  return std::nullopt;
}

RequestReader::Outcome RequestReader::feed(std::string_view bytes) {
  if (failed_) return fail(http::status::bad_request, "the request was already refused");
  if (!bytes.empty()) seen_bytes_ = true;
  const std::size_t raw_limit =
      limits_.body_limit_bytes + limits_.header_limit_bytes + limits_.framing_allowance_bytes;
  std::size_t taken = 0;
  for (;;) {
    if (parser_->is_done()) {
      Outcome out;
      out.state = State::done;
      out.consumed = taken;
      return out;
    }
    const std::string_view rest = bytes.substr(taken);
    if (rest.empty()) break;
    boost::beast::error_code ec;
    std::size_t used = 0;
    try {
      used = parser_->put(boost::asio::buffer(rest.data(), rest.size()), ec);
    } catch (const std::length_error&) {
      // Beast stores each field in 16-bit offsets and throws for a name or value of 64 KiB or more: a
      // trailer can get there, since the header limit covers the header only.
      return fail(http::status::request_header_fields_too_large,
                  "a header or trailer field is longer than the limit of 65 533 bytes");
    } catch (const std::exception& e) {
      return fail(http::status::bad_request, std::string("malformed HTTP request: ") + e.what());
    }
    taken += used;
    raw_bytes_ += used;
    if (raw_bytes_ > raw_limit)
      return fail(http::status::payload_too_large, "the request is larger than the limit of " +
                                                       std::to_string(raw_limit) +
                                                       " bytes (body, header and chunk framing together)");
    // Beast applies header_limit to the bytes it has not yet consumed, and consumes whole fields as they
    // arrive: a header sent in pieces would get past it. The bytes taken before the header is complete
    // are counted here.
    // Not being eager, the parser stops at the end of the header, so until the header has been checked
    // every byte taken is a header byte.
    if (!header_checked_ && raw_bytes_ > limits_.header_limit_bytes)
      return fail(http::status::request_header_fields_too_large,
                  "the request line and headers are longer than the limit of " +
                      std::to_string(limits_.header_limit_bytes) + " bytes");
    if (ec == http::error::need_more) break;
    if (ec == http::error::header_limit)
      return fail(http::status::request_header_fields_too_large,
                  "the request line and headers are longer than the limit of " +
                      std::to_string(limits_.header_limit_bytes) + " bytes");
    if (ec == http::error::body_limit)
      return fail(http::status::payload_too_large, "the request body is larger than the limit of " +
                                                       std::to_string(limits_.body_limit_bytes) + " bytes");
    if (ec) return fail(http::status::bad_request, "malformed HTTP request: " + ec.message());
    if (parser_->is_header_done() && !header_checked_)
      if (auto refused = check_header()) return *refused;
    if (used == 0 && !parser_->is_done()) break;
  }
  // What is left unconsumed is one incomplete line (the request line, a header, a chunk size line or a
  // trailer): the parser holds none of it, so it is bounded here.
  const std::size_t pending = bytes.size() - taken;
  if (!parser_->is_header_done() && raw_bytes_ + pending > limits_.header_limit_bytes)
    return fail(http::status::request_header_fields_too_large,
                "the request line and headers are longer than the limit of " +
                    std::to_string(limits_.header_limit_bytes) + " bytes");
  if (pending > limits_.header_limit_bytes + limits_.framing_allowance_bytes)
    return fail(http::status::request_header_fields_too_large,
                "a request line, header, chunk size line or trailer is longer than the limit of " +
                    std::to_string(limits_.header_limit_bytes + limits_.framing_allowance_bytes) + " bytes");
  Outcome out;
  out.state = State::need_more;
  out.consumed = taken;
  return out;
}

RequestReader::Outcome RequestReader::finish_at_eof() {
  if (failed_) return fail(http::status::bad_request, "the request was already refused");
  if (parser_->is_done()) {
    Outcome out;
    out.state = State::done;
    return out;
  }
  if (!seen_bytes_) return Outcome{};
  boost::beast::error_code ec;
  try {
    parser_->put_eof(ec);
  } catch (const std::exception& e) {
    return fail(http::status::bad_request, std::string("malformed HTTP request: ") + e.what());
  }
  if (!ec && parser_->is_done()) {
    Outcome out;
    out.state = State::done;
    return out;
  }
  return fail(http::status::bad_request, "the connection closed in the middle of a request");
}

RequestReader::Request RequestReader::release() {
  return parser_->release();
}

}  // namespace grainflow::server
