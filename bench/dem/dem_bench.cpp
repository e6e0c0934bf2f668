// grainflow-bench dem: DEM throughput (particle-steps/s) and peak memory per particle.
//   --case reference : the D1 column (l0 = 0.0975 m, h0 = 0.049 m, d = 0.8 mm glass, slab 4 mm, ~43k
//   grains),
//                      settled packing (cached next to the binary), gate removed, timing the collapse phase.
//   --case scaling   : the reference packing tiled in y (wider slabs) / cut in x: ~10k, ~100k, ~1M grains.
//   --threads T      : one row with T threads (default: rows for 1 and all threads)
//   --steps N        : timed steps per row (default 2000 reference, scaled down for the big scaling rows)
//   --rows A,B       : only these scaling rows (10k, 100k, 1M; default all), e.g. --rows 10k,1M
//   --interleave R   : with --case scaling, instead of the rows: R rounds that each time a 10k segment of N
//                      steps (default 120) and then a 1M segment of N/10 steps (about the same wall time),
//                      both from the same saved state (after the warm-up); prints each round's two rates
//                      and their ratio, then the medians, on --threads T (default 1). Neighbouring
//                      segments share the machine's mood, so the ratio is steadier than that of two rows
//                      minutes apart.
//   --export-liggghts FILE : also write the reference packing as a LIGGGHTS/LAMMPS data file (granular style)
//   --checksum       : after each row, print to stderr an FNV-1a-64 hash of the final state's bits (ids,
//                      positions, velocities, angular velocities in slot order): a bitwise fingerprint
//   --rolling-friction MU_R : grain-grain and grain-wall epsd2 rolling friction (default 0, as LIGGGHTS)
//   --rebuild-every N : force a list rebuild (with spatial reordering) every N timed steps, so that the peak
//                      RSS includes rebuilds (the reference collapse needs none in its first few 1000 steps:
//                      no grain moves skin/2 = 0.1 mm yet); a memory check, its throughput is not comparable
//   --memory         : after each row, print to stderr the engine's own accounting (Engine::memory_bytes)
//                      per grain, list entries and touching entries per grain, and the current / peak RSS
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <omp.h>

#include "bench_registry.hpp"
#include "grainflow/api/physical_constants.hpp"
#include "grainflow/solver/dem/engine.hpp"
#include "grainflow/solver/dem/engine_state.hpp"
#include "grainflow/solver/dem/packing.hpp"
#include "reference_case.hpp"

