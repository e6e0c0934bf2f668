// grainflow: the command-line client.
#include <iostream>

#include <CLI/CLI.hpp>

#include "run_command.hpp"
#include "spec_commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"grainflow: CFD-DEM simulations of dry and submerged granular column collapses"};
  app.require_subcommand(1);
  app.footer(
      "Exit codes: 0 success, 1 runtime error, 2 bad command line, 3 invalid job spec (errors are printed "
      "one per line as 'error: <field>: <reason>'), 4 run cancelled (partial result kept).");
  grainflow::cli::add_spec_commands(app);
  grainflow::cli::add_run_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? grainflow::cli::exit_ok : grainflow::cli::exit_usage;
  }
  return grainflow::cli::exit_ok;
}
