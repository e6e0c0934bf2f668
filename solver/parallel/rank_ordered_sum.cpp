// Fixed-order sum over ranks; see rank_ordered_sum.hpp.
#include "grainflow/solver/parallel/rank_ordered_sum.hpp"

#include <vector>

namespace grainflow::parallel {

double rank_ordered_sum(MPI_Comm comm, double local) {
  int size = 0;
  MPI_Comm_size(comm, &size);
  std::vector<double> all(static_cast<std::size_t>(size), 0.0);
  MPI_Allgather(&local, 1, MPI_DOUBLE, all.data(), 1, MPI_DOUBLE, comm);
  double s = 0.0;
  for (double a : all) s += a;
  return s;
}

}  // namespace grainflow::parallel
