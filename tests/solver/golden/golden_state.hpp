#pragma once
// Golden regression records: the final state of a small run, stored in tests/solver/golden/data and compared
// bit for bit. The record is a list of named arrays (doubles or unsigned integers) written in a format of its
// own, independent of the engine's restart layout, so that a change of the engine's internals that keeps the
// physics keeps the references valid.
//
// File: "grainflow-golden 1\n", then per array: name, kind ('d' or 'u'), count (text line), then the raw
// little-endian values (8 bytes each). Only tests/solver/golden/regenerate.sh writes the references
// (GRAINFLOW_GOLDEN_WRITE=1); it says when that is legitimate.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "grainflow/solver/dem/engine.hpp"

namespace grainflow::test {

struct GoldenArray {
  std::string name;
  bool integer = false;
  std::vector<double> d;
  std::vector<std::uint64_t> u;
  std::size_t size() const { return integer ? u.size() : d.size(); }
};

class GoldenRecord {
 public:
  void add(const std::string& name, std::vector<double> v) {
    arrays_.push_back(GoldenArray{name, false, std::move(v), {}});
  }
  void add_u(const std::string& name, std::vector<std::uint64_t> v) {
    arrays_.push_back(GoldenArray{name, true, {}, std::move(v)});
  }
  const std::vector<GoldenArray>& arrays() const { return arrays_; }
  const GoldenArray& at(const std::string& name) const {
    for (const auto& a : arrays_)
      if (a.name == name) return a;
    throw std::out_of_range("no golden array " + name);
  }

  void write(const std::string& path) const {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << "grainflow-golden 1\n";
    for (const auto& a : arrays_) {
      out << a.name << ' ' << (a.integer ? 'u' : 'd') << ' ' << a.size() << '\n';
      if (a.integer)
        out.write(reinterpret_cast<const char*>(a.u.data()), static_cast<std::streamsize>(8 * a.u.size()));
      else
        out.write(reinterpret_cast<const char*>(a.d.data()), static_cast<std::streamsize>(8 * a.d.size()));
      out << '\n';
    }
    if (!out) throw std::runtime_error("cannot write " + path);
  }

  static bool read(const std::string& path, GoldenRecord& rec, std::string& error) {
    std::ifstream in(path, std::ios::binary);
    std::string magic;
    if (!in || !std::getline(in, magic) || magic != "grainflow-golden 1") {
      error = "missing or foreign reference file " + path;
      return false;
    }
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream h(line);
      GoldenArray a;
      char kind = 0;
      std::size_t n = 0;
      if (!(h >> a.name >> kind >> n) || (kind != 'u' && kind != 'd') || n > (std::size_t{1} << 28)) {
        error = "damaged header line '" + line + "' in " + path;
        return false;
      }
      a.integer = kind == 'u';
      if (a.integer) {
        a.u.resize(n);
        in.read(reinterpret_cast<char*>(a.u.data()), static_cast<std::streamsize>(8 * n));
      } else {
        a.d.resize(n);
        in.read(reinterpret_cast<char*>(a.d.data()), static_cast<std::streamsize>(8 * n));
      }
      if (!in || in.get() != '\n') {
        error = "truncated array " + a.name + " in " + path;
        return false;
      }
      rec.arrays_.push_back(std::move(a));
    }
    return true;
  }

 private:
  std::vector<GoldenArray> arrays_;
};

inline std::string golden_path(const std::string& name) {
  return std::string(GRAINFLOW_SOURCE_DIR) + "/tests/solver/golden/data/" + name + ".golden";
}

inline bool golden_write_mode() {
  const char* w = std::getenv("GRAINFLOW_GOLDEN_WRITE");
  return w != nullptr && std::string(w) == "1";
}

// Bitwise comparison of `actual` with the stored reference `name`: every array present with the same length
// and the same bits. A difference is reported per array: how many entries differ, the first one (both
// values to 17 digits) and the largest absolute difference, so that a failure says how far the run went off.
inline void expect_matches_golden(const GoldenRecord& actual, const std::string& name) {
  const std::string path = golden_path(name);
  if (golden_write_mode()) {
    actual.write(path);
    std::printf("golden reference written: %s\n", path.c_str());
    return;
  }
  GoldenRecord ref;
  std::string error;
  ASSERT_TRUE(GoldenRecord::read(path, ref, error)) << error;
  std::map<std::string, const GoldenArray*> want;
  for (const auto& a : ref.arrays()) want[a.name] = &a;
  EXPECT_EQ(actual.arrays().size(), ref.arrays().size()) << "the record's arrays differ from the reference's";
  std::size_t compared = 0;
  for (const auto& a : actual.arrays()) {
    const auto it = want.find(a.name);
    if (it == want.end()) {
      ADD_FAILURE() << "array " << a.name << " is not in the reference " << path;
      continue;
    }
    const GoldenArray& r = *it->second;
    if (a.integer != r.integer || a.size() != r.size()) {
      ADD_FAILURE() << a.name << ": " << a.size() << " entries, the reference has " << r.size();
      continue;
    }
    std::size_t differ = 0, first = 0;
    double max_abs = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const bool same = a.integer ? a.u[i] == r.u[i] : std::memcmp(&a.d[i], &r.d[i], sizeof(double)) == 0;
      if (same) continue;
      if (differ++ == 0) first = i;
      if (!a.integer) max_abs = std::max(max_abs, std::fabs(a.d[i] - r.d[i]));
    }
    compared += a.size();
    if (differ == 0) continue;
    std::ostringstream s;
    s.precision(17);
    s << a.name << ": " << differ << " of " << a.size() << " entries differ; first at " << first << ": ";
    if (a.integer)
      s << a.u[first] << " (reference " << r.u[first] << ")";
    else
      s << a.d[first] << " (reference " << r.d[first] << "), largest |difference| " << max_abs;
    ADD_FAILURE() << s.str();
  }
  std::printf("golden %s: %zu values compared bitwise against %s\n", name.c_str(), compared, path.c_str());
}

