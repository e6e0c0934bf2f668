#pragma once
// Sets the OpenMP team size of the parallel regions this thread starts (its nthreads ICV) for a scope, and
// restores it after: a run's fluid loops then use the run's thread count, not all cores, also inside a
// daemon worker thread (the ICV is per thread).
#include <omp.h>

namespace grainflow::run {

class ScopedOmpThreads {
 public:
  explicit ScopedOmpThreads(int threads) : previous_(omp_get_max_threads()) {
    if (threads > 0) omp_set_num_threads(threads);
  }
  ~ScopedOmpThreads() { omp_set_num_threads(previous_); }
  ScopedOmpThreads(const ScopedOmpThreads&) = delete;
  ScopedOmpThreads& operator=(const ScopedOmpThreads&) = delete;

 private:
  int previous_;
};

}  // namespace grainflow::run
