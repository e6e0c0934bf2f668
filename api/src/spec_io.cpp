#include "grainflow/api/spec_io.hpp"

#include <algorithm>
#include <vector>

#include "grainflow/api/parameter.hpp"
#include "grainflow/api/sha256.hpp"

namespace grainflow::api {
namespace {

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

bool is_group(std::string_view name) {
  return std::any_of(parameter_groups().begin(), parameter_groups().end(),
                     [&](const ParameterGroup& g) { return g.name == name; });
}

std::string unknown_message(const std::string& path) {
  std::string message = "unknown field";
  const std::string suggestion = suggest_field(path);
  if (!suggestion.empty()) message += " (did you mean " + suggestion + "?)";
  return message + "; see `grainflow schema` for the allowed fields";
}

// Groups a scenario does not use are left out of the hash: their values cannot change the result.
bool group_used(std::string_view group, const JobSpec& spec) {
  const scenario_kind kind = spec.scenario.kind;
  if (group == "column" || group == "gate") return kind == scenario_kind::collapse;
  if (group == "grains") return kind != scenario_kind::dam_break;
  if (group == "settling") return kind == scenario_kind::settling;
  if (group == "dam_break") return kind == scenario_kind::dam_break;
  if (group == "fluid")
    return kind != scenario_kind::collapse || spec.fluid.depth > 0.0 || spec.fluid.air_in_dry_runs;
  return true;
}

}  // namespace

std::string suggest_field(std::string_view path) {
  std::string best;
  std::size_t best_distance = 4;
  for (const auto& p : parameters()) {
    const std::size_t d = edit_distance(path, p.path);
    if (d < best_distance) {
      best_distance = d;
      best = p.path;
    }
  }
  return best;
}

SpecReport apply_set_value(std::string_view path, const nlohmann::json& value, JobSpec& spec) {
  SpecReport report;
  const Parameter* p = find_parameter(path);
  if (!p) {
    report.error(std::string(path), std::string(path) + ": " + unknown_message(std::string(path)));
    return report;
  }
  const std::string reason = p->check(value);
  if (!reason.empty()) {
    report.error(p->path, p->path + ": " + reason);
    return report;
  }
  p->set(spec, value);
  return report;
}

SpecReport apply_json(const nlohmann::json& document, JobSpec& spec) {
  SpecReport report;
  if (!document.is_object()) {
    report.error(
        "", "the job spec must be a JSON object with the groups " + [] {
          std::string names;
          for (const auto& g : parameter_groups()) names += (names.empty() ? "" : ", ") + std::string(g.name);
          return names;
        }());
    return report;
  }
  for (const auto& [group, members] : document.items()) {
    if (!is_group(group)) {
      report.error(group, group + ": " + unknown_message(group));
      continue;
    }
    if (!members.is_object()) {
      report.error(group, group + ": must be an object of " + group + ".* fields, not " + members.dump());
      continue;
    }
    for (const auto& [name, value] : members.items())
      report.merge(apply_set_value(group + "." + name, value, spec));
  }
  return report;
}

SpecReport apply_set(std::string_view assignment, JobSpec& spec) {
  SpecReport report;
  const std::size_t eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    report.error("", "override \"" + std::string(assignment) +
                         "\" is not of the form path=value, e.g. "
                         "grains.diameter=0.001");
    return report;
  }
  const std::string path(assignment.substr(0, eq));
  const std::string_view text = assignment.substr(eq + 1);
  const Parameter* p = find_parameter(path);
  if (!p) {
    report.error(path, path + ": " + unknown_message(path));
    return report;
  }
  nlohmann::json value;
  std::string reason;
  if (!p->parse_text(text, value, reason)) {
    report.error(path, path + ": " + reason);
    return report;
  }
  return apply_set_value(path, value, spec);
}

nlohmann::json to_json(const JobSpec& spec) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& p : parameters()) out[std::string(p.group)][std::string(p.name)] = p.get(spec);
  return out;
}

nlohmann::json physics_json(const JobSpec& spec) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& p : parameters()) {
    if (!p.physics || !group_used(p.group, spec)) continue;
    out[std::string(p.group)][std::string(p.name)] = p.get(spec);
  }
  return out;
}

std::string spec_hash(const JobSpec& spec) {
  return sha256_hex(physics_json(spec).dump());
}

}  // namespace grainflow::api
