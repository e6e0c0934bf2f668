#pragma once
// What a collapse with water or air needs of the CFD-DEM coupling when its grains run on MPI ranks
// (parallel::DistributedCoupling, driven from rank 0 by solver/run/mpi/run_on_ranks.hpp). Rank 0 keeps the
// whole grid's fluid::FluidSolver (run::SubmergedTank): it sets up the still water there (or restores a
// checkpoint into it), hands it to the boxes with start(), lets the ranks step, and gathers the boxes' state
// and void fraction back before it measures, writes a snapshot or a checkpoint. Its measures, result file and
// checkpoints are therefore those of one process, whatever the rank count.
#include <functional>
#include <vector>

#include "grainflow/solver/coupling/cfd_dem_coupling.hpp"
#include "grainflow/solver/coupling/coupling_state.hpp"
#include "grainflow/solver/fluid/fluid_solver.hpp"

namespace grainflow::run {

class CoupledOnRanks {
 public:
  virtual ~CoupledOnRanks() = default;
  // The whole-grid solver's state to the boxes, then the coupling on every rank: from the grains now (their
  // void fraction, also the fluid's previous one, and their held forces; `resumed` null), or resuming a
  // checkpoint (the fluid and the grains' held forces restored already; the accumulated ledger and cost of
  // `resumed` kept). Once, before the first advance_to().
  virtual void start(const fluid::FluidSolver& whole, const coupling::CouplingState* resumed) = 0;
  // Coupled CFD steps of at most max_dt until t (CfdDemCoupling::advance_to); keep_going() is asked on rank
  // 0 before each step.
  virtual void advance_to(double t, double max_dt, const std::function<bool()>& keep_going) = 0;
  // The boxes' state into the whole-grid solver, and the void fraction of every cell (flat, x-fastest).
  virtual void gather(fluid::FluidSolver& whole, std::vector<double>& void_fraction) = 0;
  // The coupling's state as one process's CfdDemCoupling would capture it, for a checkpoint: the grains'
  // kernel over the whole grid in id order (the order a resumed engine keeps them in), the void fraction
  // given (gathered), its statistics, rank 0's cost and the ledger over all ranks.
  virtual coupling::CouplingState capture_state(const fluid::FluidSolver& whole,
                                                const std::vector<double>& void_fraction) = 0;
  virtual coupling::CouplingCost cost() const = 0;  // rank 0's wall time per part
};

}  // namespace grainflow::run
