#pragma once
// grainflow-bench subcommands register themselves here; bench/main.cpp dispatches on argv[1].
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace grainflow::bench {

using BenchCommand = std::function<int(const std::vector<std::string>& args)>;

struct BenchEntry {
  BenchCommand run;
  std::string help;
};

std::map<std::string, BenchEntry>& bench_registry();

// Registers a subcommand at static-initialisation time: `static BenchRegistration r{"dem", fn, "help"};`
struct BenchRegistration {
  BenchRegistration(const std::string& name, BenchCommand run, const std::string& help) {
    bench_registry()[name] = BenchEntry{std::move(run), help};
  }
};

}  // namespace grainflow::bench
