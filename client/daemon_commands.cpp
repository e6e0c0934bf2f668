#include "daemon_commands.hpp"

#include <unistd.h>

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <random>
#include <sstream>
#include <thread>

#include "grainflow/api/parameter.hpp"
#include "spec_commands.hpp"

namespace grainflow::cli {
namespace {

using nlohmann::json;

constexpr auto poll_interval = std::chrono::seconds(1);
constexpr auto event_idle_timeout = std::chrono::seconds(45);  // keep-alives come every 15 s

json parse_or_null(const std::string& text) {
  return json::parse(text, nullptr, /*allow_exceptions=*/false);
}

// The HTTP client a command line asks for, or the exit code after printing why not.
std::optional<int> make_client(const ConnectionOptions& o, std::unique_ptr<HttpClient>& client) {
  std::string server = o.server;
  if (server.empty()) {
    const char* env = std::getenv("GRAINFLOW_SERVER");
    server = env && *env ? env : default_server;
  }
  std::string reason;
  const auto url = parse_server_url(server, reason);
  if (!url) {
    std::cerr << "error: " << reason << "\n";
    return exit_usage;
  }
  std::string token;
  if (!o.token_file.empty()) {
    std::ifstream in(o.token_file);
    if (!in || !std::getline(in, token)) {
      std::cerr << "error: --token-file: cannot read " << o.token_file << "\n";
      return exit_failure;
    }
    while (!token.empty() && (token.back() == '\r' || token.back() == ' ')) token.pop_back();
  } else if (const char* env = std::getenv("GRAINFLOW_TOKEN")) {
    token = env;
  }
  client = std::make_unique<HttpClient>(*url, token);
  return std::nullopt;
}

int print_error_reply(const HttpReply& r) {
  const json body = parse_or_null(r.body);
  for (const auto& line : error_lines(r.status, r.body)) std::cerr << line << "\n";
  const bool fields =
      body.is_object() && body.contains("errors") && body["errors"].is_array() && !body["errors"].empty();
  return exit_code_for_http(r.status, fields);
}

void print_warnings(const json& body) {
  if (!body.is_object() || !body.contains("warnings") || !body["warnings"].is_array()) return;
  for (const auto& w : body["warnings"])
    std::cerr << "warning: " << (w.is_object() ? w.value("message", w.dump()) : w.dump()) << "\n";
}

// A JSON reply of the expected status; else std::nullopt after printing the error (code in `code`).
std::optional<json> expect_json(const HttpReply& r, std::initializer_list<unsigned> ok, int& code) {
  for (const unsigned s : ok) {
    if (r.status != s) continue;
    json body = parse_or_null(r.body);
    if (body.is_discarded()) {
      std::cerr << "error: grainflowd answered HTTP " << r.status << " with a body that is not JSON\n";
      code = exit_unreachable;
      return std::nullopt;
    }
    return body;
  }
  code = print_error_reply(r);
  return std::nullopt;
}

std::string format_time(const json& t) {
  if (!t.is_number() || t.get<double>() <= 0.0) return "-";
  const std::time_t seconds = static_cast<std::time_t>(t.get<double>());
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%S UTC", &tm);
  return text;
}

std::string number(const json& v, int precision = 3) {
  if (!v.is_number()) return v.is_null() ? "-" : v.dump();
  std::ostringstream os;
  os << std::setprecision(precision) << v.get<double>();
  return os.str();
}

std::string str(const json& j, const char* key) {
  return j.is_object() && j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : "";
}

// One line saying how a finished job ended.
std::string outcome_text(const json& job) {
  const std::string status = str(job, "status");
  std::string text = str(job, "id") + " " + status;
  const json& s = job.contains("summary") ? job["summary"] : json();
  if (s.is_object() && status != "failed")
    text += ": (L-L0)/L0 " + number(s.value("final_runout_over_l0", json())) + ", final T " +
            number(s.value("final_T", json())) + ", T at rest " + number(s.value("T_at_rest", json()));
  if (!str(job, "error").empty()) text += ": " + str(job, "error");
  return text;
}

// Shows one job state while watching: a bar redrawn in place on a TTY, one line per change otherwise,
// or one JSON object per line.
class JobDisplay {
 public:
  enum class Mode { quiet, json, tty, lines };
  explicit JobDisplay(Mode mode) : mode_(mode) {}

  void show(const json& job) {
    const std::string key = job.value("status", json()).dump() + job.value("progress", json()).dump();
    if (key == last_) return;
    last_ = key;
    const std::string status = str(job, "status");
    switch (mode_) {
      case Mode::quiet:
        break;
      case Mode::json:
        std::cout << job.dump() << std::endl;
        break;
      case Mode::tty: {
        const json& p = job.contains("progress") ? job["progress"] : json();
        const double fraction = p.is_object() ? p.value("fraction", 0.0) : 0.0;
        std::cout << "\r" << progress_bar(is_terminal(status) && status == "succeeded" ? 1.0 : fraction)
                  << " " << std::left << std::setw(9) << status << " " << progress_text(job) << "\033[K"
                  << std::flush;
        drawn_ = true;
        break;
      }
      case Mode::lines:
        std::cout << str(job, "id") << " " << status << " " << progress_text(job) << std::endl;
        break;
    }
  }

  // The last line, once the job has finished.
  void finish(const json& job) {
    if (mode_ == Mode::json) return;
    if (drawn_) std::cout << "\n";
    std::cout << outcome_text(job) << std::endl;
  }

