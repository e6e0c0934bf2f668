#include "spec_commands.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <iterator>
#include <sstream>

#include <nlohmann/json.hpp>

#include "daemon_commands.hpp"
#include "grainflow/api/estimate.hpp"
#include "grainflow/api/json_input.hpp"
#include "grainflow/api/parameter.hpp"
#include "grainflow/api/presets.hpp"
#include "grainflow/api/schema.hpp"
#include "grainflow/api/spec_io.hpp"

namespace grainflow::cli {
namespace {

using nlohmann::json;

struct SpecOptions {
  std::string preset;
  std::string resolution = "paper";
  std::vector<std::string> sets;
  std::string spec_file;
  bool as_json = false;
};

// One line per parameter, generated from the table: the reference of every --set key.
std::string parameter_reference() {
  std::ostringstream os;
  os << "Parameters (--set path=value; units SI; null = derived):\n";
  for (const auto& p : api::parameters()) {
    os << "  " << std::left << std::setw(36) << p.path << " default " << std::setw(12)
       << api::format_value(p.default_value, p.unit) << " " << p.allowed_text() << "\n      " << p.doc
       << "\n";
  }
  return os.str();
}

int run_spec(const SpecOptions& o) {
  api::JobSpec spec;
  api::SpecReport report;
  if (auto code = spec_from_command_line(o.preset, o.resolution, o.spec_file, o.sets, spec, report))
    return *code;
  if (o.as_json) {
    json out = report.to_json();
    out["valid"] = report.ok();
    if (report.ok()) {
      out["spec"] = api::to_json(spec);
      out["spec_hash"] = api::spec_hash(spec);
      out["estimate"] = api::to_json(api::estimate(spec));
    }
    std::cout << out.dump(2) << "\n";
  } else {
    print_report(report);
    if (report.ok()) {
      std::cout << api::to_json(spec).dump(2) << "\n";
      std::cerr << "spec_hash: " << api::spec_hash(spec) << "\n";
      const api::SpecEstimate e = api::estimate(spec);
      std::cerr << "estimate: " << e.grains << " grains, " << e.dem_steps << " DEM steps, memory "
                << std::lround(e.memory_bytes / 1e6) << " MB";
      if (e.ranks > 1)
        std::cerr << " as one process, " << std::lround(e.memory_per_rank_bytes / 1e6) << " MB on rank 0 of "
                  << e.ranks << " ranks (the most)";
      if (e.projected_wall_s > 0.0) {
        std::cerr << "; projected " << std::lround(e.projected_wall_s) << " s on " << e.projected_cores
                  << (e.projected_cores == 1 ? " core" : " cores");
        if (e.ranks > 1)
          std::cerr << " at a rank imbalance of " << std::fixed << std::setprecision(3)
                    << e.projected_imbalance << std::defaultfloat;
        std::cerr << " (docs/scaling.md)";
      }
      std::cerr << "\n";
    }
  }
  return report.ok() ? exit_ok : exit_invalid_spec;
}

}  // namespace

bool read_json_file(const std::string& path, json& out, std::string& error) {
  std::ifstream in(path);
  if (!in) {
    error = "cannot read " + path;
    return false;
  }
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  try {
    out = api::parse_json_input(text);
  } catch (const api::JsonInputError& e) {
    error = path + ": not valid JSON: " + e.what();
    return false;
  }
  return true;
}

void print_report(const api::SpecReport& report) {
  for (const auto& e : report.errors) std::cerr << "error: " << e.message << "\n";
  for (const auto& w : report.warnings) std::cerr << "warning: " << w.message << "\n";
}

std::optional<int> spec_from_command_line(const std::string& preset, const std::string& resolution,
                                          const std::string& spec_file, const std::vector<std::string>& sets,
                                          api::JobSpec& spec, api::SpecReport& report) {
  api::SpecRequest request;
  request.preset = preset;
  request.resolution = resolution;
  request.assignments = sets;
  if (!spec_file.empty()) {
    std::string error;
    if (!read_json_file(spec_file, request.document, error)) {
      std::cerr << "error: " << error << "\n";
      return exit_failure;
    }
  }
  report = api::build_spec(request, spec);
  return std::nullopt;
}

void add_spec_commands(CLI::App& app) {
  // schema and presets print this build's tables; with --server, the daemon's (which may be another build).
  auto schema_server = std::make_shared<ConnectionOptions>();
  auto* schema = app.add_subcommand(
      "schema", "Print the JSON Schema of the job specification (this build's; with --server, the daemon's)");
  add_connection_options(*schema, *schema_server, false);
  schema->callback([schema_server] {
    if (!schema_server->server_given()) {
      std::cout << api::job_schema().dump(2) << "\n";
      return;
    }
    json remote;
    if (auto code = daemon_get_json(*schema_server, "/api/v1/schema", remote)) throw CLI::RuntimeError(*code);
    std::cout << remote.dump(2) << "\n";
  });

  auto* presets = app.add_subcommand(
      "presets", "List the presets (paper Table 1 and verification cases; with --server, the daemon's)");
  auto presets_json = std::make_shared<bool>(false);
  auto presets_server = std::make_shared<ConnectionOptions>();
  presets->add_flag("--json", *presets_json, "Print each preset's full spec as JSON");
  add_connection_options(*presets, *presets_server, false);
  presets->callback([presets_json, presets_server] {
    json all = json::object();
    if (presets_server->server_given()) {
      json remote;
      if (auto code = daemon_get_json(*presets_server, "/api/v1/presets", remote))
        throw CLI::RuntimeError(*code);
      for (const auto& p : remote.value("presets", json::array())) {
        const std::string name = p.value("name", "");
        if (*presets_json) {
          all[name] = {{"description", p.value("description", "")},
                       {"spec", p.value("spec", json::object())}};
        } else {
          const json e = p.value("estimate", json::object());
          std::cout << std::left << std::setw(10) << name << " " << p.value("description", "") << "\n"
                    << std::setw(10) << ""
                    << " grains " << e.value("grains", std::int64_t{0}) << ", cells "
                    << e.value("cell_count", std::int64_t{0}) << ", end " << e.value("end_time_s", 0.0)
                    << " s\n";
        }
      }
      if (*presets_json) std::cout << all.dump(2) << "\n";
      return;
    }
    for (const auto& p : api::preset_list()) {
      api::JobSpec spec;
      api::make_preset(p.name, spec);
      if (*presets_json) {
        all[std::string(p.name)] = {{"description", p.doc}, {"spec", api::to_json(spec)}};
      } else {
        const auto e = api::estimate(spec);
        std::cout << std::left << std::setw(10) << p.name << " " << p.doc << "\n"
                  << std::setw(10) << ""
                  << " grains " << e.grains << ", cells " << e.cell_count << ", end " << e.end_time << " s\n";
      }
    }
    if (*presets_json) std::cout << all.dump(2) << "\n";
  });

  auto* params = app.add_subcommand("params", "List every job parameter: unit, default, allowed range, doc");
  params->callback([] { std::cout << parameter_reference(); });

  auto options = std::make_shared<SpecOptions>();
  auto* spec = app.add_subcommand("spec",
                                  "Build a job spec from a preset, a resolution, a file and overrides; "
                                  "validate it and print its canonical form and hash");
  spec->add_option("--preset", options->preset,
                   "D1, D2, S1, S2, S1-loose, S1-dense, D1-loose, settling or dam_break");
  spec->add_option("--resolution", options->resolution, "paper, coarse or tiny")->capture_default_str();
  spec->add_option("--set", options->sets, "Override one parameter: path=value (repeatable)");
  spec->add_option("--spec", options->spec_file, "JSON spec file overlaid on the preset");
  spec->add_flag("--json", options->as_json,
                 "Print {valid, errors, warnings, spec, spec_hash, estimate} as JSON");
  spec->footer(parameter_reference());
  spec->callback([options] { throw CLI::RuntimeError(run_spec(*options)); });

  auto file = std::make_shared<std::string>();
  auto validate_json = std::make_shared<bool>(false);
  auto* validate = app.add_subcommand("validate", "Validate a JSON job spec file (exit 3 on field errors)");
  validate->add_option("file", *file, "Spec file")->required();
  validate->add_flag("--json", *validate_json, "Print the report as JSON");
  validate->callback([file, validate_json] {
    SpecOptions o;
    o.spec_file = *file;
    o.as_json = *validate_json;
    throw CLI::RuntimeError(run_spec(o));
  });
}

}  // namespace grainflow::cli
