# Instruction set of the build, passed as -march=${GRAINFLOW_ARCH}.
#   auto (default)  x86-64-v4 (AVX-512 F/BW/CD/DQ/VL: e.g. AMD Zen 4 and 5, Intel Xeon since Skylake-SP) when the
#                   compiler accepts it and the build machine runs it, else x86-64-v3 (AVX2, FMA, BMI2: x86
#                   servers since about 2015) on the same terms; otherwise the compiler's default. The deploy
#                   scripts build on the machine that runs the service, so the binary fits it.
#   "" (empty)      the compiler's default: a binary for any x86-64 machine.
#   native, ...     any other -march value.
# With -march, -ffp-contract=off: no fused multiply-adds where the source has a multiply and an add, so a + b
# stays exactly b + a. The half neighbour list relies on that: a pair evaluated from either grain's row gives
# exactly negated forces and springs (DemContactHistory.PairChangingRowsKeepsItsHistoryNegated), which FMA
# contraction breaks (cri w_i + crj w_j and crj w_j + cri w_i round differently when fused).
# Measured: see docs/dem.md, "Instruction set".
set(GRAINFLOW_ARCH "auto" CACHE STRING "-march value: auto, empty for the compiler default, native, x86-64-v3, ...")

set(grainflow_march "")
if(GRAINFLOW_ARCH STREQUAL "auto")
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$" AND NOT CMAKE_CROSSCOMPILING)
    include(CheckCXXSourceRuns)
    set(CMAKE_REQUIRED_FLAGS "-march=x86-64-v4")
    check_cxx_source_runs(
      "int main() { __builtin_cpu_init(); return __builtin_cpu_supports(\"avx512f\") && __builtin_cpu_supports(\"avx512bw\") && __builtin_cpu_supports(\"avx512cd\") && __builtin_cpu_supports(\"avx512dq\") && __builtin_cpu_supports(\"avx512vl\") && __builtin_cpu_supports(\"avx2\") && __builtin_cpu_supports(\"fma\") && __builtin_cpu_supports(\"bmi2\") ? 0 : 1; }"
      GRAINFLOW_HOST_RUNS_X86_64_V4)
    set(CMAKE_REQUIRED_FLAGS "-march=x86-64-v3")
    check_cxx_source_runs(
      "int main() { __builtin_cpu_init(); return __builtin_cpu_supports(\"avx2\") && __builtin_cpu_supports(\"fma\") && __builtin_cpu_supports(\"bmi2\") && __builtin_cpu_supports(\"f16c\") && __builtin_cpu_supports(\"movbe\") ? 0 : 1; }"
      GRAINFLOW_HOST_RUNS_X86_64_V3)
    unset(CMAKE_REQUIRED_FLAGS)
    if(GRAINFLOW_HOST_RUNS_X86_64_V4)
      set(grainflow_march "x86-64-v4")
    elseif(GRAINFLOW_HOST_RUNS_X86_64_V3)
      set(grainflow_march "x86-64-v3")
    endif()
  endif()
else()
  set(grainflow_march "${GRAINFLOW_ARCH}")
endif()

if(grainflow_march)
  add_compile_options(-march=${grainflow_march} -ffp-contract=off)
  message(STATUS "grainflow: -march=${grainflow_march} (GRAINFLOW_ARCH=${GRAINFLOW_ARCH})")
else()
  message(STATUS "grainflow: the compiler's default instruction set (GRAINFLOW_ARCH=${GRAINFLOW_ARCH})")
endif()
