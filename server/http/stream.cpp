#include "http/stream.hpp"

namespace grainflow::server {

std::function<void()> StreamQueue::take_waker_locked() {
  std::function<void()> w;
  w.swap(waker_);
  return w;
}

bool StreamQueue::push(std::string chunk) {
  std::function<void()> wake;
  {
    std::lock_guard lock(mutex_);
    if (finished_ || aborted_) return false;
    if (bytes_ + chunk.size() > max_bytes_) {
      aborted_ = overflowed_ = true;
      chunks_.clear();
      bytes_ = 0;
    } else {
      bytes_ += chunk.size();
      chunks_.push_back(std::move(chunk));
    }
    wake = take_waker_locked();
  }
  if (wake) wake();
  return !overflowed();
}

void StreamQueue::finish() {
  std::function<void()> wake;
  {
    std::lock_guard lock(mutex_);
    finished_ = true;
    wake = take_waker_locked();
  }
  if (wake) wake();
}

void StreamQueue::abort() {
  std::function<void()> wake;
  {
    std::lock_guard lock(mutex_);
    aborted_ = true;
    chunks_.clear();
    bytes_ = 0;
    wake = take_waker_locked();
  }
  if (wake) wake();
}

StreamQueue::Take StreamQueue::take(std::string& out, std::function<void()> waker) {
  std::lock_guard lock(mutex_);
  if (aborted_) return Take::ended;
  if (!chunks_.empty()) {
    for (auto& c : chunks_) out += c;
    chunks_.clear();
    bytes_ = 0;
    return Take::data;
  }
  if (finished_) return Take::ended;
  waker_ = std::move(waker);
  return Take::empty;
}

bool StreamQueue::open() const {
  std::lock_guard lock(mutex_);
  return !finished_ && !aborted_;
}

bool StreamQueue::overflowed() const {
  std::lock_guard lock(mutex_);
  return overflowed_;
}

std::size_t StreamQueue::queued_bytes() const {
  std::lock_guard lock(mutex_);
  return bytes_;
}

void answer_head(const Request& request, Reply& reply) {
  if (request.method() != http::verb::head) return;
  reply.response.body().clear();
  if (reply.stream) reply.stream->abort();
  reply.stream.reset();
}

}  // namespace grainflow::server
