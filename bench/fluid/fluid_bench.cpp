// grainflow-bench fluid [--threads T] [--t-end S] [--case NAME]...
// Dam break (Martin & Moyce n² = 2 column in the 0.6 × 0.3 m tank) to t = 0.2 s; one CSV row per case and
// thread count: case,cells,threads,steps,wall_s,cell_updates_per_s (cell updates = cells × steps).
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "bench_registry.hpp"
#include "grainflow/solver/fluid/cases.hpp"

namespace {

struct Case {
  std::string name;
  int nx, nz;
};

int run_fluid_bench(const std::vector<std::string>& args) {
  std::vector<int> threads;
  std::vector<Case> all = {{"dam_break_210x105", 210, 105}, {"dam_break_420x210", 420, 210}};
  std::vector<Case> cases;
  double t_end = 0.2;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= args.size()) throw std::invalid_argument(a + " needs a value");
      return args[++i];
    };
    try {
      if (a == "--threads") {
        threads.push_back(std::stoi(next()));
      } else if (a == "--t-end") {
        t_end = std::stod(next());
      } else if (a == "--case") {
        const std::string n = next();
        bool found = false;
        for (const auto& c : all)
          if (c.name == n) cases.push_back(c), found = true;
        if (!found) throw std::invalid_argument("unknown case " + n);
      } else {
        throw std::invalid_argument("unknown option " + a);
      }
    } catch (const std::exception& e) {
      std::cerr << "grainflow-bench fluid: " << e.what()
                << "\nusage: grainflow-bench fluid [--threads T]... [--t-end S] [--case dam_break_210x105|"
                   "dam_break_420x210]...\n";
      return 2;
    }
  }
  if (threads.empty()) threads = {1, 2};
  if (cases.empty()) cases = all;
  std::printf("case,cells,threads,steps,wall_s,cell_updates_per_s\n");
  std::fflush(stdout);
  for (const auto& c : cases)
    for (int t : threads) {
      omp_set_num_threads(t);
      using grainflow::fluid::cases::DamBreak;
      grainflow::fluid::FluidSolver s(DamBreak::config(c.nx, c.nz));
      DamBreak::initialise(s);
      const auto t0 = std::chrono::steady_clock::now();
      const int steps = s.advance_to(t_end);
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double cells = static_cast<double>(s.grid().cells());
      std::printf("%s,%d,%d,%d,%.3f,%.4e\n", c.name.c_str(), s.grid().cells(), t, steps, wall,
                  cells * steps / wall);
      std::fflush(stdout);
    }
  return 0;
}

static grainflow::bench::BenchRegistration reg{
    "fluid", run_fluid_bench,
    "dam break to t = 0.2 s on 210x105 and 420x210 (CSV); options --threads T, --t-end S, --case NAME"};

}  // namespace
