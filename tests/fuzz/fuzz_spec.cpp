// Fuzz target: the job-spec reader and validator as the daemon runs them on a request body (JSON text ->
// request form -> preset, resolution, overlay, overrides -> validation -> canonical form, hash, estimate,
// the report as the response body), and the --set path with the whole input as one "path=value" override.
// Bad input ends in a SpecReport with errors or, for text that is not acceptable JSON, a JsonInputError;
// any other exception, a sanitizer report or a broken invariant (check()) is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "grainflow/api/estimate.hpp"
#include "grainflow/api/json_input.hpp"
#include "grainflow/api/presets.hpp"
#include "grainflow/api/spec_io.hpp"
#include "grainflow/api/validation.hpp"

namespace {

namespace api = grainflow::api;
using nlohmann::json;

void check(bool condition, const char* invariant) {
  if (condition) return;
  std::fprintf(stderr, "fuzz_spec: invariant broken: %s\n", invariant);
  std::abort();
}

// The report as the daemon sends it (field names and messages may quote the input's bytes).
std::string report_text(const api::SpecReport& report) {
  return report.to_json().dump(-1, ' ', false, json::error_handler_t::replace);
}

// A spec that build_spec accepted: it validates on its own, and its canonical form reads back into the same
// spec (same canonical form, same hash), which is what the daemon relies on when it stores to_json(spec).
void check_usable(const api::JobSpec& spec, const api::ValidationLimits& limits) {
  check(api::validate(spec, limits).ok(), "a spec build_spec accepted validates");
  const json canonical = api::to_json(spec);
  const std::string hash = api::spec_hash(spec);
  check(hash.size() == 64, "spec_hash is 64 hex digits");
  api::JobSpec reread;
  check(api::apply_json(canonical, reread).ok(), "the canonical form of an accepted spec reads back");
  check(api::to_json(reread) == canonical, "the canonical form round-trips");
  check(api::spec_hash(reread) == hash, "the hash survives the round trip");
  (void)api::to_json(api::estimate(spec)).dump();
}

// POST /api/v1/jobs (and ?dry_run=1): the body as request form or plain spec.
void run_request(std::string_view text, const api::ValidationLimits& limits) {
  json body;
  try {
    body = api::parse_json_input(text);
  } catch (const api::JsonInputError&) {
    return;  // the daemon answers 400 with the message
  }
  api::SpecRequest request;
  api::SpecReport report = api::request_from_json(body, request);
  api::JobSpec spec;
  if (report.ok()) report.merge(api::build_spec(request, spec, limits));
  (void)report_text(report);
  if (report.ok()) check_usable(spec, limits);
}

// `grainflow spec --set path=value`: apply_set alone, and through build_spec as one of its assignments.
void run_set(std::string_view text, const api::ValidationLimits& limits) {
  api::JobSpec spec;
  (void)report_text(api::apply_set(text, spec));
  api::SpecRequest request;
  request.assignments.emplace_back(text);
  api::JobSpec built;
  const api::SpecReport report = api::build_spec(request, built, limits);
  (void)report_text(report);
  if (report.ok()) check_usable(built, limits);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const api::ValidationLimits limits;  // the daemon's defaults
  try {
    run_request(text, limits);
    run_set(text, limits);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_spec: exception escaped: %s\n", e.what());
    std::abort();
  }
  return 0;
}
