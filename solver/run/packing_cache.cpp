#include "packing_cache.hpp"

#include <unistd.h>

#include <atomic>
#include <fstream>
#include <iterator>

#include <nlohmann/json.hpp>

#include "grainflow/api/sha256.hpp"
#include "grainflow/api/spec_io.hpp"

namespace grainflow::run {

namespace {
std::string unique_suffix() {
  static std::atomic<int> counter{0};
  return ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
}
}  // namespace

std::string packing_key(const api::JobSpec& s, int ranks) {
  const nlohmann::json full = api::to_json(s);
  nlohmann::json key;
  // Bump when the packer changes what it produces (2: fill friction by size spread; 3: the fill friction
  // calibrated against the target column.phi0, and phi's spread in the metadata; 4: the restore ends with
  // a share of 1e-5 of the grains still above the speed threshold, which changes columns of 100 000 grains
  // or more; 5: the restore of a column of 100 000 grains or more that has not settled after 4000 steps ends
  // in a quench).
  key["format"] = 5;
  key["grains"] = full["grains"];
  key["column"] = full["column"];
  key["tank"] = {{"width", s.tank.width}, {"sides", s.tank.sides}};
  key["gate"] = {{"thickness", s.gate.thickness}};
  key["numerics"] = {{"dem_dt", full["numerics"]["dem_dt"]},
                     {"dem_dt_rayleigh_fraction", s.numerics.dem_dt_rayleigh_fraction},
                     {"neighbor_skin", s.numerics.neighbor_skin},
                     {"seed", s.numerics.seed}};
  if (ranks > 1) key["packed_on_ranks"] = ranks;
  return api::sha256_hex(key.dump());
}

std::optional<CachedPacking> load_cached_packing(const std::filesystem::path& dir, const std::string& key) {
  const auto data = dir / (key + ".packing");
  const auto meta = dir / (key + ".json");
  if (!std::filesystem::exists(data) || !std::filesystem::exists(meta)) return std::nullopt;
  try {
    std::ifstream in(meta);
    const auto m = nlohmann::json::parse(in);
    CachedPacking c;
    c.phi = m.at("phi").get<double>();
    c.phi_spread = m.at("phi_spread").get<double>();
    c.phi_min = m.at("phi_min").get<double>();
    c.phi_max = m.at("phi_max").get<double>();
    c.particles = dem::load_packing(data.string());
    if (static_cast<std::int64_t>(c.particles.size()) != m.at("grains").get<std::int64_t>())
      return std::nullopt;
    return c;
  } catch (const std::exception&) {
    return std::nullopt;  // unreadable or stale: pack again
  }
}

void store_cached_packing(const std::filesystem::path& dir, const std::string& key,
                          const dem::PackingResult& result, double density) {
  std::filesystem::create_directories(dir);
  const std::string unique = unique_suffix();
  const auto data = dir / (key + ".packing"), meta = dir / (key + ".json");
  const auto data_tmp = dir / (key + ".packing" + unique), meta_tmp = dir / (key + ".json" + unique);
  dem::save_packing(data_tmp.string(), result.particles, density);
  {
    std::ofstream out(meta_tmp);
    out << nlohmann::json{{"phi", result.phi},
                          {"phi_spread", result.phi_spread},
                          {"phi_min", result.phi_min},
                          {"phi_max", result.phi_max},
                          {"grains", result.particles.size()},
                          {"surface_height", result.surface_height},
                          {"settled", result.settled},
                          {"max_speed", result.max_speed},
                          {"fast_grains", result.fast_grains}}
               .dump();
  }
  // Data first, metadata second: a reader that finds the metadata finds the data it describes.
  std::filesystem::rename(data_tmp, data);
  std::filesystem::rename(meta_tmp, meta);
}

std::filesystem::path packing_checkpoint_path(const std::filesystem::path& dir, const std::string& key) {
  return dir / (key + ".packing-checkpoint");
}

void store_packing_checkpoint(const std::filesystem::path& dir, const std::string& key,
                              const dem::PackingCheckpoint& checkpoint) {
  std::filesystem::create_directories(dir);
  const auto path = packing_checkpoint_path(dir, key);
  const auto tmp = std::filesystem::path(path.string() + unique_suffix());
  {
    std::ofstream out(tmp, std::ios::binary);
    try {
      dem::write_packing_checkpoint(out, checkpoint);
      out.flush();
    } catch (const std::exception&) {
      out.setstate(std::ios::failbit);
    }
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw std::runtime_error("cannot write the packing checkpoint " + tmp.string());
    }
  }
  std::filesystem::rename(tmp, path);
}

std::optional<dem::PackingCheckpoint> load_packing_checkpoint(const std::filesystem::path& dir,
                                                              const std::string& key, std::string& why) {
  why.clear();
  const auto path = packing_checkpoint_path(dir, key);
  if (!std::filesystem::exists(path)) return std::nullopt;
  std::ifstream in(path, std::ios::binary);
  const std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (!in.good() && !in.eof()) {
    why = "cannot read " + path.string();
    return std::nullopt;
  }
  try {
    return dem::decode_packing_checkpoint(bytes, path.string());
  } catch (const dem::StateFormatError& e) {
    why = e.what();
    return std::nullopt;
  }
}

}  // namespace grainflow::run
