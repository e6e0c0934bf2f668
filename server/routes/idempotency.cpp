#include "routes/idempotency.hpp"

#include "grainflow/api/sha256.hpp"

namespace grainflow::server {

IdempotencyCheck check_idempotency(const Request& request, const JobStore& store, const std::string& kind,
                                   const nlohmann::json& body) {
  IdempotencyCheck out;
  const auto found = request.find(idempotency_header);
  if (found == request.end()) return out;
  const std::string key(found->value().data(), found->value().size());
  bool printable = !key.empty() && key.size() <= 128;
  for (const char c : key)
    if (c < 0x20 || c > 0x7e) printable = false;
  if (!printable) {
    out.refusal = error_response(request, http::status::bad_request,
                                 std::string(idempotency_header) +
                                     ": the key must be 1 to 128 printable ASCII characters (got " +
                                     std::to_string(key.size()) + " bytes)");
    return out;
  }
  const std::string identity = kind + "\n" + query_parameter(request, "force") + "\n" +
                               body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  out.key = IdempotencyKey{key, kind, api::sha256_hex(identity)};
  if (auto stored = store.find_key(key)) {
    if (stored->key.request_hash != out.key->request_hash || stored->key.kind != kind)
      out.refusal = key_reused_response(request, *stored);
    else
      out.replay = std::move(stored);
  }
  return out;
}

Response key_reused_response(const Request& request, const StoredKey& stored) {
  return error_response(request, http::status::unprocessable_entity,
                        std::string(idempotency_header) +
                            ": this key was used for another request (POST /api/v1/" + stored.key.kind +
                            ", which made " + stored.created_id + "); send a new key with a new request");
}

}  // namespace grainflow::server
