#pragma once
// A job run on the MPI ranks of a communicator (`mpirun -np R grainflow run …`, or srun): rank 0 runs the
// job's one run loop (run_job: packing, measures, result file, checkpoints, progress, cancellation); the
// grains of a collapse are spread over all ranks (parallel::DistributedDem), the fluid of a dam break over
// the boxes of its grid (fluid::FluidSolver on parallel::MpiFluidDecomposition); the other ranks serve rank
// 0's requests to them (run so many steps, gather, scatter) until it says the run is over. Only rank 0 reads
// the packing cache, writes files and reports. Built with GRAINFLOW_MPI (grainflow_run_mpi).
#include <mpi.h>

#include <optional>

#include "grainflow/api/job_spec.hpp"
#include "grainflow/solver/run/job_runner.hpp"

namespace grainflow::run {

// Collective over comm: every rank calls it with the same spec and options (cancel and on_progress are read
// on rank 0 only). Returns the summary on rank 0 and nullopt elsewhere. One rank: run_job itself. Throws on
// every rank std::invalid_argument for a spec that cannot run on several ranks (the settling grain, a
// collapse with water or air); on rank 0 what run_job throws (the other ranks then return nullopt).
//
// Threads: options.threads, else numerics.threads, else the cores of the node shared by the ranks on it.
std::optional<RunSummary> run_job_on_ranks(MPI_Comm comm, const api::JobSpec& spec,
                                           const RunOptions& options);

// Whether this process was started by an MPI launcher (mpirun/mpiexec of Open MPI, a PMI/PMIx launcher such
// as srun): only then does `grainflow run` initialise MPI.
bool launched_by_mpi();

}  // namespace grainflow::run
