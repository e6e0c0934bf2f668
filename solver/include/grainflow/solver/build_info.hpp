#pragma once
// Build provenance of the solver library: recorded in every result file so that a number can be traced
// back to the code, compiler and flags that produced it.
#include <string>

namespace grainflow::solver {

struct BuildInfo {
  std::string version;     // project version, e.g. "0.1.0"
  std::string compiler;    // compiler id and version
  std::string build_type;  // CMake build type
  std::string flags;       // C++ flags of that build type
  int openmp_version = 0;  // _OPENMP macro (yyyymm), 0 without OpenMP
  int max_threads = 1;     // omp_get_max_threads() at call time
};

BuildInfo build_info();

}  // namespace grainflow::solver
