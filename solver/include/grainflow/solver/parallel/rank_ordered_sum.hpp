#pragma once
// A sum over the ranks of a communicator in a fixed order: every rank's partial value is gathered
// (MPI_Allgather) and added in rank order on every rank, so the result is bitwise the same on all ranks and
// from run to run for a fixed rank count, whatever reduction algorithm the MPI library picks.
#include <mpi.h>

namespace grainflow::parallel {

double rank_ordered_sum(MPI_Comm comm, double local);

}  // namespace grainflow::parallel
