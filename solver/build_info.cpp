#include "grainflow/solver/build_info.hpp"

#include <omp.h>

namespace grainflow::solver {

BuildInfo build_info() {
  BuildInfo info;
  info.version = GRAINFLOW_VERSION;
  info.compiler = __VERSION__;
  info.build_type = GRAINFLOW_BUILD_TYPE;
  info.flags = GRAINFLOW_CXX_FLAGS;
#ifdef _OPENMP
  info.openmp_version = _OPENMP;
#endif
  info.max_threads = omp_get_max_threads();
  return info;
}

}  // namespace grainflow::solver
