#pragma once
// GRAINFLOW_IVDEP before a loop: its arrays never overlap, so GCC may vectorize it (restrict on local
// pointers is not enough for GCC's dependence analysis). A no-op for other compilers.
#if defined(__GNUC__) && !defined(__clang__)
#define GRAINFLOW_IVDEP _Pragma("GCC ivdep")
#else
#define GRAINFLOW_IVDEP
#endif
