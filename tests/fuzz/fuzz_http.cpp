// Fuzz target: the HTTP/1.1 request reader with the daemon's limits, fed the way a connection feeds it. The
// first byte picks the limits (bit 0: the daemon's defaults, or the same kind of limits scaled down so that
// inputs of a few kB cross them); the next three bytes are split points: the rest of the input arrives in up
// to four pieces, each appended to what the reader left unconsumed, and pipelined requests are read one
// after another until the input ends (then finish_at_eof) or a request fails. Checked: feed() and
// finish_at_eof() never throw, consumed <= the bytes offered, a done request's body is within the body
// limit and its framing was one the reader accepts, a failure has a 4xx/5xx status and a message and stays
// a failure; and reading the same bytes in one piece gives the same requests and the same outcome (done,
// failed or cut short).
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>
#include <vector>

#include "http/request_reader.hpp"

namespace {

using grainflow::server::RequestLimits;
using grainflow::server::RequestReader;
namespace http = boost::beast::http;

void check(bool condition, const char* invariant) {
  if (condition) return;
  std::fprintf(stderr, "fuzz_http: invariant broken: %s\n", invariant);
  std::abort();
}

// What one connection read: the requests (method, target, body) and how it ended.
struct Transcript {
  std::vector<std::string> requests;
  RequestReader::State last = RequestReader::State::need_more;
  unsigned status = 0;  // of a failure
  std::string message;
};

void check_done(RequestReader& reader, const RequestLimits& limits, Transcript& transcript) {
  const RequestReader::Request request = reader.release();
  check(request.body().size() <= limits.body_limit_bytes, "a done request's body is within the body limit");
  const auto te = request[http::field::transfer_encoding];
  if (!te.empty())
    check(request.count(http::field::content_length) == 0,
          "a done request does not carry both Content-Length and Transfer-Encoding");
  transcript.requests.push_back(std::string(request.method_string()) + " " + std::string(request.target()) +
                                "\n" + request.body());
}

void check_failed(const RequestReader::Outcome& outcome, RequestReader& reader, Transcript& transcript) {
  const unsigned status = static_cast<unsigned>(outcome.status);
  check(status >= 400 && status < 600, "a failure has a 4xx or 5xx status");
  check(!outcome.message.empty(), "a failure says why");
  check(reader.feed("GET / HTTP/1.1\r\n\r\n").state == RequestReader::State::failed,
        "a failed reader stays failed");
  transcript.status = status;
  transcript.message = outcome.message;
}

std::string describe(const Transcript& t) {
  static constexpr const char* states[] = {"need_more", "done", "failed"};
  std::string out = std::to_string(t.requests.size()) + " request(s), then " +
                    states[static_cast<int>(t.last)] + (t.status ? " " + std::to_string(t.status) : "");
  return out + (t.message.empty() ? "" : " (" + t.message + ")");
}

// Reads `pieces` as one connection would: each piece is appended to the bytes not yet consumed.
Transcript read_connection(const std::vector<std::string_view>& pieces, const RequestLimits& limits) {
  Transcript transcript;
  std::string buffer;
  std::size_t next = 0;
  int requests = 0;
  auto reader = std::make_unique<RequestReader>(limits);
  for (;;) {
    RequestReader::Outcome outcome;
    try {
      if (buffer.empty() && next < pieces.size()) buffer.append(pieces[next++]);
      if (buffer.empty()) {
        outcome = reader->finish_at_eof();
        transcript.last = outcome.state;
        if (outcome.state == RequestReader::State::done) check_done(*reader, limits, transcript);
        if (outcome.state == RequestReader::State::failed) check_failed(outcome, *reader, transcript);
        return transcript;
      }
      outcome = reader->feed(buffer);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "fuzz_http: exception escaped: %s\n", e.what());
      std::abort();
    }
    check(outcome.consumed <= buffer.size(), "consumed <= the bytes offered");
    buffer.erase(0, outcome.consumed);
    transcript.last = outcome.state;
    switch (outcome.state) {
      case RequestReader::State::need_more:
        if (next == pieces.size()) {
          // The peer closed: what is buffered is all there is.
          const RequestReader::Outcome eof = reader->finish_at_eof();
          transcript.last = eof.state;
          if (eof.state == RequestReader::State::done) check_done(*reader, limits, transcript);
          if (eof.state == RequestReader::State::failed) check_failed(eof, *reader, transcript);
          return transcript;
        }
        buffer.append(pieces[next++]);
        break;
      case RequestReader::State::failed:
        check_failed(outcome, *reader, transcript);
        return transcript;
      case RequestReader::State::done:
        check_done(*reader, limits, transcript);
        if (++requests == 8) return transcript;
        reader = std::make_unique<RequestReader>(limits);
        break;
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 4) return -1;
  RequestLimits limits;  // the daemon's: 16 KiB of header, 1 MiB of body, 64 KiB of chunk framing
  if (data[0] & 1) limits = RequestLimits{512, 2048, 512};
  const std::string_view message(reinterpret_cast<const char*>(data) + 4, size - 4);
  std::array<std::size_t, 3> cuts{};
  for (std::size_t i = 0; i < cuts.size(); ++i) cuts[i] = data[1 + i] * message.size() / 255;
  std::sort(cuts.begin(), cuts.end());
  std::vector<std::string_view> pieces;
  std::size_t start = 0;
  for (const std::size_t cut : cuts) {
    if (cut > start) pieces.push_back(message.substr(start, cut - start));
    start = std::max(start, cut);
  }
  if (start < message.size()) pieces.push_back(message.substr(start));

  const Transcript split = read_connection(pieces, limits);
  const Transcript whole = read_connection({message}, limits);
  // The status of a failure may differ: which of two problems the parser meets first (a bad byte in a
  // header, the header limit) depends on how much of the header it has seen. And the reader bounds a line
  // it holds incomplete (431) while the parser takes a complete chunk-size or trailer line of that length,
  // so pieces may end in 431 after a prefix of the requests read at once.
  const bool incomplete_line_bound =
      split.last == RequestReader::State::failed && split.status == 431 &&
      split.requests.size() <= whole.requests.size() &&
      std::equal(split.requests.begin(), split.requests.end(), whole.requests.begin());
  if (!incomplete_line_bound && (split.requests != whole.requests || split.last != whole.last)) {
    std::fprintf(stderr, "fuzz_http: in %zu pieces: %s\nfuzz_http: at once: %s\n", pieces.size(),
                 describe(split).c_str(), describe(whole).c_str());
    check(false, "the same requests and outcome whether the bytes arrive in pieces or at once");
  }
  return 0;
}
