#pragma once
// The CLI's job-spec subcommands (schema, presets, params, spec, validate): they work without a daemon.
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "grainflow/api/issues.hpp"
#include "grainflow/api/job_spec.hpp"

namespace grainflow::cli {

// Exit codes of every grainflow subcommand (documented in `grainflow --help`).
enum ExitCode : int {
  exit_ok = 0,
  exit_failure = 1,       // runtime error (file unreadable, ...)
  exit_usage = 2,         // bad command line
  exit_invalid_spec = 3,  // the spec has field errors (or needs what this build cannot run)
  exit_cancelled = 4,     // the run (or the job waited for) was cancelled; its partial result was kept
  exit_job_failed = 5,    // the job waited for failed
  exit_unreachable = 6,   // grainflowd unreachable, timed out, or answered an HTTP error (5xx)
  exit_unauthorized = 7,  // grainflowd refused the bearer token (HTTP 401)
  exit_not_found = 8,     // no such job or sweep (HTTP 404)
};

void add_spec_commands(CLI::App& app);

// Reads a JSON file through api::parse_json_input (nesting and number bounds); false with `error` saying
// why (unreadable, not JSON, too deep).
bool read_json_file(const std::string& path, nlohmann::json& out, std::string& error);

// The spec a command line asks for: preset -> resolution -> --spec file -> --set overrides, validated.
// Returns std::nullopt on success (spec and report filled), else the exit code after printing why
// (an unreadable or malformed file).
std::optional<int> spec_from_command_line(const std::string& preset, const std::string& resolution,
                                          const std::string& spec_file, const std::vector<std::string>& sets,
                                          api::JobSpec& spec, api::SpecReport& report);

// Field errors and warnings on stderr, one per line ("error: <field>: <reason>").
void print_report(const api::SpecReport& report);

}  // namespace grainflow::cli
