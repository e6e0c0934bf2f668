#pragma once
// The CFD-DEM coupling of coupling::CfdDemCoupling (paper §2.3, CFDEM "model A") on MPI ranks: the grains
// on a parallel::DistributedDem whose cuts are the fluid boxes' faces (coupled_dem_options), the fluid on
// the boxes of a CartesianDecomposition (fluid::FluidSolver on an MpiFluidDecomposition). Every rank steps
// its box; the step is the one-process coupling's, term by term (cfd_dem_coupling.hpp):
//
//   1. the DEM sub-steps (DistributedDem::run): the held drag beta (u_f - v) and pressure force -V_p grad P
//      of each owned grain migrate with it (grain_transfer.hpp's held values) when it changes boxes;
//   2. grains -> fluid: each rank spreads the volume, the drag coefficient and the drag impulse of the grains
//      it owns over the cells they overlap with the one-process kernel (grain_cell_map.hpp), into its box's
//      cells and ghost cells (a grain near a cut overlaps the neighbour's cells; one owned by the box but up
//      to skin / 2 beyond its face, since the last migration, too); HaloExchange::accumulate_cells adds the
//      ghosts' share to the owners' cells. alpha_f = 1 - sum V_p w / V_c, clipped to alpha_min, on the owned
//      cells, then its halo exchanged;
//   3. VOF + PISO on the boxes (FluidSolver::step, collective);
//   4. fluid -> grains: the cell pressure gradients of the owned cells, their halo exchanged, averaged with
//   the
//      grain's kernel weights; u_f, rho_f and mu_f at the grain from the box's probes (which read the halo
//      near a cut); the run's drag law.
//
// The CFD step's length is chosen as on one process from collective maxima (the fluid's stable step, the
// grains' largest speed), so every rank takes the same steps. A grain farther than the halo (kGhost cells)
// from its box's cells would be a broken invariant and throws std::logic_error.
//
// Determinism: for a fixed rank grid and thread count, bitwise reproducible. Across rank counts the cell sums
// add the same grains' shares in another order and the DEM is not bitwise (distributed_dem.hpp), so the runs
// agree to rounding at first and then as two runs of a chaotic flow do (docs/parallel.md).
#include <array>
#include <functional>
#include <vector>

#include "grainflow/solver/coupling/cfd_dem_coupling.hpp"
#include "grainflow/solver/fluid/field.hpp"
#include "grainflow/solver/fluid/fluid_solver.hpp"
#include "grainflow/solver/parallel/cartesian_decomposition.hpp"
#include "grainflow/solver/parallel/distributed_dem.hpp"
#include "grainflow/solver/parallel/halo_exchange.hpp"

namespace grainflow::parallel {

// The DistributedDem options of a coupled run on `dec`'s boxes of the whole grid `whole` (origin 0): the cut
// planes on the boxes' faces, fixed, and the held force on every grain.
DistributedDemOptions coupled_dem_options(const CartesianDecomposition& dec, const fluid::Grid& whole);
// The cell planes (CartesianDecomposition's splits) of DEM cuts that lie on the faces of `whole`'s cells
// (cuts snapped to the cell size).
std::array<std::vector<int>, 2> cell_splits(const dem::DomainCuts& cuts, const fluid::Grid& whole);

class DistributedCoupling {
 public:
  // Collective. `dem` must be built with coupled_dem_options(dec, ...) on the same ranks, `fluid` on an
  // MpiFluidDecomposition of `dec`; all three must outlive this. Maps the grains and sets their held forces
  // (initialize()) unless `start` is false. Throws std::invalid_argument (on every rank) for solvers that do
  // not describe the same box, and for cfg.move_grains = false (fixed beds run on one process). `start`
  // false: nothing is mapped or set until resume() (a restart, whose held forces and fluid state come from
  // the checkpoint).
  DistributedCoupling(DistributedDem& dem, fluid::FluidSolver& fluid, const CartesianDecomposition& dec,
                      coupling::CouplingConfig cfg, bool start = true);

  // alpha_f from the grains now (also the fluid's previous void fraction) and the held fluid forces.
  void initialize();
  // After a restart (the DEM and the fluid restored from a checkpoint): alpha_f mapped from the grains
  // without touching the fluid or the held forces (both travel in their own states), and the accumulated
  // ledger and cost given (`ledger` counts once: pass it on one rank and zeros on the others).
  void resume(const coupling::MomentumLedger& ledger, const coupling::CouplingCost& cost);
  // One CFD step, at most max_dt when > 0 (cfd_dem_coupling.hpp). Collective.
  coupling::CouplingStepReport step(double max_dt = 0.0);
  // As CfdDemCoupling::advance_to; keep_going() is asked on rank 0 before each step and its answer shared.
  int advance_to(double t_end, double max_dt = 0.0, const std::function<bool()>& keep_going = {});

  double time() const { return fluid_.time(); }
  const coupling::CouplingConfig& config() const { return cfg_; }
  const coupling::CouplingCost& cost() const { return cost_; }  // this rank's wall time per part
  // This rank's share of the momentum exchange (its owned grains and cells); ledger() adds the ranks' shares
  // in rank order (collective).
  const coupling::MomentumLedger& local_ledger() const { return ledger_; }
  coupling::MomentumLedger ledger() const;
  // Of the last mapping, over all ranks.
  const coupling::VoidFractionStats& void_fraction_stats() const { return vf_stats_; }
  // The box's void fraction: the owned cells x-fastest, and as a cell field with its halo.
  const std::vector<double>& void_fraction() const { return alpha_f_; }
  const fluid::Array3& void_fraction_field() const { return af_field_; }

 private:
  void map_grains();
  void update_grain_forces();
  long choose_substeps(double max_dt);
  coupling::CouplingStepReport step_substeps(long substeps);
  // The cells of one axis a sphere overlaps in the box's padded index space (the one-process kernel's
  // cells, the box's origin subtracted, wrapped onto the halo near a periodic edge); returns the count.
  int axis_cells(int d, double c, double r, long* index, double* fraction) const;
  void deposit(fluid::Array3& field, std::size_t grain, double value) const;

  DistributedDem& dem_;
  fluid::FluidSolver& fluid_;
  const CartesianDecomposition& dec_;
  coupling::CouplingConfig cfg_;
  HaloExchange halo_;
  fluid::Grid whole_;               // the whole grid (cells, h, collapsed directions)
  std::array<bool, 3> cut_{};       // directions with more than one box
  std::array<bool, 3> periodic_{};  // of the whole grid
  // The owned grains' kernel (owned_slots() order): entries [offset[k], offset[k+1]) of padded cell index
  // and weight.
  std::vector<std::uint32_t> offset_, cell_;
  std::vector<double> weight_;
  std::vector<double> alpha_f_;
  fluid::Array3 af_field_, solid_, ksum_;
  std::array<fluid::Array3, 3> fsum_, grad_;
  coupling::VoidFractionStats vf_stats_;
  coupling::CouplingCost cost_;
  coupling::MomentumLedger ledger_;
};

}  // namespace grainflow::parallel