 private:
  Mode mode_;
  std::string last_;
  bool drawn_ = false;
};

// Follows one job until it finishes: its event stream when the daemon has one, else GET every second.
// Returns the exit code (the job's outcome, or why it could not be followed).
int follow_job(HttpClient& client, const std::string& id, JobDisplay& display, bool print_final_json) {
  json last;
  bool done = false;
  bool streamed = false;
  SseParser parser;
  const std::string target = "/api/v1/jobs/" + url_encode(id);
  try {
    const HttpReply r = client.stream(
        target + "/events", "text/event-stream",
        [&](unsigned status, const std::string& type) {
          streamed = status == 200 && type == "text/event-stream";
          return streamed;
        },
        [&](const char* data, std::size_t n) {
          parser.feed(std::string_view(data, n), [&](const SseEvent& e) {
            if (done || e.event != "job") return;
            const json job = parse_or_null(e.data);
            if (!job.is_object()) return;
            last = job;
            display.show(job);
            done = is_terminal(str(job, "status"));
          });
          return !done;
        },
        event_idle_timeout);
    // 404: no such job or no event route in this daemon (older build); polling tells which.
    if (!streamed && r.status != 404) return print_error_reply(r);
  } catch (const TransportError&) {
    if (!streamed) throw;  // could not even ask
    // The stream broke off: go on by polling.
  }
  while (!done) {
    if (!last.is_null()) std::this_thread::sleep_for(poll_interval);
    int code = 0;
    const auto job = expect_json(client.request("GET", target), {200}, code);
    if (!job) return code;
    last = *job;
    last.erase("spec");
    last.erase("preflight");
    display.show(last);
    done = is_terminal(str(last, "status"));
  }
  if (print_final_json) {
    int code = 0;
    const auto full = expect_json(client.request("GET", target), {200}, code);
    if (!full) return code;
    std::cout << full->dump(2) << "\n";
  } else {
    display.finish(last);
  }
  return exit_code_for_job(str(last, "status"));
}

// A sweep's table, one row per job, then the power-law fits of its analysis beside the published laws.
// (L-L0)/L0 is the connected-deposit front's runout; "thr." the threshold front's (front_x).
void print_sweep(const json& sweep) {
  std::cout << "sweep " << str(sweep, "id") << ": " << sweep.value("finished", 0) << " of "
            << sweep.value("total", 0) << " jobs finished\n";
  std::cout << std::left << std::setw(18) << "JOB" << std::setw(11) << "STATUS" << std::setw(8) << "A"
            << std::setw(6) << "SEED" << std::setw(11) << "(L-L0)/L0" << std::setw(10) << "thr."
            << std::setw(11) << "(L-L0)/h0" << std::setw(9) << "H/L0" << std::setw(9) << "T_stop"
            << "T at rest\n";
  for (const auto& row : sweep.value("table", json::array()))
    std::cout << std::left << std::setw(18) << str(row, "job") << std::setw(11) << str(row, "status")
              << std::setw(8) << number(row.value("aspect_ratio", json())) << std::setw(6)
              << number(row.value("seed", json())) << std::setw(11)
              << number(row.value("final_runout_deposit_over_l0", json())) << std::setw(10)
              << number(row.value("final_runout_over_l0", json())) << std::setw(11)
              << number(row.value("final_runout_over_h0", json())) << std::setw(9)
              << number(row.value("height_over_l0", json())) << std::setw(9)
              << number(row.value("T_stop", json())) << number(row.value("T_at_rest", json())) << "\n";
  const json& analysis = sweep.contains("analysis") ? sweep["analysis"] : json();
  if (!analysis.is_object()) return;
  auto range = [](const json& ci) {
    return ci.is_array() ? " [" + number(ci[0]) + ", " + number(ci[1]) + "]" : std::string(" [-]");
  };
  std::cout << "\nfits y = lambda a^alpha (least squares on ln y; 95 % intervals from the runs' scatter)\n";
  const std::pair<const char*, const char*> quantities[] = {
      {"runout_over_l0", "(L-L0)/L0"}, {"height_over_l0", "H/L0"}, {"T_stop", "T_stop"}};
  for (const auto& [key, label] : quantities) {
    const json q = analysis.value("quantities", json::object()).value(key, json());
    if (!q.is_object()) continue;
    const json fit = q.value("fit", json::object());
    const json segments = fit.value("segments", json::array());
    std::cout << "  " << std::setw(10) << label;
    if (segments.empty()) {
      std::cout << "no fit (needs runs at two ratios)\n";
      continue;
    }
    const std::string rule = str(fit, "break_rule");
    std::cout << (rule == "none" ? std::string("one law")
                                 : "break at a = " + number(fit.value("break", json())) + " (" +
                                       (rule == "data" ? "chosen by the data" : "given") + ")")
              << "\n";
    for (const auto& seg : segments) {
      std::cout << "    a in [" << number(seg.value("a_min", json())) << ", "
                << number(seg.value("a_max", json())) << "], " << seg.value("runs", 0) << " runs: lambda "
                << number(seg.value("lambda", json())) << range(seg.value("lambda_ci95", json()))
                << ", alpha " << number(seg.value("alpha", json())) << range(seg.value("alpha_ci95", json()));
      if (seg.contains("fixed_alpha"))
        std::cout << "; at alpha = " << number(seg["fixed_alpha"].value("alpha", json())) << " lambda "
                  << number(seg["fixed_alpha"].value("lambda", json()))
                  << range(seg["fixed_alpha"].value("lambda_ci95", json()));
      std::cout << "\n";
    }
  }
  std::cout << "published (quasi-2-D):\n";
  for (const auto& ref : analysis.value("references", json::array())) {
    std::cout << "  " << str(ref, "name") << ", " << str(ref, "quantity") << ":";
    for (const auto& law : ref.value("laws", json::array())) {
      std::cout << " ";
      if (law.contains("a_max")) std::cout << "a <= " << number(law["a_max"]) << " ";
      if (law.contains("a_min")) std::cout << "a >= " << number(law["a_min"]) << " ";
      const json lambda = law.value("lambda", json());
      std::cout << (lambda.is_number() ? number(lambda) + " " : std::string("~ ")) << "a^"
                << number(law.value("alpha", json()));
      if (law.contains("alpha_uncertainty")) std::cout << " +- " << number(law["alpha_uncertainty"]);
      std::cout << ";";
    }
    std::cout << "\n";
  }
}

// The exit code of a finished sweep: 5 if a job failed, else 4 if one was cancelled, else 0.
int sweep_outcome(const json& sweep) {
  int code = exit_ok;
  for (const auto& row : sweep.value("table", json::array())) {
    const int c = exit_code_for_job(str(row, "status"));
    if (c == exit_job_failed) return c;
    if (c == exit_cancelled) code = c;
  }
  return code;
}

int follow_sweep(HttpClient& client, const std::string& id, bool watch, bool as_json, bool tty,
                 const std::string& query = "") {
  std::string last;
  for (bool first = true;; first = false) {
    if (!first) std::this_thread::sleep_for(poll_interval);
    int code = 0;
    const auto sweep =
        expect_json(client.request("GET", "/api/v1/sweeps/" + url_encode(id) + query), {200}, code);
    if (!sweep) return code;
    const bool finished = sweep->value("finished", 0) >= sweep->value("total", 0);
    if (!watch || finished) {
      if (tty && !first) std::cout << "\n";
      if (as_json)
        std::cout << sweep->dump(2) << "\n";
      else
        print_sweep(*sweep);
      return watch ? sweep_outcome(*sweep) : exit_ok;
    }
    std::ostringstream line;
    line << "sweep " << id << ": " << sweep->value("finished", 0) << " of " << sweep->value("total", 0)
         << " jobs finished";
    if (line.str() != last) {
      last = line.str();
      if (as_json)
        std::cout << sweep->dump() << std::endl;
      else if (tty)
        std::cout << "\r" << last << "\033[K" << std::flush;
      else
        std::cout << last << std::endl;
    }
  }
}

bool is_sweep_id(const std::string& id) {
  return !id.empty() && id.front() == 's';
}

void print_job(const json& job) {
  const auto row = [](const char* name, const std::string& value) {
    std::cout << std::left << std::setw(12) << name << value << "\n";
  };
  row("id", str(job, "id"));
  std::string status = str(job, "status");
  if (job.value("cancel_requested", false) && !is_terminal(status)) status += " (cancel requested)";
  row("status", status);
  if (job.contains("progress") && job["progress"].is_object()) row("progress", progress_text(job));
  row("preset", str(job, "preset") + " " + str(job, "resolution") +
                    ", a = " + number(job.value("aspect_ratio", json())) +
                    (job.value("submerged", false) ? ", submerged" : ", dry"));
  if (!str(job, "sweep_id").empty()) row("sweep", str(job, "sweep_id"));
  row("spec hash", str(job, "spec_hash"));
  row("created", format_time(job.value("created_at", json())));
  row("started", format_time(job.value("started_at", json())));
  row("finished", format_time(job.value("finished_at", json())));
  if (!str(job, "error").empty()) row("error", str(job, "error"));
  if (job.contains("summary") && job["summary"].is_object()) {
    std::cout << "summary\n";
    for (const auto& [key, value] : job["summary"].items())
      if (!value.is_array() && !value.is_object())
        std::cout << "  " << std::left << std::setw(22) << key
                  << (value.is_number() ? number(value, 6) : value.dump()) << "\n";
  }
}

// A random Idempotency-Key: one per submit or sweep invocation, sent again with each of its retries, so
// that a POST whose response was lost does not create a second job or sweep.
std::string idempotency_key() {
  std::random_device device;
  std::string key = "gfcli-";
  for (int i = 0; i < 4; ++i) {
    char part[9];
    std::snprintf(part, sizeof part, "%08x", static_cast<unsigned>(device()));
    key += part;
  }
  return key;
}

// POST with the invocation's Idempotency-Key; a transport failure (timeout, dropped connection) is retried
// twice with the same key, after 1 s and 2 s.
HttpReply post_once(HttpClient& client, const std::string& target, const std::string& body,
                    const std::string& key) {
  for (int attempt = 0;; ++attempt) {
    try {
      return client.request("POST", target, body, "application/json", {{"Idempotency-Key", key}});
    } catch (const TransportError& e) {
      if (attempt >= 2) throw;
      std::cerr << "warning: " << e.what() << "; retrying with the same Idempotency-Key\n";
      std::this_thread::sleep_for(std::chrono::seconds(attempt + 1));
    }
  }
}

// --- the commands ---

struct SpecArgs {
  std::string preset, resolution = "paper", spec_file;
  std::vector<std::string> sets;
};

// The request form {preset, resolution, set, spec} of a command line, or the exit code after printing why.
std::optional<int> job_request(const SpecArgs& a, json& body) {
  body = json::object();
  if (!a.preset.empty()) body["preset"] = a.preset;
  body["resolution"] = a.resolution;
  std::vector<std::string> bad;
  json set = set_object(a.sets, bad);
  for (const auto& b : bad)
    std::cerr << "error: override \"" << b
              << "\" is not of the form path=value, e.g. grains.diameter=0.001\n";
  if (!bad.empty()) return exit_invalid_spec;
  if (!set.empty()) body["set"] = set;
  if (!a.spec_file.empty()) {
    std::string error;
    if (!read_json_file(a.spec_file, body["spec"], error)) {
      std::cerr << "error: " << error << "\n";
      return exit_failure;
    }
  }
  return std::nullopt;
}

struct SubmitArgs : SpecArgs {
  bool dry_run = false, force = false;
};

int submit(HttpClient& client, const SubmitArgs& a, const ConnectionOptions& o) {
  json body;
  if (auto code = job_request(a, body)) return *code;
  std::string target = "/api/v1/jobs";
  if (a.dry_run)
    target += "?dry_run=1";
  else if (a.force)
    target += "?force=1";
  int code = 0;
  const auto reply = expect_json(post_once(client, target, body.dump(), idempotency_key()), {200, 201}, code);
  if (!reply) return code;
  print_warnings(*reply);
  if (a.dry_run) {
    if (o.json) {
      std::cout << reply->dump(2) << "\n";
    } else {
      const json& e = reply->value("estimate", json::object());
      std::cout << "valid; spec_hash " << str(*reply, "spec_hash") << "\n";
      for (const auto& [key, value] : e.items())
        if (!value.is_object() && !value.is_array())
          std::cout << "  " << std::left << std::setw(26) << key << value.dump() << "\n";
    }
    return exit_ok;
  }
  const std::string id = str(*reply, "id");
  const bool reused = reply->value("reused", false);
  const bool attached = reply->value("attached", false);
  if (o.json) {
    const auto job = expect_json(client.request("GET", "/api/v1/jobs/" + url_encode(id)), {200}, code);
    if (!job) return code;
    json out = *job;
    out["reused"] = reused;
    out["attached"] = attached;
    out["warnings"] = reply->value("warnings", json::array());
    std::cout << out.dump(2) << "\n";
  } else {
    std::cout << id << "\n";
    std::cerr << (reused ? "reused the finished job " + id +
                               " with the same spec hash (pass --force to run it again)"
                  : attached ? "attached to the " + str(*reply, "status") + " job " + id +
                                   " with the same spec hash (pass --force to run another)"
                             : "submitted " + id + ": " + str(*reply, "status"))
              << "\n";
  }
  return exit_ok;
}

struct ListArgs {
  std::string status, preset, sweep, min_a, max_a, submerged, created_after, created_before, limit, offset;
};

int list(HttpClient& client, const ListArgs& a, const ConnectionOptions& o) {
  std::string query;
  const auto add = [&query](const char* name, const std::string& value) {
    if (value.empty()) return;
    query += (query.empty() ? "?" : "&") + std::string(name) + "=" + url_encode(value);
  };
  add("status", a.status);
  add("preset", a.preset);
  add("sweep", a.sweep);
  add("min_aspect_ratio", a.min_a);
  add("max_aspect_ratio", a.max_a);
  add("submerged", a.submerged);
  add("created_after", a.created_after);
  add("created_before", a.created_before);
  add("limit", a.limit);
  add("offset", a.offset);
  int code = 0;
  const auto page = expect_json(client.request("GET", "/api/v1/jobs" + query), {200}, code);
  if (!page) return code;
  if (o.json) {
    std::cout << page->dump(2) << "\n";
    return exit_ok;
  }
  const json jobs = page->value("jobs", json::array());
  std::cout << std::left << std::setw(18) << "ID" << std::setw(11) << "STATUS" << std::setw(10) << "PRESET"
            << std::setw(8) << "RES" << std::setw(8) << "A" << std::setw(25) << "CREATED"
            << "PROGRESS / (L-L0)/L0\n";
  for (const auto& j : jobs) {
    std::string detail;
    if (j.contains("summary") && j["summary"].is_object())
      detail = number(j["summary"].value("final_runout_over_l0", json()));
    else if (j.contains("progress") && j["progress"].is_object())
      detail = progress_text(j);
    std::cout << std::left << std::setw(18) << str(j, "id") << std::setw(11) << str(j, "status")
              << std::setw(10) << str(j, "preset") << std::setw(8) << str(j, "resolution") << std::setw(8)
              << number(j.value("aspect_ratio", json())) << std::setw(25)
              << format_time(j.value("created_at", json())) << detail << "\n";
  }
  const auto offset = page->value("offset", std::int64_t{0});
  std::cout << jobs.size() << " of " << page->value("total", std::int64_t{0}) << " jobs";
  if (offset > 0) std::cout << " (from offset " << offset << ")";
  std::cout << "\n";
  return exit_ok;
}

// Given break points of a sweep's fits (status s… --break-runout/--break-height/--break-T-stop): the query
// of GET /api/v1/sweeps/{id}; the daemon checks the values (a 400 names the field and its range).
struct SweepBreakArgs {
  std::string runout, height, T_stop;
  std::string query() const {
    std::string q;
    for (const auto& [name, value] : {std::pair<const char*, const std::string*>{"break_runout", &runout},
                                      {"break_height", &height},
                                      {"break_T_stop", &T_stop}})
      if (!value->empty()) q += (q.empty() ? "?" : "&") + std::string(name) + "=" + url_encode(*value);
    return q;
  }
};

int status(HttpClient& client, const std::string& id, const ConnectionOptions& o,
           const SweepBreakArgs& breaks = {}) {
  if (is_sweep_id(id)) return follow_sweep(client, id, false, o.json, false, breaks.query());
  int code = 0;
  const auto job = expect_json(client.request("GET", "/api/v1/jobs/" + url_encode(id)), {200}, code);
  if (!job) return code;
  if (o.json)
    std::cout << job->dump(2) << "\n";
  else
    print_job(*job);
  return exit_ok;
}

int watch(HttpClient& client, const std::string& id, const ConnectionOptions& o, bool quiet) {
  const bool tty = ::isatty(STDOUT_FILENO) != 0;
  if (is_sweep_id(id)) return follow_sweep(client, id, true, o.json && !quiet, tty && !quiet);
  JobDisplay::Mode mode = quiet    ? JobDisplay::Mode::quiet
                          : o.json ? JobDisplay::Mode::json
                          : tty    ? JobDisplay::Mode::tty
                                   : JobDisplay::Mode::lines;
  JobDisplay display(mode);
  return follow_job(client, id, display, quiet && o.json);
}

int cancel(HttpClient& client, const std::string& id, const ConnectionOptions& o) {
  int code = 0;
  const auto job =
      expect_json(client.request("POST", "/api/v1/jobs/" + url_encode(id) + "/cancel"), {200, 202}, code);
  if (!job) return code;
  if (o.json)
    std::cout << job->dump(2) << "\n";
  else
    std::cout << id << " "
              << (str(*job, "status") == "cancelled"
                      ? "cancelled"
                      : "cancel requested (it was " + str(*job, "status") + "; the partial result is kept)")
              << "\n";
  return exit_ok;
}

int fetch(HttpClient& client, const std::string& id, std::string out, bool force,
          const ConnectionOptions& o) {
  namespace fs = std::filesystem;
  if (out.empty()) out = id + ".h5";
  std::error_code ec;
  if (fs::exists(out, ec) && !force) {
    std::cerr << "error: " << out << " exists; pass --force to overwrite it\n";
    return exit_failure;
  }
  const std::string partial = out + ".partial";
  std::ofstream file;
  std::uint64_t bytes = 0;
  HttpReply reply;
  try {
    reply = client.stream(
        "/api/v1/jobs/" + url_encode(id) + "/result.h5", "application/x-hdf5",
        [&](unsigned status, const std::string&) {
          if (status != 200) return false;
          file.open(partial, std::ios::binary | std::ios::trunc);
          if (!file) throw std::runtime_error("cannot write " + partial);
          return true;
        },
        [&](const char* data, std::size_t n) {
          file.write(data, static_cast<std::streamsize>(n));
          bytes += n;
          if (!file) throw std::runtime_error("writing " + partial + " failed (disk full?)");
          return true;
        },
        std::chrono::seconds(60));
  } catch (...) {
    file.close();
    fs::remove(partial, ec);
    throw;
  }
  if (reply.status != 200) return print_error_reply(reply);
  file.close();
  if (!file) {
    fs::remove(partial, ec);
    std::cerr << "error: writing " << partial << " failed\n";
    return exit_failure;
  }
  fs::rename(partial, out, ec);
  if (ec) {
    fs::remove(partial, ec);
    std::cerr << "error: cannot rename " << partial << " to " << out << ": " << ec.message() << "\n";
    return exit_failure;
  }
  if (o.json)
    std::cout << json{{"id", id}, {"path", out}, {"bytes", bytes}}.dump(2) << "\n";
  else
    std::cerr << "wrote " << out << " (" << bytes << " bytes)\n";
  return exit_ok;
}

int series(HttpClient& client, const std::string& id, const std::string& format, const ConnectionOptions& o) {
  int code = 0;
  const auto reply =
      expect_json(client.request("GET", "/api/v1/jobs/" + url_encode(id) + "/series"), {200}, code);
  if (!reply) return code;
  if (o.json || format == "json")
    std::cout << reply->dump(2) << "\n";
  else
    std::cout << series_csv(*reply);
  return exit_ok;
}

struct SweepArgs {
  std::string preset, resolution = "paper", keep;
  std::vector<std::string> sets;
  std::vector<double> ratios;
  int seeds = 0;
  bool dry_run = false, watch = false;
};

int sweep(HttpClient& client, const SweepArgs& a, const ConnectionOptions& o) {
  json body = {{"preset", a.preset}, {"resolution", a.resolution}, {"aspect_ratios", a.ratios}};
  if (!a.keep.empty()) body["keep"] = a.keep;
  if (a.seeds != 0) body["seeds"] = a.seeds;
  std::vector<std::string> bad;
  json set = set_object(a.sets, bad);
  for (const auto& b : bad)
    std::cerr << "error: override \"" << b
              << "\" is not of the form path=value, e.g. grains.diameter=0.001\n";
  if (!bad.empty()) return exit_invalid_spec;
  if (!set.empty()) body["set"] = set;
  int code = 0;
  const auto reply = expect_json(post_once(client, a.dry_run ? "/api/v1/sweeps?dry_run=1" : "/api/v1/sweeps",
                                           body.dump(), idempotency_key()),
                                 {200, 201}, code);
  if (!reply) return code;
  print_warnings(*reply);
  if (a.dry_run) {
    if (o.json) {
      std::cout << reply->dump(2) << "\n";
    } else {
      std::cout << std::left << std::setw(8) << "A" << std::setw(6) << "SEED" << std::setw(12) << "l0 m"
                << std::setw(12) << "h0 m"
                << "grains\n";
      for (const auto& j : reply->value("jobs", json::array()))
        std::cout << std::left << std::setw(8) << number(j.value("aspect_ratio", json())) << std::setw(6)
                  << number(j.value("seed", json())) << std::setw(12) << number(j.value("l0", json()), 4)
                  << std::setw(12) << number(j.value("h0", json()), 4)
                  << number(j.value("estimate", json::object()).value("grains", json()), 6) << "\n";
    }
    return exit_ok;
  }
  const std::string id = str(*reply, "id");
  if (!a.watch) {
    if (o.json) {
      std::cout << reply->dump(2) << "\n";
    } else {
      std::cout << id << "\n";
      std::cerr << "submitted sweep " << id << ": " << reply->value("jobs", json::array()).size() << " jobs";
      for (const auto& j : reply->value("jobs", json::array())) std::cerr << " " << j.get<std::string>();
      std::cerr << "\n";
    }
    return exit_ok;
  }
  if (!o.json) std::cerr << "submitted sweep " << id << "\n";
  return follow_sweep(client, id, true, o.json, ::isatty(STDOUT_FILENO) != 0);
}

// Runs a command body with a client; transport failures become exit 6 with their message.
template <class F>
int with_client(const ConnectionOptions& o, F&& body) {
  std::unique_ptr<HttpClient> client;
  if (auto code = make_client(o, client)) return *code;
  try {
    return body(*client);
  } catch (const TransportError& e) {
    std::cout << std::flush;
    std::cerr << (::isatty(STDOUT_FILENO) ? "\n" : "") << "error: " << e.what() << "\n";  // below a bar
    return exit_unreachable;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return exit_failure;
  }
}

void add_spec_args(CLI::App& c, SpecArgs& a) {
  c.add_option("--preset", a.preset, "D1, D2, S1, S2, S1-loose, S1-dense, D1-loose, settling or dam_break");
  c.add_option("--resolution", a.resolution, "paper, coarse or tiny")->capture_default_str();
  c.add_option("--set", a.sets, "Override one parameter: path=value (repeatable; see `grainflow params`)");
  c.add_option("--spec", a.spec_file, "JSON spec file overlaid on the preset")->check(CLI::ExistingFile);
}

}  // namespace

void add_connection_options(CLI::App& command, ConnectionOptions& o, bool with_json) {
  o.server_option =
      command.add_option("--server", o.server,
                         "grainflowd's address http://host:port (default $GRAINFLOW_SERVER, else " +
                             std::string(default_server) + ")");
  command.add_option("--token-file", o.token_file,
                     "File whose first line is the bearer token (default $GRAINFLOW_TOKEN)");
  if (with_json)
    command.add_flag("--json", o.json, "Print the daemon's JSON (one object per line when following)");
}

std::optional<int> daemon_get_json(const ConnectionOptions& o, const std::string& target, json& out) {
  int result = -1;
  const int code = with_client(o, [&](HttpClient& client) -> int {
    const auto body = expect_json(client.request("GET", target), {200}, result);
    if (!body) return result;
    out = *body;
    return exit_ok;
  });
  if (code == exit_ok) return std::nullopt;
  return code;
}

// Makes `command` run `action` with a client connected as `o` says; its return value is the exit status.
template <class Action>
void call_daemon_on_run(CLI::App& command, std::shared_ptr<ConnectionOptions> o, Action action) {
  command.callback([o, action] { throw CLI::RuntimeError(with_client(*o, action)); });
}

void add_daemon_commands(CLI::App& app) {
  const auto command = [&app](const char* name, const char* description) {
    auto* c = app.add_subcommand(name, description);
    c->group("Daemon commands (grainflowd's REST API)");
    return c;
  };
  {
    auto o = std::make_shared<ConnectionOptions>();
    auto a = std::make_shared<SubmitArgs>();
    auto* c = command("submit", "Submit one job to grainflowd; prints its id (--json: the created job)");
    add_spec_args(*c, *a);
    c->add_flag("--dry-run", a->dry_run, "Validate and estimate on the daemon without queueing the job");
    c->add_flag("--force", a->force,
                "Run again even if a job with the same spec hash has succeeded, is queued or is running");
    add_connection_options(*c, *o);
    call_daemon_on_run(*c, o, [o, a](HttpClient& h) { return submit(h, *a, *o); });
  }
  {
    auto o = std::make_shared<ConnectionOptions>();
    auto id = std::make_shared<std::string>();
    auto* c = command("status", "Show one job (or a sweep, id s…): status, progress, summary");
    c->add_option("id", *id, "Job id (j000123-…) or sweep id (s000123-…)")->required();
    auto breaks = std::make_shared<SweepBreakArgs>();
    c->add_option("--break-runout", breaks->runout,
                  "Sweep: the break point a of the runout fit (default: chosen by the data)");
    c->add_option("--break-height", breaks->height,
                  "Sweep: the break point a of the H/L0 fit (default: chosen by the data)");
    c->add_option("--break-T-stop", breaks->T_stop,
                  "Sweep: the break point a of the T_stop fit (default: chosen by the data)");
    add_connection_options(*c, *o);
    call_daemon_on_run(*c, o, [o, id, breaks](HttpClient& h) { return status(h, *id, *o, *breaks); });
  }
  {
    auto o = std::make_shared<ConnectionOptions>();
    auto a = std::make_shared<ListArgs>();
    auto* c = command("list", "List jobs, newest first, with the daemon's filters");
    c->add_option("--status", a->status, "queued, running, succeeded, failed or cancelled");
    c->add_option("--preset", a->preset, "Preset label (D1, D2, S1, S2, ...)");
    c->add_option("--sweep", a->sweep, "Only the jobs of this sweep id");
    c->add_option("--min-aspect-ratio", a->min_a, "Smallest aspect ratio h0/l0");
    c->add_option("--max-aspect-ratio", a->max_a, "Largest aspect ratio h0/l0");
    c->add_option("--submerged", a->submerged, "true (submerged runs) or false (dry runs)");
    c->add_option("--created-after", a->created_after, "Unix time, s");
    c->add_option("--created-before", a->created_before, "Unix time, s");
    c->add_option("--limit", a->limit, "Jobs per page, 1..500 (daemon default 50)");
    c->add_option("--offset", a->offset, "Jobs skipped (paging)");
    add_connection_options(*c, *o);
    call_daemon_on_run(*c, o, [o, a](HttpClient& h) { return list(h, *a, *o); });
  }
  for (const bool quiet : {false, true}) {
    auto o = std::make_shared<ConnectionOptions>();
    auto id = std::make_shared<std::string>();
    auto* c = quiet ? command("wait",
                              "Wait until a job (or sweep) finishes; the exit status is its outcome "
                              "(0 succeeded, 4 cancelled, 5 failed)")
                    : command("watch",
                              "Follow a job (or sweep) until it finishes: a progress bar on a terminal (T, "
                              "fraction, ETA, particle-steps/s), one line per update otherwise; exit status "
                              "as for wait");
    c->add_option("id", *id, "Job id (j000123-…) or sweep id (s000123-…)")->required();
    add_connection_options(*c, *o);
    call_daemon_on_run(*c, o, [o, id, quiet](HttpClient& h) { return watch(h, *id, *o, quiet); });
  }
  {
    auto o = std::make_shared<ConnectionOptions>();
    auto id = std::make_shared<std::string>();
    auto* c = command("cancel", "Cancel a queued or running job (a running one keeps its partial result)");
    c->add_option("id", *id, "Job id")->required();
    add_connection_options(*c, *o);
    call_daemon_on_run(*c, o, [o, id](HttpClient& h) { return cancel(h, *id, *o); });
  }
  {
    auto o = std::make_shared<ConnectionOptions>();
    auto id = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    auto force = std::make_shared<bool>(false);
    auto* c = command("fetch", "Download a job's HDF5 result (written as <file>.partial, then renamed)");
    c->add_option("id", *id, "Job id")->required();
    c->add_option("-o,--out", *out, "Output file (default <id>.h5)");
    c->add_flag("--force", *force, "Overwrite the output file if it exists");
    add_connection_options(*c, *o);
    call_daemon_on_run(*c, o, [o, id, out, force](HttpClient& h) { return fetch(h, *id, *out, *force, *o); });
  }
  {
    auto o = std::make_shared<ConnectionOptions>();
    auto id = std::make_shared<std::string>();
    auto format = std::make_shared<std::string>("csv");
    auto* c = command("series", "Print a job's time series (runout, height, energy, ...) as CSV or JSON");
    c->add_option("id", *id, "Job id")->required();
    c->add_option("--format", *format, "csv or json")
        ->check(CLI::IsMember({"csv", "json"}))
        ->capture_default_str();
    add_connection_options(*c, *o);
    call_daemon_on_run(*c, o, [o, id, format](HttpClient& h) { return series(h, *id, *format, *o); });
  }
  {
    auto o = std::make_shared<ConnectionOptions>();
    auto a = std::make_shared<SweepArgs>();
    auto* c = command("sweep", "Submit an aspect-ratio sweep of a preset; prints the sweep id");
    c->add_option("--preset", a->preset, "Base preset: D1, D2, S1, S2, S1-loose, S1-dense or D1-loose")
        ->required();
    c->add_option("--resolution", a->resolution, "paper, coarse or tiny")->capture_default_str();
    c->add_option("--aspect-ratios", a->ratios, "Aspect ratios h0/l0, e.g. 0.5,1,1.46,2,3")
        ->delimiter(',')
        ->required();
    c->add_option("--keep", a->keep, "volume (l0 h0 fixed, the default) or l0 (h0 = a l0)");
    c->add_option("--seeds", a->seeds, "Packings per ratio, 1..20 (seeds numerics.seed, +1, ...)");
    c->add_option("--set", a->sets, "Override one parameter of every job: path=value (repeatable)");
    c->add_flag("--dry-run", a->dry_run, "Validate and list the jobs without queueing them");
    c->add_flag("--watch", a->watch, "Follow the sweep until every job finished; exit status as for wait");
    add_connection_options(*c, *o);
    call_daemon_on_run(*c, o, [o, a](HttpClient& h) { return sweep(h, *a, *o); });
  }
}

int exit_code_for_http(unsigned status, bool has_field_errors) {
  switch (status) {
    case 400:
      return has_field_errors ? exit_invalid_spec : exit_usage;
    case 401:
    case 403:
      return exit_unauthorized;
    case 404:
      return exit_not_found;
    case 422:
      return exit_invalid_spec;
    case 409:
    case 413:
    case 415:
    case 429:
      return exit_failure;
    default:
      return exit_unreachable;
  }
}

int exit_code_for_job(const std::string& status) {
  if (status == "succeeded") return exit_ok;
  if (status == "cancelled") return exit_cancelled;
  if (status == "failed") return exit_job_failed;
  return -1;
}

bool is_terminal(const std::string& status) {
  return exit_code_for_job(status) >= 0;
}

std::vector<std::string> error_lines(unsigned status, const std::string& body) {
  std::vector<std::string> lines;
  const json j = parse_or_null(body);
  if (!j.is_object() || !j.contains("error")) {
    std::string text = body.substr(0, 200);
    while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
    lines.push_back("error: grainflowd answered HTTP " + std::to_string(status) +
                    (text.empty() ? "" : ": " + text));
    return lines;
  }
  const json errors = j.value("errors", json::array());
  if (errors.is_array() && !errors.empty()) {
    for (const auto& e : errors)
      lines.push_back("error: " + (e.is_object() ? e.value("message", e.dump()) : e.dump()));
  } else {
    lines.push_back("error: " + (j["error"].is_string() ? j["error"].get<std::string>() : j["error"].dump()));
  }
  for (const auto& w : j.value("warnings", json::array()))
    lines.push_back("warning: " + (w.is_object() ? w.value("message", w.dump()) : w.dump()));
  return lines;
}

std::string packing_text(const json& packing) {
  if (!packing.is_object()) return "";
  std::ostringstream os;
  os << str(packing, "stage") << ", " << packing.value("grains", 0) << " grains, KE " << std::scientific
     << std::setprecision(1) << packing.value("kinetic_ratio", 0.0) << " / "
     << packing.value("kinetic_tolerance", 0.0);
  const auto fast = packing.find("fast_grains"), allowed = packing.find("fast_grains_allowed");
  if (fast != packing.end() && fast->is_number_integer() && allowed != packing.end() &&
      allowed->is_number_integer())  // the restore: the grains still above the speed threshold
    os << ", fast grains " << fast->get<std::uint64_t>() << " / " << allowed->get<std::uint64_t>();
  return os.str();
}

std::string ranks_text(const json& ranks) {
  if (!ranks.is_object()) return "";
  std::ostringstream os;
  os << ranks.value("ranks", 0) << " ranks";
  const json grid = ranks.value("rank_grid", json());
  if (grid.is_array() && grid.size() == 2 && grid[0].is_number_integer() && grid[1].is_number_integer())
    os << " (" << grid[0].get<long long>() << " x " << grid[1].get<long long>() << ")";
  if (ranks.contains("imbalance") && ranks["imbalance"].is_number())  // max / mean work at the last migration
    os << ", imbalance " << std::fixed << std::setprecision(2) << ranks["imbalance"].get<double>();
  return os.str();
}

std::string progress_text(const json& job) {
  const json p = job.is_object() && job.contains("progress") ? job["progress"] : json();
  if (!p.is_object()) return str(job, "status") == "queued" ? "waiting for a worker" : "";
  std::ostringstream os;
  os << std::fixed << std::setprecision(1) << str(p, "phase") << " " << std::setw(5)
     << 100.0 * p.value("fraction", 0.0) << "%";
  const json k = p.contains("packing") ? p["packing"] : json();
  if (k.is_object()) {  // the packing phase: its settling energy against the threshold that ends it
    os << "  " << packing_text(k) << "  ETA ";
  } else
    os << "  T " << std::setprecision(2) << p.value("T", 0.0) << "  ETA ";
  const double eta = p.value("eta_s", 0.0);
  if (eta > 0.0)
    os << std::setprecision(0) << eta << " s";
  else
    os << "-";
  os << "  " << std::scientific << std::setprecision(2) << p.value("particle_steps_per_s", 0.0)
     << " particle-steps/s";
  if (p.contains("ranks") && p["ranks"].is_object()) os << "  " << ranks_text(p["ranks"]);
  return os.str();
}

std::string progress_bar(double fraction, int width) {
  if (!(fraction >= 0.0)) fraction = 0.0;
  const int filled = static_cast<int>(std::min(fraction, 1.0) * width);
  return "[" + std::string(static_cast<std::size_t>(filled), '#') +
         std::string(static_cast<std::size_t>(width - filled), '.') + "]";
}

std::string series_csv(const json& reply) {
  const json series = reply.value("series", json::object());
  const json units = reply.value("units", json::object());
  std::vector<std::string> names;
  for (const char* first : {"t", "T"})
    if (series.contains(first)) names.emplace_back(first);
  for (const auto& [name, values] : series.items())
    if (name != "t" && name != "T") names.push_back(name);
  std::ostringstream os;
  std::size_t rows = 0;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string unit =
        units.contains(names[i]) && units[names[i]].is_string() ? units[names[i]].get<std::string>() : "";
    os << (i ? "," : "") << names[i] << (unit.empty() || unit == "1" ? "" : " [" + unit + "]");
    if (series[names[i]].is_array()) rows = std::max(rows, series[names[i]].size());
  }
  os << "\n";
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t i = 0; i < names.size(); ++i) {
      const json& column = series[names[i]];
      if (i) os << ",";
      if (column.is_array() && r < column.size() && column[r].is_number()) {
        char text[32];  // the shortest text that reads back as the same double
        const auto end = std::to_chars(text, text + sizeof text, column[r].get<double>()).ptr;
        os << std::string_view(text, static_cast<std::size_t>(end - text));
      }
    }
    os << "\n";
  }
  return os.str();
}

json set_object(const std::vector<std::string>& sets, std::vector<std::string>& bad) {
  json out = json::object();
  for (const auto& s : sets) {
    const std::size_t eq = s.find('=');
    if (eq == std::string::npos || eq == 0) {
      bad.push_back(s);
      continue;
    }
    const std::string path = s.substr(0, eq), text = s.substr(eq + 1);
    json value = text;
    std::string reason;
    if (const auto* p = api::find_parameter(path)) {
      json typed;
      if (p->parse_text(text, typed, reason)) value = typed;
    }
    out[path] = value;
  }
  return out;
}

}  // namespace grainflow::cli
