#pragma once
// `grainflow run`: one job run locally, without a daemon.
#include <CLI/CLI.hpp>

namespace grainflow::cli {

void add_run_command(CLI::App& app);

}  // namespace grainflow::cli
