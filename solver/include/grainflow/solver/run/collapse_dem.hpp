#pragma once
// What the collapse scenario (solver/run/collapse_case.cpp) needs of the DEM that moves its grains: one
// process's dem::Engine (the default), or the grains on MPI ranks (parallel::DistributedDem, driven from rank
// 0 by solver/run/mpi/run_on_ranks.hpp). The run loop, its measures, snapshots and checkpoints are the same
// code for both: the snapshots and checkpoints see the grains through particles(), all of them, on the
// process that writes the result; the series measures come from measure_grains(), which on ranks measures
// each rank's grains where they are.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "grainflow/api/job_spec.hpp"
#include "grainflow/solver/collapse/grain_series.hpp"
#include "grainflow/solver/dem/engine.hpp"
#include "grainflow/solver/dem/engine_state.hpp"
#include "grainflow/solver/run/coupled_on_ranks.hpp"

namespace grainflow::run {

class CollapseDem {
 public:
  virtual ~CollapseDem() = default;
  virtual double time() const = 0;  // [s]
  virtual double dt() const = 0;    // the DEM step [s]
  virtual std::uint64_t steps() const = 0;
  virtual void run(std::uint64_t steps) = 0;
  // Every grain (its order is the engine's: slot order on one process, id order on ranks), valid until the
  // next run().
  virtual const dem::ParticleStore& particles() = 0;
  // The series measures of all grains (collapse/grain_series.hpp) now. One process: of particles(). On
  // ranks: each rank measures its owned grains and the ranks' parts are reduced, bitwise the same values.
  virtual collapse::GrainSeries measure_grains(const collapse::ProfileSettings& settings);
  // The whole DEM as one engine state: what the checkpoint's "dem" section holds. Any rank count (one
  // process included) resumes it.
  virtual dem::EngineState capture_state() = 0;
  // The largest overlap over d seen so far, over all grains.
  virtual double max_overlap_ratio() = 0;
  // The engine's set-up warnings (dem::preflight) and its overlap warning.
  virtual std::vector<std::string> warnings() const = 0;
  // One process's engine (the coupling of a run with water or air needs it); null for grains on ranks.
  virtual dem::Engine* engine() = 0;
  // The coupling of grains on ranks with the fluid on the same ranks' boxes (a collapse with water or air on
  // ranks); null on one process, and for a dry collapse on ranks.
  virtual CoupledOnRanks* coupled() { return nullptr; }
  // How the grains are spread over ranks, for the progress reports, the summary and the result's
  // attributes: ranks, rank grid, migrations, the imbalance (max / mean work of the ranks) over the period
  // ending at the last migration and the worst one so far with its T. One process: ranks 1.
  struct Layout {
    int ranks = 1, px = 1, py = 1;
    std::uint64_t migrations = 0;
    double worst_imbalance = 1.0, worst_imbalance_T = 0.0;
    double imbalance = 1.0;
  };
  virtual Layout layout() const = 0;
};

// The grains of a particle store as the measures see them (positions, radii, velocities, masses, spins).
collapse::GrainState grain_state(const dem::ParticleStore& grains);

// The DEM of a collapse made from its configuration and materials, and from either the packed grains (a
// fresh start, `resumed` null) or a checkpointed engine state (`grains` then empty).
using MakeCollapseDem =
    std::function<std::unique_ptr<CollapseDem>(const dem::EngineConfig& cfg, const dem::MaterialSet& mats,
                                               dem::ParticleStore grains, const dem::EngineState* resumed)>;

// One process's engine: the packed grains with their first forces, or the checkpointed state restored over
// them (restore_state; a std::invalid_argument there is a checkpoint that does not fit the run).
std::unique_ptr<CollapseDem> one_process_dem(const dem::EngineConfig& cfg, const dem::MaterialSet& mats,
                                             dem::ParticleStore grains, const dem::EngineState* resumed);

// The collapse's DEM configuration and materials for `spec` on `threads` OpenMP threads (the packing's
// materials without the fill friction, the tank, the gate lifted from t = 0): the same on every rank.
struct CollapseDemSetup {
  dem::EngineConfig config;
  dem::MaterialSet materials;
};
CollapseDemSetup collapse_dem_setup(const api::JobSpec& spec, int threads);

}  // namespace grainflow::run