// The DEM engine's state in an order of its own (by grain id, histories by id pair), whatever the slot order:
// positions, velocities, spins, the last evaluation's forces and torques, every non-empty pair history (seen
// from the lower id: the law is antisymmetric, so the spring seen from the partner is the negative) and every
// non-empty wall history, the time and the step and rebuild counts.
inline void add_engine_state(GoldenRecord& rec, const dem::Engine& e, const std::string& prefix = "") {
  const dem::ParticleStore& p = e.particles();
  const std::size_t n = p.size();
  std::vector<std::size_t> by_id(n);
  for (std::size_t i = 0; i < n; ++i) by_id[i] = i;
  std::sort(by_id.begin(), by_id.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
  std::vector<std::uint64_t> ids;
  for (std::size_t s : by_id) ids.push_back(p.id[s]);
  rec.add_u(prefix + "id", ids);
  const std::pair<const char*, const std::vector<double>*> fields[] = {
      {"x", &p.x},   {"y", &p.y},   {"z", &p.z},   {"vx", &p.vx}, {"vy", &p.vy},
      {"vz", &p.vz}, {"wx", &p.wx}, {"wy", &p.wy}, {"wz", &p.wz}, {"fx", &p.fx},
      {"fy", &p.fy}, {"fz", &p.fz}, {"tx", &p.tx}, {"ty", &p.ty}, {"tz", &p.tz}};
  for (const auto& [name, v] : fields) {
    std::vector<double> out;
    for (std::size_t s : by_id) out.push_back((*v)[s]);
    rec.add(prefix + name, std::move(out));
  }
  // Pair histories: (lower id, higher id) -> shear, roll seen from the lower id.
  std::vector<std::tuple<std::uint32_t, std::uint32_t, dem::ContactHistory>> pairs;
  const dem::NeighborList& nl = e.neighbors();
  for (std::size_t i = 0; i < nl.rows(); ++i)
    for (std::uint32_t k = nl.begin(i); k < nl.end(i); ++k) {
      dem::ContactHistory h = nl.history(k);
      if (h.empty()) continue;
      std::uint32_t a = p.id[i], b = p.id[nl.neighbor(k)];
      if (a > b) {
        std::swap(a, b);
        for (int c = 0; c < 3; ++c) {
          h.shear[c] = -h.shear[c];
          h.roll[c] = -h.roll[c];
        }
      }
      pairs.emplace_back(a, b, h);
    }
  std::sort(pairs.begin(), pairs.end(), [](const auto& l, const auto& r) {
    return std::tie(std::get<0>(l), std::get<1>(l)) < std::tie(std::get<0>(r), std::get<1>(r));
  });
  std::vector<std::uint64_t> pair_ids;
  std::vector<double> pair_hist;
  for (const auto& [a, b, h] : pairs) {
    pair_ids.push_back((std::uint64_t{a} << 32) | b);
    pair_hist.insert(pair_hist.end(), {h.shear[0], h.shear[1], h.shear[2], h.roll[0], h.roll[1], h.roll[2]});
  }
  rec.add_u(prefix + "pair_ids", pair_ids);
  rec.add(prefix + "pair_history", pair_hist);
  std::vector<std::uint64_t> wall_ids;
  std::vector<double> wall_hist;
  for (std::size_t s : by_id)
    for (std::size_t w = 0; w < e.wall_slots(); ++w) {
      const dem::ContactHistory h = e.wall_history(p.id[s], w);
      if (h.empty()) continue;
      wall_ids.push_back((std::uint64_t{p.id[s]} << 8) | w);
      wall_hist.insert(wall_hist.end(),
                       {h.shear[0], h.shear[1], h.shear[2], h.roll[0], h.roll[1], h.roll[2]});
    }
  rec.add_u(prefix + "wall_ids", wall_ids);
  rec.add(prefix + "wall_history", wall_hist);
  rec.add(prefix + "time", {e.time()});
  rec.add_u(prefix + "counts", {e.stats().steps, e.stats().rebuilds, e.stats().reorders});
  rec.add(prefix + "max_overlap_ratio", {e.stats().max_overlap_ratio});
}

}  // namespace grainflow::test
