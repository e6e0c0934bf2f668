#pragma once
// The CLI's daemon client commands (submit, status, list, watch, wait, cancel, fetch, series, sweep): they
// talk to grainflowd's REST API (api/openapi.yaml) through HttpClient.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "http_client.hpp"

namespace grainflow::cli {

// --server, --token-file and --json, on every command that talks to the daemon.
struct ConnectionOptions {
  std::string server;      // "" = $GRAINFLOW_SERVER, else http://127.0.0.1:8080
  std::string token_file;  // "" = $GRAINFLOW_TOKEN (none when unset)
  bool json = false;
  CLI::Option* server_option = nullptr;
  bool server_given() const { return server_option && server_option->count() > 0; }
};
void add_connection_options(CLI::App& command, ConnectionOptions& options, bool with_json = true);

constexpr const char* default_server = "http://127.0.0.1:8080";

// One GET of a JSON document, for commands that also work locally (presets, schema with --server).
// Returns std::nullopt with `out` filled, else the exit code after printing why.
std::optional<int> daemon_get_json(const ConnectionOptions& options, const std::string& target,
                                   nlohmann::json& out);

void add_daemon_commands(CLI::App& app);

// --- pure helpers, exposed for the unit tests ---

// The exit code of a failed reply: 400 with field errors 3, other 400 2, 401/403 7, 404 8, 422 3,
// 409/413/415/429 1 (the daemon refused; the message says why), 5xx and anything else 6.
int exit_code_for_http(unsigned status, bool has_field_errors);
// The exit code of a finished job: succeeded 0, cancelled 4, failed 5; -1 while not finished.
int exit_code_for_job(const std::string& status);
bool is_terminal(const std::string& status);
// The lines a failed reply prints ("error: <field>: <reason>" for field errors, as the server wrote them).
std::vector<std::string> error_lines(unsigned status, const std::string& body);
// "collapse  45.3%  T 1.23  ETA 12 s  3.40e+06 particle-steps/s" from a job's progress object, with
// ranks_text at the end for a run on ranks.
std::string progress_text(const nlohmann::json& job);
// "4 ranks (2 x 2), imbalance 1.03" from a progress object's `ranks` (the imbalance: a collapse's grains).
std::string ranks_text(const nlohmann::json& ranks);
// "restore, 1087081 grains, KE 2.4e-05 / 1.0e-05, fast grains 37 / 10" from a progress object's `packing`
// (the fast grains in the restore only), for `grainflow jobs` and `grainflow run`'s line.
std::string packing_text(const nlohmann::json& packing);
// A 30-character bar "[########......................]".
std::string progress_bar(double fraction, int width = 30);
// The series reply {"series": {name: [..]}, "units": {name: unit}} as CSV: a header "name [unit]" and one
// row per sample; t and T first.
std::string series_csv(const nlohmann::json& reply);
// --set path=value texts as the API's "set" object; the value is typed by the parameter table when the
// path is known (else sent as given, for the daemon to reject with its own message). Malformed texts
// (no '=') are returned in `bad`.
nlohmann::json set_object(const std::vector<std::string>& sets, std::vector<std::string>& bad);

}  // namespace grainflow::cli
