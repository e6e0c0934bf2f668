#include "checkpoint.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>

#include "grainflow/solver/build_info.hpp"

namespace grainflow::run {
namespace {

using dem::BinaryReader;
using dem::BinaryWriter;
using dem::StateFormatError;

constexpr char kMagic[8] = {'G', 'F', 'C', 'K', 'P', 'T', '0', '1'};
constexpr char kSnapshotMagic[8] = {'G', 'F', 'S', 'N', 'A', 'P', '0', '1'};
constexpr std::uint32_t kByteOrderMark = 0x01020304u;

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw StateFormatError("cannot open " + path.string());
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Header + payload + trailing checksum, for the snapshot records.
std::string seal(const char (&magic)[8], const std::string& payload) {
  BinaryWriter w;
  w.put_bytes(std::string_view(magic, 8));
  w.put(kCheckpointVersion);
  w.put(kByteOrderMark);
  w.put_string(payload);
  w.put(dem::fnv1a64(payload));
  return std::move(w.bytes());
}

std::string_view unseal(const char (&magic)[8], std::string_view bytes, const std::string& what,
                        const char* kind) {
  if (bytes.size() < 8 || bytes.substr(0, 8) != std::string_view(magic, 8))
    throw StateFormatError(what + " is not a grainflow " + kind + " (bad magic)");
  BinaryReader r(bytes, what);
  r.get_bytes(8, "magic");
  const auto version = r.get<std::uint32_t>("version");
  if (r.get<std::uint32_t>("byte-order mark") != kByteOrderMark)
    throw StateFormatError(what + " was written on a machine of the other byte order");
  if (version != kCheckpointVersion)
    throw StateFormatError(what + " has format version " + std::to_string(version) + "; this build reads " +
                           std::to_string(kCheckpointVersion));
  const auto size = r.get<std::uint64_t>("payload size");
  const std::string_view payload = r.get_bytes(size, "payload");
  if (r.get<std::uint64_t>("checksum") != dem::fnv1a64(payload))
    throw StateFormatError(what + " is corrupt: the checksum does not match");
  return payload;
}

bool parse_sequence(const std::string& name, const char* prefix, const char* suffix, std::uint64_t& out) {
  const std::size_t p = std::strlen(prefix), s = std::strlen(suffix);
  if (name.size() <= p + s || name.compare(0, p, prefix) != 0 ||
      name.compare(name.size() - s, s, suffix) != 0)
    return false;
  const std::string digits = name.substr(p, name.size() - p - s);
  if (digits.size() > 18 ||
      !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return false;
  out = std::stoull(digits);
  return true;
}

std::string numbered(const char* prefix, std::uint64_t k, const char* suffix) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%08llu", static_cast<unsigned long long>(k));
  return std::string(prefix) + buffer + suffix;
}

}  // namespace

CheckpointIdentity checkpoint_identity(const std::string& spec_hash, std::int64_t threads) {
  const auto info = solver::build_info();
  return {spec_hash, info.version + " " + info.compiler + " " + info.build_type + " " + info.flags, threads};
}

const std::string* Checkpoint::section(std::string_view name) const {
  for (const auto& [n, bytes] : sections)
    if (n == name) return &bytes;
  return nullptr;
}

void Checkpoint::set_section(const std::string& name, std::string bytes) {
  for (auto& [n, b] : sections)
    if (n == name) {
      b = std::move(bytes);
      return;
    }
  sections.emplace_back(name, std::move(bytes));
}

std::string encode_checkpoint(const Checkpoint& c) {
  BinaryWriter w;
  w.put_bytes(std::string_view(kMagic, sizeof kMagic));
  w.put(kCheckpointVersion);
  w.put(kByteOrderMark);
  w.put(c.sequence);
  w.put_string(c.identity.spec_hash);
  w.put_string(c.identity.build);
  w.put(c.identity.threads);
  w.put(c.t);
  w.put(c.T);
  w.put<std::uint32_t>(static_cast<std::uint32_t>(c.sections.size()));
  for (const auto& [name, bytes] : c.sections) {
    w.put_string(name);
    w.put<std::uint64_t>(bytes.size());
    w.put(dem::fnv1a64(bytes));
    w.put_bytes(bytes);
  }
  w.put(dem::fnv1a64(w.bytes()));
  return std::move(w.bytes());
}

Checkpoint decode_checkpoint(std::string_view bytes, const std::string& what) {
  if (bytes.size() < sizeof kMagic ||
      bytes.substr(0, sizeof kMagic) != std::string_view(kMagic, sizeof kMagic))
    throw StateFormatError(what + " is not a grainflow checkpoint (bad magic; expected \"GFCKPT01\")");
  BinaryReader r(bytes, what);
  r.get_bytes(sizeof kMagic, "magic");
  const auto version = r.get<std::uint32_t>("version");
  if (r.get<std::uint32_t>("byte-order mark") != kByteOrderMark)
    throw StateFormatError(what + " was written on a machine of the other byte order");
  if (version != kCheckpointVersion)
    throw StateFormatError(what + " has checkpoint format version " + std::to_string(version) +
                           "; this build reads version " + std::to_string(kCheckpointVersion));
  Checkpoint c;
  c.sequence = r.get<std::uint64_t>("sequence");
  c.identity.spec_hash = r.get_string("spec hash");
  c.identity.build = r.get_string("build");
  c.identity.threads = r.get<std::int64_t>("threads");
  c.t = r.get<double>("t");
  c.T = r.get<double>("T");
  const auto count = r.get<std::uint32_t>("section count");
  if (count > 64) throw StateFormatError(what + ": implausible section count " + std::to_string(count));
  for (std::uint32_t i = 0; i < count; ++i) {
    std::string name = r.get_string("section name");
    const auto size = r.get<std::uint64_t>("section size");
    const auto sum = r.get<std::uint64_t>("section checksum");
    const std::string_view body = r.get_bytes(size, "section body");
    if (dem::fnv1a64(body) != sum)
      throw StateFormatError(what + " is corrupt: the checksum of section \"" + name + "\" does not match");
    c.sections.emplace_back(std::move(name), std::string(body));
  }
  const std::size_t covered = r.position();
  const auto total = r.get<std::uint64_t>("file checksum");
  if (total != dem::fnv1a64(bytes.substr(0, covered)))
    throw StateFormatError(what + " is corrupt: the file checksum does not match");
  if (r.remaining() != 0)
    throw StateFormatError(what + " has " + std::to_string(r.remaining()) + " unexpected trailing bytes");
  return c;
}

std::string encode_run_state(const RunState& s) {
  BinaryWriter w;
  w.put(s.next_series);
  w.put(s.next_snapshot);
  w.put(s.snapshot_index);
  w.put(s.rest_since);
  w.put<std::uint8_t>(s.rest_armed);
  w.put<std::uint8_t>(s.stopped_at_rest);
  w.put<std::uint8_t>(s.events_done);
  w.put(s.last);
  w.put(s.phi0_achieved);
  w.put(s.phi0_spread);
  w.put(s.phi0_min);
  w.put(s.phi0_max);
  w.put(s.fill_friction);
  w.put(s.fill_rolling_friction);
  w.put<std::uint8_t>(s.packing_from_cache);
  w.put(s.packing_wall_s);
  w.put(s.wall_s);
  w.put<std::uint64_t>(s.warnings.size());
  for (const auto& m : s.warnings) w.put_string(m);
  w.put<std::uint64_t>(s.series_names.size());
  for (const auto& m : s.series_names) w.put_string(m);
  w.put_vector(s.series_rows);
  w.put<std::uint8_t>(s.profile_bins_written);
  w.put_vector(s.profile_x);
  w.put_vector(s.profile_T);
  w.put_vector(s.profile_h);
  w.put_vector(s.profile_eta);  // after the dry fields: a dry run's section ends with an empty vector
  w.put(s.steps);
  return std::move(w.bytes());
}

RunState decode_run_state(std::string_view bytes, const std::string& what) {
  BinaryReader r(bytes, what);
  RunState s;
  s.next_series = r.get<double>("next_series");
  s.next_snapshot = r.get<double>("next_snapshot");
  s.snapshot_index = r.get<std::uint64_t>("snapshot_index");
  s.rest_since = r.get<double>("rest_since");
  s.rest_armed = r.get<std::uint8_t>("rest_armed") != 0;
  s.stopped_at_rest = r.get<std::uint8_t>("stopped_at_rest") != 0;
  s.events_done = r.get<std::uint8_t>("events_done") != 0;
  s.last = r.get<collapse::CollapseMeasures>("last measures");
  s.phi0_achieved = r.get<double>("phi0_achieved");
  s.phi0_spread = r.get<double>("phi0_spread");
  s.phi0_min = r.get<double>("phi0_min");
  s.phi0_max = r.get<double>("phi0_max");
  s.fill_friction = r.get<double>("fill_friction");
  s.fill_rolling_friction = r.get<double>("fill_rolling_friction");
  s.packing_from_cache = r.get<std::uint8_t>("packing_from_cache") != 0;
  s.packing_wall_s = r.get<double>("packing_wall_s");
  s.wall_s = r.get<double>("wall_s");
  const auto nw = r.get<std::uint64_t>("warning count");
  if (nw > r.remaining() / 8) throw StateFormatError(what + " is truncated in its warnings");
  for (std::uint64_t i = 0; i < nw; ++i) s.warnings.push_back(r.get_string("warning"));
  const auto ns = r.get<std::uint64_t>("series count");
  if (ns == 0 || ns > 256) throw StateFormatError(what + ": implausible series count " + std::to_string(ns));
  for (std::uint64_t i = 0; i < ns; ++i) s.series_names.push_back(r.get_string("series name"));
  s.series_rows = r.get_vector<double>("series rows");
  if (s.series_rows.size() % ns != 0)
    throw StateFormatError(what + ": the series rows are not a whole number of rows");
  s.profile_bins_written = r.get<std::uint8_t>("profile_bins_written") != 0;
  s.profile_x = r.get_vector<double>("profile bins");
  s.profile_T = r.get_vector<double>("profile times");
  s.profile_h = r.get_vector<double>("profile heights", s.profile_T.size() * s.profile_x.size());
  s.profile_eta = r.get_vector<double>("profile water surface");
  if (!s.profile_eta.empty() && s.profile_eta.size() != s.profile_h.size())
    throw StateFormatError(what + ": profile water surface has " + std::to_string(s.profile_eta.size()) +
                           " entries, the heights " + std::to_string(s.profile_h.size()));
  if (r.remaining() != 0) s.steps = r.get<std::uint64_t>("steps");  // absent in a collapse's older section
  if (r.remaining() != 0)
    throw StateFormatError(what + ": " + std::to_string(r.remaining()) + " unread bytes in the run section");
  return s;
}

void write_file_atomically(const std::filesystem::path& path, std::string_view bytes) {
  static std::atomic<unsigned> counter{0};
  const auto tmp = path.parent_path() / (path.filename().string() + ".tmp-" + std::to_string(::getpid()) +
                                         "-" + std::to_string(counter++));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot create " + tmp.string() + ": " + std::strerror(errno));
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string reason = std::strerror(errno);
      ::close(fd);
      ::unlink(tmp.c_str());
      throw std::runtime_error("cannot write " + tmp.string() + ": " + reason);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot flush " + tmp.string() + ": " + std::strerror(errno));
  }
  std::filesystem::rename(tmp, path);
  // The rename itself is durable once the directory is synced.
  const int dfd = ::open(path.parent_path().c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

double default_checkpoint_interval_s() {
  const char* env = std::getenv("GRAINFLOW_CHECKPOINT_INTERVAL_S");
  if (!env || !*env) return 60.0;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(env, &end);
  if (errno != 0 || end == env || *end != '\0' || !std::isfinite(v) || v < 0.0 || v > 1e6)
    throw std::invalid_argument(std::string("GRAINFLOW_CHECKPOINT_INTERVAL_S: \"") + env +
                                "\" is not a number of seconds in [0, 1e6]");
  return v;
}

CheckpointStore::CheckpointStore(std::filesystem::path dir, std::size_t keep)
    : dir_(std::move(dir)), keep_(std::max<std::size_t>(keep, 1)) {
  std::filesystem::create_directories(dir_);
  const auto existing = checkpoints();
  if (!existing.empty()) next_sequence_ = existing.back().first + 1;
}

std::vector<std::pair<std::uint64_t, std::filesystem::path>> CheckpointStore::checkpoints() const {
  std::vector<std::pair<std::uint64_t, std::filesystem::path>> out;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir_, ec)) {
    std::uint64_t k = 0;
    if (entry.is_regular_file() && parse_sequence(entry.path().filename().string(), "ckpt-", ".gfck", k))
      out.emplace_back(k, entry.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::filesystem::path CheckpointStore::write(Checkpoint c) {
  c.sequence = next_sequence_++;
  const auto path = dir_ / numbered("ckpt-", c.sequence, ".gfck");
  write_file_atomically(path, encode_checkpoint(c));
  ++written_;
  auto all = checkpoints();
  std::error_code ignored;
  while (all.size() > keep_) {
    std::filesystem::remove(all.front().second, ignored);
    all.erase(all.begin());
  }
  return path;
}

std::optional<Checkpoint> CheckpointStore::load_newest(const CheckpointIdentity& expected,
                                                       std::vector<std::string>& notes) {
  auto all = checkpoints();
  for (auto it = all.rbegin(); it != all.rend(); ++it) {
    const std::string what = "checkpoint " + it->second.string();
    Checkpoint c;
    try {
      c = decode_checkpoint(read_file(it->second), what);
    } catch (const StateFormatError& e) {
      notes.push_back(std::string("skipped a damaged checkpoint: ") + e.what());
      continue;
    }
    std::vector<std::string> diff;
    if (c.identity.spec_hash != expected.spec_hash)
      diff.push_back("spec hash " + c.identity.spec_hash + " (this run: " + expected.spec_hash + ")");
    if (c.identity.build != expected.build)
      diff.push_back("build \"" + c.identity.build + "\" (this build: \"" + expected.build + "\")");
    if (c.identity.threads != expected.threads)
      diff.push_back("threads " + std::to_string(c.identity.threads) +
                     " (this run: " + std::to_string(expected.threads) + ")");
    if (!diff.empty()) {
      std::string all_diff;
      for (const auto& d : diff) all_diff += "\n  - " + d;
      throw CheckpointMismatch(what +
                               " belongs to another run and cannot reproduce this one bitwise:" + all_diff +
                               "\nresume with the same spec, build and --threads, or use another "
                               "checkpoint directory");
    }
    return c;
  }
  return std::nullopt;
}

void CheckpointStore::write_snapshot(std::uint64_t k, const SnapshotRecord& s) {
  BinaryWriter w;
  w.put(s.t);
  w.put(s.T);
  const auto& p = s.particles;
  w.put<std::uint64_t>(p.size());
  w.put_vector(p.id);
  for (const auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.radius}) w.put_vector(*v);
  w.put_vector(p.color);
  w.put<std::uint64_t>(s.fields.size());
  for (const auto& f : s.fields) {
    w.put_string(f.name);
    w.put_string(f.units);
    w.put_vector(f.dims);
    w.put_vector(f.values);
  }
  write_file_atomically(dir_ / numbered("snapshot-", k, ".gfsn"), seal(kSnapshotMagic, w.bytes()));
}

SnapshotRecord CheckpointStore::read_snapshot(std::uint64_t k) const {
  const auto path = dir_ / numbered("snapshot-", k, ".gfsn");
  const std::string what = "snapshot record " + path.string();
  const std::string bytes = read_file(path);
  BinaryReader r(unseal(kSnapshotMagic, bytes, what, "snapshot record"), what);
  SnapshotRecord s;
  s.t = r.get<double>("t");
  s.T = r.get<double>("T");
  const auto n = r.get<std::uint64_t>("particle count");
  auto& p = s.particles;
  p.id = r.get_vector<std::uint32_t>("ids", n);
  for (auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.radius}) *v = r.get_vector<double>("values", n);
  p.color = r.get_vector<std::int32_t>("strips", n);
  const auto nf = r.get<std::uint64_t>("field count");
  if (nf > 16) throw StateFormatError(what + ": implausible field count " + std::to_string(nf));
  for (std::uint64_t i = 0; i < nf; ++i) {
    SnapshotRecord::Field f;
    f.name = r.get_string("field name");
    f.units = r.get_string("field units");
    f.dims = r.get_vector<std::uint64_t>("field dimensions");
    std::uint64_t size = 1;
    for (const auto d : f.dims) size *= d;
    f.values = r.get_vector<double>("field values", size);
    s.fields.push_back(std::move(f));
  }
  if (r.remaining() != 0)
    throw StateFormatError(what + ": " + std::to_string(r.remaining()) + " unread bytes");
  return s;
}

void CheckpointStore::remove_all() {
  std::error_code ec;
  std::vector<std::filesystem::path> mine;
  for (const auto& entry : std::filesystem::directory_iterator(dir_, ec)) {
    const std::string name = entry.path().filename().string();
    std::uint64_t k = 0;
    // Ours: checkpoints, snapshot side files, and the temporary files of a writer that was killed (kill -9)
    // before its rename (`<name>.tmp-<pid>-...`).
    const bool temporary = (name.rfind("ckpt-", 0) == 0 || name.rfind("snapshot-", 0) == 0) &&
                           name.find(".tmp-") != std::string::npos;
    if (temporary || parse_sequence(name, "ckpt-", ".gfck", k) ||
        parse_sequence(name, "snapshot-", ".gfsn", k))
      mine.push_back(entry.path());
  }
  for (const auto& p : mine) std::filesystem::remove(p, ec);
  std::filesystem::remove(dir_, ec);  // only succeeds when empty
}

double checkpoint_wait_s(double interval_s, double cost_s) {
  constexpr double max_share = 0.05;  // checkpoints' share of the wall time, at most
  if (interval_s <= 0.0) return interval_s;
  return std::max(interval_s, cost_s * (1.0 - max_share) / max_share);
}

}  // namespace grainflow::run
