#pragma once
// The Idempotency-Key header of POST /api/v1/jobs and /api/v1/sweeps: a client that lost the response to
// its POST sends the same request with the same key again and gets the job or sweep the first one made
// (200, "replayed": true, header Idempotent-Replayed: true) instead of a second one. The key is 1 to 128
// printable ASCII characters (else 400); reused with another request it is refused with 422. Keys are
// kept idempotency_key_lifetime_s (24 h) in the index.
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "http/message.hpp"
#include "store/job_store.hpp"

namespace grainflow::server {

inline constexpr const char* idempotency_header = "Idempotency-Key";
inline constexpr const char* replayed_header = "Idempotent-Replayed";

struct IdempotencyCheck {
  std::optional<Response> refusal;    // 400 (malformed key) or 422 (key of another request)
  std::optional<IdempotencyKey> key;  // the request's key, to store with what it creates
  std::optional<StoredKey> replay;    // the key was used before with this request
};

// kind: "jobs" or "sweeps". The request's identity is the route, the force parameter and the body as
// parsed JSON (so whitespace and key order do not matter).
IdempotencyCheck check_idempotency(const Request& request, const JobStore& store, const std::string& kind,
                                   const nlohmann::json& body);

// The 422 answer for a key that was used with another request.
Response key_reused_response(const Request& request, const StoredKey& stored);

// After a create that failed: when a concurrent request with the same key stored it first, the answer to
// this one as its retry (`replay` of the stored key, or 422 for another request); std::nullopt when the
// failure had another cause.
template <class Replay>
std::optional<Response> key_race_answer(const Request& request, const JobStore& store,
                                        const IdempotencyCheck& check, Replay&& replay) {
  if (!check.key) return std::nullopt;
  const auto stored = store.find_key(check.key->key);
  if (!stored) return std::nullopt;
  if (stored->key.request_hash == check.key->request_hash) return replay(*stored);
  return key_reused_response(request, *stored);
}

}  // namespace grainflow::server