namespace grainflow::bench {
namespace {

using namespace grainflow::dem;

constexpr double kL0 = kReferenceL0, kH0 = kReferenceH0, kWidth = kReferenceWidth, kD = kReferenceDiameter;

PackingConfig reference_packing_config(int threads) {
  PackingConfig c;
  c.column_length = kL0;
  c.column_height = kH0;
  c.width = kWidth;
  c.diameter = kD;
  c.grain = Material{"glass", 2500.0, 5e7, 0.45};
  c.wall = c.grain;
  c.grain_grain = Interaction{0.9, 0.4, 0.0};
  c.grain_wall = Interaction{0.9, 0.4, 0.0};
  c.threads = threads;
  return c;
}

std::filesystem::path cache_dir() {
  if (const char* env = std::getenv("GRAINFLOW_BENCH_CACHE")) return env;
  std::error_code ec;
  auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::current_path() : exe.parent_path();
}

// The reference column is built from one settled section of width l0/4 (same height), copied 4 times along x
// and settled again as a whole behind the closed gate: a quarter of the cost of filling 43k grains at once
// (documented in docs/dem.md; the copies are identical, so the packing is random within a section only).
ParticleStore reference_packing(int threads) {
  const auto path = cache_dir() / "dem_reference_packing.bin";
  if (std::filesystem::exists(path)) return load_packing(path.string());
  std::cerr << "grainflow-bench dem: packing the reference column (first run; cached in " << path << ")\n";
  const auto t0 = std::chrono::steady_clock::now();
  constexpr int kSections = 4;
  PackingConfig section = reference_packing_config(threads);
  section.column_length = kL0 / kSections;
  section.verbose = true;
  const PackingResult r = pack_column(section);
  std::cerr << "  section: " << r.particles.size() << " grains, phi0 = " << r.phi
            << ", settled = " << r.settled << "\n";
  const PackingConfig full = reference_packing_config(threads);
  ParticleStore p;
  const auto n = static_cast<std::uint32_t>(r.particles.size());
  for (int c = 0; c < kSections; ++c)
    for (std::size_t i = 0; i < r.particles.size(); ++i) {
      const double x = r.particles.x[i] + c * section.column_length;
      const int strip = std::min(full.strips - 1, static_cast<int>(x / kL0 * full.strips));
      p.add(r.particles.id[i] + static_cast<std::uint32_t>(c) * n, {x, r.particles.y[i], r.particles.z[i]},
            r.particles.radius[i], 2500.0, 0, strip);
    }
  Engine eng(packing_engine_config(full), packing_materials(full, false), std::move(p));
  const double ke_scale = static_cast<double>(eng.particles().size()) * eng.particles().mass[0] *
                          physical_constants::gravity * kD;
  for (int k = 0; k < 20; ++k) {
    eng.run(1000);
    const double ke = eng.kinetic_energy() / ke_scale;
    std::cerr << "  joint settle: step " << (k + 1) * 1000 << ", KE/(N m g d) = " << ke << "\n";
    if (k >= 4 && ke < full.ke_tolerance) break;
  }
  ParticleStore out = eng.particles();
  const double h = surface_height(out, 0.0, kL0, 2.0 * kD);
  const double phi = solid_fraction(out, 3 * kD, kL0 - 3 * kD, 3 * kD, h - 3 * kD, kWidth);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cerr << "  reference: " << out.size() << " grains, phi0 = " << phi << " (interior), surface " << h
            << " m, max speed " << eng.max_speed() << " m/s, " << s << " s\n";
  save_packing(path.string(), out, 2500.0);
  // As a later run reads it (positions, radii, ids and colours; at rest, in file order): the first run then
  // times and checksums the same state as every later one. (Returning `out` itself, with the settling's
  // residual velocities and slot order, gave another checksum on the run that packed.)
  return load_packing(path.string());
}

EngineConfig collapse_config(double width, int threads) {
  return reference_collapse_config(width, threads);
}

// FNV-1a-64 over the bytes of ids, positions, velocities and angular velocities (slot order).
std::uint64_t state_checksum(const ParticleStore& p) {
  std::uint64_t h = 1469598103934665603ull;  // FNV offset basis
  auto mix = [&h](const void* data, std::size_t bytes) {
    const auto* b = static_cast<const unsigned char*>(data);
    for (std::size_t k = 0; k < bytes; ++k) {
      h ^= b[k];
      h *= 1099511628211ull;  // FNV prime
    }
  };
  mix(p.id.data(), p.id.size() * sizeof(std::uint32_t));
  for (const auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz})
    mix(v->data(), v->size() * sizeof(double));
  return h;
}

std::size_t status_kb(const char* key) {
  std::ifstream f("/proc/self/status");
  std::string line;
  const std::string k = key;
  while (std::getline(f, line))
    if (line.rfind(k, 0) == 0) return std::stoull(line.substr(k.size()));
  return 0;
}

std::size_t peak_rss_bytes() {
  return status_kb("VmHWM:") * 1024;
}

struct RowOptions {
  bool memory = false;
  std::uint64_t rebuild_every = 0;
  bool checksum = false;
  double rolling_friction = 0.0;
};

ParticleStore cut_x(const ParticleStore& base, double xmax) {
  ParticleStore p;
  for (std::size_t i = 0; i < base.size(); ++i)
    if (base.x[i] < xmax)
      p.add(base.id[i], base.position(i), base.radius[i], 2500.0, base.type[i], base.color[i]);
  return p;
}

void row(const std::string& name, ParticleStore p, double width, int threads, std::uint64_t steps,
         const RowOptions& opt) {
  const std::size_t n = p.size();
  Engine eng(collapse_config(width, threads), reference_materials(opt.rolling_friction), std::move(p));
  eng.run(10);  // warm-up (first rebuild, page faults)
  const auto t0 = std::chrono::steady_clock::now();
  if (opt.rebuild_every == 0) {
    eng.run(steps);
  } else {
    for (std::uint64_t k = 0; k < steps; ++k) {
      if (k % opt.rebuild_every == 0) eng.invalidate_neighbors();
      eng.step();
    }
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double rate = static_cast<double>(n) * static_cast<double>(steps) / s;
  std::printf("%s,%zu,%d,%llu,%.6g,%.1f\n", name.c_str(), n, threads, static_cast<unsigned long long>(steps),
              rate, static_cast<double>(peak_rss_bytes()) / static_cast<double>(n));
  std::fflush(stdout);
  if (opt.memory) {
    const NeighborList& nl = eng.neighbors();
    std::size_t touching = 0;
    for (std::uint32_t k = 0; k < nl.entries(); ++k) touching += nl.history_empty(k) ? 0 : 1;
    const double dn = static_cast<double>(n);
    std::fprintf(stderr,
                 "memory %s threads %d: %llu rebuilds, engine accounting %.1f B/grain, %.2f list "
                 "entries/grain (%.2f with a "
                 "non-empty history), partner window %u rows, RSS now %.1f B/grain, peak %.1f B/grain\n",
                 name.c_str(), threads, static_cast<unsigned long long>(eng.stats().rebuilds),
                 static_cast<double>(eng.memory_bytes()) / dn, static_cast<double>(nl.entries()) / dn,
                 static_cast<double>(touching) / dn, nl.chunk_rows(),
                 static_cast<double>(status_kb("VmRSS:")) * 1024.0 / dn,
                 static_cast<double>(peak_rss_bytes()) / dn);
  }
  if (opt.checksum)
    std::fprintf(stderr, "checksum %s threads %d steps %llu: %016llx\n", name.c_str(), threads,
                 static_cast<unsigned long long>(steps + 10),
                 static_cast<unsigned long long>(state_checksum(eng.particles())));
}

// LAMMPS/LIGGGHTS data file, atom_style granular: id type diameter density x y z.
void export_liggghts(const std::string& path, const ParticleStore& p) {
  std::ofstream f(path);
  f << "LIGGGHTS data file written by grainflow-bench dem (reference packing)\n\n"
    << p.size() << " atoms\n1 atom types\n\n"
    << "0 0.3 xlo xhi\n0 " << kWidth << " ylo yhi\n0 0.1 zlo zhi\n\nAtoms\n\n";
  f.precision(17);
  for (std::size_t i = 0; i < p.size(); ++i)
    f << p.id[i] + 1 << " 1 " << 2.0 * p.radius[i] << " 2500 " << p.x[i] << " " << p.y[i] << " " << p.z[i]
      << "\n";
  if (!f) throw std::runtime_error("cannot write " + path);
}

// The scaling cases: ~10k grains = the reference column cut at x < kCut10k; ~1M = kTiles1M copies side by
// side in y (the rows' table and --interleave).
constexpr double kCut10k = 0.023;
constexpr int kTiles1M = 23;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t h = v.size() / 2;
  return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
}

// --interleave: the cost per particle-step at ~1M grains over that at ~10k (goal: within 1.3x), from
// alternating segments restored to the same state each time (see the header).
void scaling_interleaved(const ParticleStore& base, int threads, std::uint64_t steps, int rounds) {
  Engine small(collapse_config(kWidth, threads), reference_materials(0.0), cut_x(base, kCut10k));
  Engine large(collapse_config(kTiles1M * kWidth, threads), reference_materials(0.0), tile_y(base, kTiles1M));
  small.run(10);  // warm-up, as row()
  large.run(10);
  const EngineState small0 = small.capture_state(), large0 = large.capture_state();
  const std::uint64_t large_steps = std::max<std::uint64_t>(1, steps / 10);
  auto rate = [](Engine& e, const EngineState& s0, std::uint64_t n) {
    e.restore_state(s0);
    const auto t0 = std::chrono::steady_clock::now();
    e.run(n);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return static_cast<double>(e.particles().size()) * static_cast<double>(n) / s;
  };
  std::printf("round,particles_10k,steps_10k,rate_10k,particles_1M,steps_1M,rate_1M,cost_ratio_1M_10k\n");
  std::vector<double> r10k, r1m, ratio;
  for (int r = 0; r < rounds; ++r) {
    r10k.push_back(rate(small, small0, steps));
    r1m.push_back(rate(large, large0, large_steps));
    ratio.push_back(r10k.back() / r1m.back());
    std::printf("%d,%zu,%llu,%.6g,%zu,%llu,%.6g,%.4f\n", r + 1, small.particles().size(),
                static_cast<unsigned long long>(steps), r10k.back(), large.particles().size(),
                static_cast<unsigned long long>(large_steps), r1m.back(), ratio.back());
    std::fflush(stdout);
  }
  std::printf("median,%zu,%llu,%.6g,%zu,%llu,%.6g,%.4f\n", small.particles().size(),
              static_cast<unsigned long long>(steps), median(r10k), large.particles().size(),
              static_cast<unsigned long long>(large_steps), median(r1m), median(ratio));
}

int dem_bench(const std::vector<std::string>& args) {
  std::string which = "reference", liggghts_out;
  int threads = 0;
  std::uint64_t steps = 0;
  std::string rows = "10k,100k,1M";
  int interleave = 0;
  RowOptions opt;
  for (std::size_t i = 0; i < args.size(); ++i) {
    auto next = [&]() -> std::string {
      if (i + 1 >= args.size()) throw std::invalid_argument(args[i] + " needs a value");
      return args[++i];
    };
    if (args[i] == "--threads")
      threads = std::stoi(next());
    else if (args[i] == "--case")
      which = next();
    else if (args[i] == "--steps")
      steps = std::stoull(next());
    else if (args[i] == "--rows")
      rows = next();
    else if (args[i] == "--interleave")
      interleave = std::stoi(next());
    else if (args[i] == "--export-liggghts")
      liggghts_out = next();
    else if (args[i] == "--rebuild-every")
      opt.rebuild_every = std::stoull(next());
    else if (args[i] == "--memory")
      opt.memory = true;
    else if (args[i] == "--checksum")
      opt.checksum = true;
    else if (args[i] == "--rolling-friction")
      opt.rolling_friction = std::stod(next());
    else {
      std::cerr << "grainflow-bench dem: unknown option '" << args[i] << "'\n";
      return 2;
    }
  }
  if (which != "reference" && which != "scaling") {
    std::cerr << "grainflow-bench dem: --case must be reference or scaling\n";
    return 2;
  }
  rows = "," + rows + ",";
  for (std::size_t a = 1; a < rows.size(); a = rows.find(',', a) + 1) {
    const std::string item = rows.substr(a, rows.find(',', a) - a);
    if (item != "10k" && item != "100k" && item != "1M") {
      std::cerr << "grainflow-bench dem: --rows takes a comma-separated list of 10k, 100k, 1M (got '" << item
                << "')\n";
      return 2;
    }
  }
  if (interleave < 0 || (interleave > 0 && which != "scaling")) {
    std::cerr << "grainflow-bench dem: --interleave takes a round count >= 1, with --case scaling\n";
    return 2;
  }
  auto wanted = [&rows](const std::string& size) { return rows.find("," + size + ",") != std::string::npos; };
  std::vector<int> thread_rows;
  if (threads > 0)
    thread_rows = {threads};
  else
    thread_rows =
        omp_get_max_threads() > 1 ? std::vector<int>{1, omp_get_max_threads()} : std::vector<int>{1};

  if (opt.memory)
    std::fprintf(stderr, "memory: RSS %zu kB before the packing is loaded (binary, libraries, runtime)\n",
                 status_kb("VmRSS:"));
  ParticleStore base = reference_packing(thread_rows.back());
  if (!liggghts_out.empty()) export_liggghts(liggghts_out, base);
  if (interleave > 0) {
    scaling_interleaved(base, thread_rows.front(), steps ? steps : 120, interleave);
    return 0;
  }
  std::printf("case,particles,threads,steps,particle_steps_per_s,peak_rss_bytes_per_particle\n");
  if (which == "reference") {
    // The last row takes the packing itself: the bench keeps no spare copy of the grains (~210 B per grain)
    // next to the engine's while the row's peak RSS is measured.
    for (std::size_t r = 0; r < thread_rows.size(); ++r) {
      const std::uint64_t row_steps = steps ? steps : 2000;
      if (r + 1 < thread_rows.size())
        row("reference", base, kWidth, thread_rows[r], row_steps, opt);
      else
        row("reference", std::move(base), kWidth, thread_rows[r], row_steps, opt);
    }
  } else {
    // ~10k (x-cut), ~100k (2 tiles + ...), ~1M (23 tiles): cost per particle-step vs N
    struct S {
      const char* size;
      const char* name;
      int tiles;
      double xcut;
      std::uint64_t steps;
    };
    for (const S s : {S{"10k", "scaling_10k", 1, kCut10k, 4000}, S{"100k", "scaling_100k", 2, 0.2, 400},
                      S{"1M", "scaling_1M", kTiles1M, 0.2, 40}}) {
      if (!wanted(s.size)) continue;
      ParticleStore p = s.tiles == 1 ? cut_x(base, s.xcut) : tile_y(base, s.tiles);
      if (s.tiles == 2) {  // 2 tiles of 43k -> ~87k; add a third, x-cut, for ~100k
        ParticleStore extra = cut_x(base, 0.032);
        const auto n0 = static_cast<std::uint32_t>(2 * base.size());
        for (std::size_t i = 0; i < extra.size(); ++i)
          p.add(n0 + extra.id[i], {extra.x[i], extra.y[i] + 2 * kWidth, extra.z[i]}, extra.radius[i], 2500.0);
        for (int t : thread_rows) row(s.name, p, 3 * kWidth, t, steps ? steps : s.steps, opt);
        continue;
      }
      for (int t : thread_rows) row(s.name, p, s.tiles * kWidth, t, steps ? steps : s.steps, opt);
    }
  }
  return 0;
}

BenchRegistration reg{
    "dem", dem_bench,
    "[--threads T] [--case reference|scaling] [--steps N] [--rows 10k,100k,1M] [--interleave R] "
    "[--export-liggghts FILE] "
    "[--checksum] [--memory] [--rebuild-every N] "
    "[--rolling-friction MU_R]  DEM throughput CSV"};

}  // namespace
}  // namespace grainflow::bench
