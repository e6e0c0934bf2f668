#pragma once
// The CLI's job-spec subcommands (schema, presets, params, spec, validate): they work without a daemon.
#include <CLI/CLI.hpp>

namespace grainflow::cli {

// Exit codes of every grainflow subcommand (documented in `grainflow --help`).
enum ExitCode : int {
  exit_ok = 0,
  exit_failure = 1,       // runtime error (file unreadable, ...)
  exit_usage = 2,         // bad command line
  exit_invalid_spec = 3,  // the spec has field errors
};

void add_spec_commands(CLI::App& app);

}  // namespace grainflow::cli
