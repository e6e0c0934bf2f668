#pragma once
// The CLI's job-spec subcommands (schema, presets, params, spec, validate): they work without a daemon.
#include <CLI/CLI.hpp>

namespace grainflow::cli {

// Exit codes of every grainflow subcommand (documented in `grainflow --help`).
enum ExitCode : int {
  exit_ok = 0,
  exit_failure = 1,       // runtime error (file unreadable, ...)
  exit_usage = 2,         // bad command line
  exit_invalid_spec = 3,  // the spec has field errors (or needs what this build cannot run)
  exit_cancelled = 4,     // the run was interrupted; its partial result was kept
};

void add_spec_commands(CLI::App& app);

}  // namespace grainflow::cli
