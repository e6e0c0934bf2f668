// grainflow-bench dem-peer: the peer check against LIGGGHTS. Runs the reference collapse (the cached
// ~43k-grain D1 packing of `grainflow-bench dem`, gate removed at t = 0, rolling resistance off as LIGGGHTS's
// default, dt 2e-6 s, skin 0.2 mm) and writes the grains (id x y z radius) every --every steps, in the text
// layout of a LIGGGHTS `dump custom`, so that bench/liggghts/peer_fronts.py measures both codes' fronts with
// the same script. bench/liggghts/peer_check.sh runs both.
//   --every N   steps between dumps (default 35337: T = 1 for h0 = 0.049 m, sqrt(h0/g)/dt)
//   --dumps K   number of dumps after the initial one (default 2: T = 1, 2)
//   --out DIR   where dump.<step>.txt go (default .)
//   --threads T
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "bench_registry.hpp"
#include "grainflow/solver/dem/engine.hpp"
#include "grainflow/solver/dem/packing.hpp"

namespace grainflow::bench {
namespace {

using namespace grainflow::dem;

// The same set-up as `grainflow-bench dem --case reference` (dem_bench.cpp: collapse_config and
// reference_materials) and as bench/liggghts/in.reference.template.
Engine reference_collapse(ParticleStore packing, int threads) {
  EngineConfig e;
  e.dt = 2e-6;
  e.skin = 2e-4;
  e.threads = threads;
  e.tank.length = 0.3;
  e.tank.width = 0.004;
  e.tank.height = 0.1;
  e.tank.periodic_y = true;
  e.gate.mode = GateMode::absent;
  const Material glass{"glass", 2500.0, 5e7, 0.45};
  return Engine(e, MaterialSet::single(glass, Interaction{0.9, 0.4, 0.0}, glass, Interaction{0.9, 0.4, 0.0}),
                std::move(packing));
}

void write_dump(const std::filesystem::path& path, std::uint64_t step, const ParticleStore& p) {
  std::ofstream f(path);
  f.precision(9);
  f << "ITEM: TIMESTEP\n"
    << step << "\nITEM: NUMBER OF ATOMS\n"
    << p.size() << "\nITEM: ATOMS id x y z radius\n";
  for (std::size_t i = 0; i < p.size(); ++i)
    f << p.id[i] + 1 << " " << p.x[i] << " " << p.y[i] << " " << p.z[i] << " " << p.radius[i] << "\n";
  if (!f) throw std::runtime_error("cannot write " + path.string());
}

int dem_peer(const std::vector<std::string>& args) {
  std::uint64_t every = 35337;
  int dumps = 2, threads = 1;
  std::filesystem::path out = ".";
  for (std::size_t i = 0; i < args.size(); ++i) {
    auto next = [&]() -> std::string {
      if (i + 1 >= args.size()) throw std::invalid_argument(args[i] + " needs a value");
      return args[++i];
    };
    if (args[i] == "--every")
      every = std::stoull(next());
    else if (args[i] == "--dumps")
      dumps = std::stoi(next());
    else if (args[i] == "--out")
      out = next();
    else if (args[i] == "--threads")
      threads = std::stoi(next());
    else {
      std::cerr << "grainflow-bench dem-peer: unknown option '" << args[i] << "'\n";
      return 2;
    }
  }
  const char* cache = std::getenv("GRAINFLOW_BENCH_CACHE");
  const std::filesystem::path packing =
      std::filesystem::path(cache ? cache : ".") / "dem_reference_packing.bin";
  if (!std::filesystem::exists(packing)) {
    std::cerr << "grainflow-bench dem-peer: " << packing
              << " not found: run `grainflow-bench dem` once (it packs and caches the reference column)\n";
    return 1;
  }
  std::filesystem::create_directories(out);
  Engine eng = reference_collapse(load_packing(packing.string()), threads);
  write_dump(out / "dump.0.txt", 0, eng.particles());
  for (int k = 1; k <= dumps; ++k) {
    eng.run(every);
    const std::uint64_t step = every * static_cast<std::uint64_t>(k);
    write_dump(out / ("dump." + std::to_string(step) + ".txt"), step, eng.particles());
    std::fprintf(stderr, "dem-peer: step %llu written\n", static_cast<unsigned long long>(step));
  }
  return 0;
}

BenchRegistration reg{"dem-peer", dem_peer,
                      "[--every N] [--dumps K] [--out DIR] [--threads T]  reference collapse dumps for the "
                      "LIGGGHTS peer check"};

}  // namespace
}  // namespace grainflow::bench
