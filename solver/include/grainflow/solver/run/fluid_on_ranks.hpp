#pragma once
// What a scenario whose fluid runs on MPI ranks needs of it (the dam break; solver/run/mpi/run_on_ranks.hpp
// makes it). The scenario keeps its one-process fluid::FluidSolver of the whole grid on rank 0: it sets up
// the initial state there (or restores a checkpoint into it), hands it to the boxes with scatter(), lets the
// boxes step, and gathers their state back into it before it measures, writes a snapshot or a checkpoint.
// Its measures, result file and checkpoints are therefore those of one process, whatever the rank count.
#include <functional>
#include <memory>

#include "grainflow/solver/fluid/config.hpp"
#include "grainflow/solver/fluid/fluid_solver.hpp"

namespace grainflow::run {

class FluidOnRanks {
 public:
  virtual ~FluidOnRanks() = default;
  // The whole-grid solver's state to the boxes.
  virtual void scatter(const fluid::FluidSolver& whole) = 0;
  // The boxes' state into the whole-grid solver (a solver of the same configuration).
  virtual void gather(fluid::FluidSolver& whole) = 0;
  // One step of exactly dt on every box (collective).
  virtual fluid::StepReport step(double dt) = 0;
  // The boxes' time-step choice (suggest_time_step().chosen over all boxes).
  virtual double suggest_time_step() = 0;
  virtual double time() const = 0;  // [s]
  struct Layout {
    int ranks = 1, px = 1, py = 1;
  };
  virtual Layout layout() const = 0;
};

// The fluid of configuration `cfg` (the whole grid's) on the ranks of the run.
using MakeFluidOnRanks = std::function<std::unique_ptr<FluidOnRanks>(const fluid::FluidConfig& cfg)>;

}  // namespace grainflow::run
