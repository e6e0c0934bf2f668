// grainflow-bench: throughput benchmarks printing CSV rows (header first) on stdout.
#include <iostream>

#include "bench_registry.hpp"

namespace grainflow::bench {
std::map<std::string, BenchEntry>& bench_registry() {
  static std::map<std::string, BenchEntry> registry;
  return registry;
}
}  // namespace grainflow::bench

int main(int argc, char** argv) {
  auto& registry = grainflow::bench::bench_registry();
  auto usage = [&registry]() {
    std::cerr << "usage: grainflow-bench <command> [options]\ncommands:\n";
    for (const auto& [name, entry] : registry) std::cerr << "  " << name << "  " << entry.help << "\n";
  };
  if (argc < 2) {
    usage();
    return 2;
  }
  const std::string command = argv[1];
  auto it = registry.find(command);
  if (it == registry.end()) {
    std::cerr << "grainflow-bench: unknown command '" << command << "'\n";
    usage();
    return 2;
  }
  std::vector<std::string> args(argv + 2, argv + argc);
  return it->second.run(args);
}
