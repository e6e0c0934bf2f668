#pragma once
// Streaming responses (Server-Sent Events): a route may answer with response headers plus a StreamQueue.
// The connection writes the headers, then whatever producers push into the queue, as it comes. The queue
// is bounded: a reader that falls behind by more than its capacity is disconnected (never buffered
// without bound). Producers and the connection may live on different threads.
#include <cstddef>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include "http/message.hpp"

namespace grainflow::server {

class StreamQueue {
 public:
  explicit StreamQueue(std::size_t max_bytes) : max_bytes_(max_bytes) {}

  // Appends a chunk. False when the stream is over (ended, aborted, or the reader is gone). A chunk that
  // would take the queue over its capacity aborts the stream instead (overflowed() becomes true).
  bool push(std::string chunk);
  // The stream ends after the chunks already queued.
  void finish();
  // The stream ends now; queued chunks are dropped. Called on overflow, on shutdown and when the
  // connection goes away.
  void abort();

  enum class Take { data, empty, ended };
  // Moves every queued chunk into `out` (data); or, when there is none, keeps `waker` to be called once
  // (from the producer's thread) when there is something to take (empty); or ended.
  Take take(std::string& out, std::function<void()> waker);

  bool open() const;        // neither ended nor aborted
  bool overflowed() const;  // aborted because the reader fell behind
  std::size_t queued_bytes() const;

 private:
  std::function<void()> take_waker_locked();

  const std::size_t max_bytes_;
  mutable std::mutex mutex_;
  std::deque<std::string> chunks_;
  std::size_t bytes_ = 0;
  bool finished_ = false, aborted_ = false, overflowed_ = false;
  std::function<void()> waker_;
};

// What a handler answers: a complete response, or (stream set) the headers of a streaming response
// whose body is the stream's chunks until it ends. Routes without a stream behave as before.
struct Reply {
  Response response;
  std::shared_ptr<StreamQueue> stream;
  int keepalive_s = 15;  // a ": keepalive" comment after this many idle seconds (streams only)
};

// The answer to a HEAD request is the GET's head alone: the body is dropped (Content-Length stays, as it
// describes the GET) and a stream is ended. Applied on every path out of the router and the service, error
// answers included: a body after a HEAD answer would be read as the start of the next response.
void answer_head(const Request& request, Reply& reply);

}  // namespace grainflow::server
