#pragma once
// Job spec -> CFD-DEM cases (solver/coupling): the fluid of the tank, the coupling settings, and the
// single-grain settling run of the paper's §4.2 (the `settling` preset).
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "grainflow/api/job_spec.hpp"
#include "grainflow/solver/coupling/cfd_dem_coupling.hpp"
#include "grainflow/solver/fluid/config.hpp"
#include "grainflow/solver/io/result_file.hpp"
#include "grainflow/solver/run/coupled_on_ranks.hpp"
#include "grainflow/solver/run/job_runner.hpp"

namespace grainflow::run {

// Fluid on the tank box: cells of numerics.cell_size (a periodic slab narrower than two cells is a single
// cell across), walls at the ends, the floor and (tank.sides = walls) the sides, open top; water and air of
// the spec. Throws std::invalid_argument when the tank is not a whole number of cells (within 1%).
fluid::FluidConfig tank_fluid_config(const api::JobSpec& s);
coupling::CouplingConfig coupling_config(const api::JobSpec& s);
// Still water of the given depth over the whole grid (pores included) with its hydrostatic pressure.
void set_still_water(fluid::FluidSolver& fluid, double depth);

// The grid fields of a snapshot from `fluid`: solid_fraction (1 - void_fraction; only when given), then
// alpha_water, velocity and pressure_dynamic, viewing the vectors of `buffers`.
struct FluidFieldBuffers {
  std::vector<double> solid, water, velocity, pressure;
};
std::vector<io::SnapshotField> fluid_snapshot_fields(const fluid::FluidSolver& fluid,
                                                     const std::vector<double>* void_fraction,
                                                     FluidFieldBuffers& buffers);

// The water and air of a submerged collapse (fluid.depth > 0), coupled to the collapse's DEM engine: still
// water of depth fluid.depth over the whole tank (the column's pores included) at t = 0; the gate exists
// for the grains only. The settling grain falls into the same tank.
class SubmergedTank {
 public:
  SubmergedTank(const api::JobSpec& spec, dem::Engine& engine);
  // The same with the grains and the fluid on MPI ranks (coupled_on_ranks.hpp): this object (on rank 0)
  // keeps the whole grid's fluid, gathered from the boxes when a measure, snapshot or checkpoint needs it.
  // `grains`: every grain now (for the pre-flight warnings). A fresh run starts the coupling at once; a
  // `resumed` one starts it in restore_sections().
  SubmergedTank(const api::JobSpec& spec, CoupledOnRanks& ranks, const dem::ParticleStore& grains,
                double dem_dt, bool resumed);
  // Coupled steps of at most max_cfd_step until time t (the last one or two shortened evenly to land on t, to
  // within one DEM step; CfdDemCoupling::advance_to). keep_going() is asked before each CFD step.
  void advance_to(double t, double max_cfd_step, const std::function<bool()>& keep_going);
  void step() { coupling_->step(); }  // one CFD step of the coupling's own length (one process)
  std::vector<std::string> warnings() const { return warnings_; }
  const coupling::CfdDemCoupling& coupling() const { return *coupling_; }  // one process
  const fluid::FluidSolver& fluid() const {
    refresh();
    return *fluid_;
  }

  // Water surface elevation eta(x) at the given x: the water-filled height of each cell column
  // (sum_k alpha_1 h_z: alpha_1 is water's share of the void, so grains do not count), linear in x.
  std::vector<double> water_surface(std::span<const double> x) const;
  // Mean over the floor cells under the column (x < l0) of P minus its still-water value at t = 0: the excess
  // pore pressure a sensor in the tank floor would read (Rondon et al. 2011) [Pa].
  double basal_excess_pore_pressure() const;
  // The same over the floor cells whose centres lie in [x0, x1] (the cell holding the midpoint when none
  // does).
  double basal_excess_pore_pressure(double x0, double x1) const;

  // The grid fields of a snapshot (solid_fraction, alpha_water, velocity, pressure_dynamic); the returned
  // fields view storage owned by this object until the next call.
  std::vector<io::SnapshotField> snapshot_fields();
  // The result attributes `coupling` (the model) and `cost_split_s` (wall time per part).
  void write_attributes(io::ResultWriter& writer) const;

  // Checkpoint sections (api/result_format.md "Checkpoints"): "fluid" (fluid::FluidState) and "coupling"
  // (coupling::CouplingState, then the still-water basal pressures of t = 0 that
  // basal_excess_pore_pressure() subtracts). restore_sections() continues bitwise from them; restore the DEM
  // engine state after constructing this object (the constructor maps the grains and sets their held fluid
  // forces) and before calling it. Throws dem::StateFormatError for damaged sections and
  // std::invalid_argument for sections of another grid or grain count.
  std::string fluid_section() const;
  std::string coupling_section() const;
  void restore_sections(std::string_view fluid, std::string_view coupling, const std::string& what);

 private:
  api::JobSpec spec_;
  std::unique_ptr<fluid::FluidSolver> fluid_;
  std::unique_ptr<coupling::CfdDemCoupling> coupling_;
  std::vector<double> basal_still_;  // P of every floor cell at t = 0 (x-major: index i n_y + j)
  std::vector<std::string> warnings_;
  // On ranks: the coupling there, the void fraction gathered with the fluid, and whether the boxes have
  // stepped since the last gather.
  CoupledOnRanks* ranks_ = nullptr;
  mutable std::vector<double> void_fraction_;
  mutable bool stale_ = false;
  void refresh() const;  // gathers the boxes' state on ranks when stale
  const std::vector<double>& void_fraction() const;
  FluidFieldBuffers fields_;
};

}  // namespace grainflow::run
