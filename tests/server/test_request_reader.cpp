// RequestReader: one HTTP/1.1 request out of a connection's bytes, with the daemon's limits; it never
// throws, whatever the bytes.
#include <gtest/gtest.h>

#include "http/message.hpp"
#include "http/request_reader.hpp"
#include "http/router.hpp"

namespace {

using grainflow::server::RequestLimits;
using grainflow::server::RequestReader;
namespace http = boost::beast::http;
using State = RequestReader::State;

// Feeds `bytes` in pieces of `step` bytes, the way the connection does (unconsumed bytes are offered
// again with the next piece).
RequestReader::Outcome feed_in_steps(RequestReader& reader, const std::string& bytes, std::size_t step,
                                     std::size_t* consumed_total = nullptr) {
  std::string pending;
  std::size_t offset = 0, consumed = 0;
  RequestReader::Outcome out;
  while (offset < bytes.size()) {
    pending += bytes.substr(offset, step);
    offset += step;
    out = reader.feed(pending);
    pending.erase(0, out.consumed);
    consumed += out.consumed;
    if (out.state != State::need_more) break;
  }
  if (consumed_total) *consumed_total = consumed;
  return out;
}

const std::string post_body = R"({"preset":"D1"})";
const std::string post =
    "POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: " +
    std::to_string(post_body.size()) + "\r\n\r\n" + post_body;

TEST(RequestReader, ReadsARequestInAnySplit) {
  for (std::size_t step : {std::size_t{1}, std::size_t{7}, std::size_t{4096}}) {
    RequestReader reader(RequestLimits{});
    const auto out = feed_in_steps(reader, post, step);
    ASSERT_EQ(out.state, State::done) << step << ": " << out.message;
    const auto request = reader.release();
    EXPECT_EQ(request.target(), "/api/v1/jobs");
    EXPECT_EQ(request.body(), post_body);
  }
}

TEST(RequestReader, LeavesThePipelinedNextRequestUnconsumed) {
  RequestReader reader(RequestLimits{});
  const std::string two = post + "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n";
  const auto out = reader.feed(two);
  ASSERT_EQ(out.state, State::done);
  EXPECT_EQ(out.consumed, post.size());
  RequestReader next(RequestLimits{});
  ASSERT_EQ(next.feed(std::string_view(two).substr(out.consumed)).state, State::done);
  EXPECT_EQ(next.release().target(), "/healthz");
}

TEST(RequestReader, ATrailerFieldOf64KiBIs431NotAThrow) {
  const std::string request =
      "GET /healthz HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n0\r\nX-T: " +
      std::string(65535, 't') + "\r\n\r\n";
  for (std::size_t step : {std::size_t{1000}, request.size()}) {
    RequestReader reader(RequestLimits{});
    RequestReader::Outcome out;
    EXPECT_NO_THROW(out = feed_in_steps(reader, request, step));
    EXPECT_EQ(out.state, State::failed);
    EXPECT_TRUE(out.status == http::status::request_header_fields_too_large ||
                out.status == http::status::payload_too_large)
        << out.message;
  }
}

TEST(RequestReader, HeadersBodyAndFramingAreBounded) {
  RequestLimits limits;
  limits.header_limit_bytes = 1024;
  limits.body_limit_bytes = 2048;
  {
    RequestReader reader(limits);
    const auto out =
        reader.feed("GET / HTTP/1.1\r\nHost: x\r\nX-Big: " + std::string(2000, 'a') + "\r\n\r\n");
    EXPECT_EQ(out.state, State::failed);
    EXPECT_EQ(out.status, http::status::request_header_fields_too_large);
  }
  {
    RequestReader reader(limits);
    const auto out =
        reader.feed("POST / HTTP/1.1\r\nHost: x\r\nContent-Length: 5000\r\n\r\n" + std::string(5000, 'a'));
    EXPECT_EQ(out.state, State::failed);
    EXPECT_EQ(out.status, http::status::payload_too_large);
  }
  {
    // One-byte chunks with long extensions: framing far beyond the body is cut off by the message limit
    // (body + header + 64 KiB) although the decoded body (1000 bytes) is under its limit.
    std::string chunked = "POST / HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n";
    for (int i = 0; i < 1000; ++i) chunked += "1;e=" + std::string(100, 'x') + "\r\na\r\n";
    chunked += "0\r\n\r\n";
    RequestReader reader(limits);
    const auto out = feed_in_steps(reader, chunked, 4096);
    EXPECT_EQ(out.state, State::failed);
    EXPECT_EQ(out.status, http::status::payload_too_large) << out.message;
  }
  {
    // A line that never ends (here a chunk size line) is bounded too: the parser keeps none of it.
    RequestReader reader(limits);
    const auto out = reader.feed("POST / HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n1;" +
                                 std::string(200000, 'e'));
    EXPECT_EQ(out.state, State::failed);
  }
}

// Beast consumes whole header fields as they arrive and applies its limit to the rest only: 20 fields of
// 1 kB sent in two halves were read although the same bytes at once were refused (found by fuzz_http).
TEST(RequestReader, TheHeaderLimitHoldsWhenTheHeaderArrivesInPieces) {
  std::string request = "GET /healthz HTTP/1.1\r\nHost: x\r\n";
  for (int i = 0; i < 20; ++i) request += "X-" + std::to_string(i) + ": " + std::string(1000, 'a') + "\r\n";
  request += "\r\n";
  for (std::size_t step : {request.size(), request.size() / 2 + 1, std::size_t{100}}) {
    RequestReader reader(RequestLimits{});
    const auto out = feed_in_steps(reader, request, step);
    EXPECT_EQ(out.state, State::failed) << step;
    EXPECT_EQ(out.status, http::status::request_header_fields_too_large) << step;
  }
}

TEST(RequestReader, TransferAndContentCodingsItDoesNotImplementAreRefused) {
  auto with = [](const std::string& header) {
    RequestReader reader(RequestLimits{});
    return reader.feed("POST / HTTP/1.1\r\nHost: x\r\n" + header + "\r\n\r\n5\r\nhello\r\n0\r\n\r\n");
  };
  EXPECT_EQ(with("Transfer-Encoding: chunked").state, State::done);
  EXPECT_EQ(with("Transfer-Encoding: Chunked").state, State::done);
  EXPECT_EQ(with("Transfer-Encoding: gzip, chunked").status, http::status::not_implemented);
  EXPECT_EQ(with("Transfer-Encoding: chunked\r\nContent-Encoding: gzip").status,
            http::status::unsupported_media_type);
  EXPECT_EQ(with("Transfer-Encoding: chunked\r\nContent-Length: 5").state, State::failed);
}

TEST(RequestReader, EndOfStreamMidRequestIsAFailureAndBeforeOneIsNot) {
  RequestReader idle(RequestLimits{});
  EXPECT_EQ(idle.finish_at_eof().state, State::need_more);
  RequestReader cut(RequestLimits{});
  EXPECT_EQ(cut.feed(post.substr(0, post.size() - 3)).state, State::need_more);
  EXPECT_EQ(cut.finish_at_eof().state, State::failed);
}

TEST(RequestReader, GarbageIs400) {
  RequestReader reader(RequestLimits{});
  const auto out = reader.feed("NOT HTTP AT ALL\r\n\r\n");
  EXPECT_EQ(out.state, State::failed);
  EXPECT_EQ(out.status, http::status::bad_request);
}

// Every answer to HEAD is bodiless, the refusals before any route included (found by fuzz_router).
TEST(HeadAnswers, NoPathOutOfTheRouterCarriesABody) {
  grainflow::server::Router router;
  router.add(http::verb::get, "/x",
             [](const grainflow::server::Request& r, const grainflow::server::PathParams&) {
               return grainflow::server::json_response(r, http::status::ok, {{"a", 1}});
             });
  for (const char* target : {"/x", "/nope", "//x", "/x?%zz"}) {
    grainflow::server::Request request{http::verb::head, target, 11};
    const auto reply = router.dispatch(request);
    EXPECT_TRUE(reply.response.body().empty()) << target << ": " << reply.response.body();
    EXPECT_EQ(reply.stream, nullptr);
  }
  grainflow::server::Request post{http::verb::head, "/x", 11};
  EXPECT_NE(router.dispatch(post).response[http::field::content_length], "0");  // it describes the GET
}

TEST(CanonicalPath, OneSpellingPerResource) {
  using grainflow::server::non_canonical_path;
  for (const char* ok :
       {"/", "/healthz", "/api/v1/jobs", "/api/v1/jobs/j000001-0a1b2c3d/series", "/assets/app.1a2b.js"})
    EXPECT_EQ(non_canonical_path(ok), "") << ok;
  for (const char* bad :
       {"", "api/v1/jobs", "//api/v1/jobs", "/api/v1//jobs", "/api/v1/jobs/", "/api/./v1", "/api/v1/jobs/.",
        "/api/../etc", "/..", "/api/v1/jobs\x01", "*", "http://x/api/v1/jobs"})
    EXPECT_NE(non_canonical_path(bad), "") << bad;
  EXPECT_NE(non_canonical_path("/api/v1//jobs/").find("did you mean /api/v1/jobs?"), std::string::npos)
      << non_canonical_path("/api/v1//jobs/");
}

TEST(JsonMediaType, CaseAndParametersDoNotMatter) {
  using grainflow::server::is_json_media_type;
  for (const char* ok :
       {"application/json", "APPLICATION/JSON", "Application/Json; charset=utf-8", " application/json ;x=1"})
    EXPECT_TRUE(is_json_media_type(ok)) << ok;
  for (const char* bad :
       {"", "text/plain", "application/jsonx", "application/json-patch+json", "application"})
    EXPECT_FALSE(is_json_media_type(bad)) << bad;
}

}  // namespace
