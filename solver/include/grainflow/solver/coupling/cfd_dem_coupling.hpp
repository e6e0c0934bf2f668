#pragma once
// Unresolved CFD-DEM coupling of the DEM engine and the fluid solver (paper §2.3, Fig. 2), CFDEM "model A":
//
//   per CFD step of length dt = n dt_DEM:
//     1. n DEM sub-steps; each grain feels its weight, its contacts, the held pressure-gradient force
//        -V_p grad P (which carries the buoyancy: paper eq. 8 is never added on top) and the drag
//        beta (u_f - v_p) with beta and u_f held and v_p the grain's current velocity (re-evaluated every
//        sub-step, so the drag relaxes the grain smoothly even when dt is near its relaxation time);
//     2. grains -> fluid: alpha_f^{n+1} = 1 - sum V_p w / V_c (grain_cell_map.hpp), clipped to alpha_min;
//        the drag impulse the grains received, spread with the same weights, becomes the fluid's momentum
//        source; the drag coefficient is implicit in the fluid (semi-implicit):
//            fluid force per volume = -K (u^{n+1} - u^n) - (1/(dt V_c)) sum_p w I_p,   K = sum_p w beta_p /
//            V_c
//        The explicit part is exactly minus what the grains received (action = reaction for the same
//        evaluated force); the implicit part K (u^n - u^{n+1}) only damps the change of u within the step
//        (it vanishes as the flow settles) and is reported in the momentum ledger;
//     3. VOF + PISO (FluidSolver::step) — the fluid feels -alpha_f grad P;
//     4. fluid -> grains: new beta_p (the run's drag law, drag_models.hpp), u_f at the grain (trilinear from
//     the
//        faces), grad P (kernel average of the cell gradients), with rho_f and mu_f of the local water/air
//        mixture (alpha_1 at the grain), so a grain in air feels air and one in water feels water.
//   dt follows the fluid's Courant-limited step (or a fixed coupling interval), rounded down to a whole
//   number of DEM steps. The gate is a DEM object only (as in the paper): the fluid does not see it.
#include <functional>
#include <string>
#include <vector>

#include "grainflow/solver/coupling/coupling_state.hpp"
#include "grainflow/solver/coupling/drag_models.hpp"
#include "grainflow/solver/coupling/grain_cell_map.hpp"
#include "grainflow/solver/dem/engine.hpp"
#include "grainflow/solver/fluid/fluid_solver.hpp"

namespace grainflow::coupling {

struct CouplingConfig {
  // The drag law (drag_models.hpp): fluid.drag_model. The pressure-gradient force is the same for all.
  DragModel drag_model = DragModel::di_felice;
  // Lower bound of the void fraction [-], (0, 1). Dense random packings reach alpha_f ~ 0.36 in a cell;
  // 0.3 (CFDEM's usual alphaMin) only catches cells overfilled by grain overlaps. The solid volume removed by
  // clipping is reported (VoidFractionStats::clipped_volume).
  double alpha_min = 0.3;
  // Fixed CFD step = coupling interval [s]; 0 = adaptive (the fluid's suggested step).
  double coupling_interval = 0.0;
  // false: the grains are held fixed (packed-bed tests); they still exert drag on the fluid.
  bool move_grains = true;
  // An extra uniform pressure gradient [Pa/m] felt by both phases (-alpha_f G by the fluid, -V_p G by each
  // grain): drives flow through periodic verification boxes (Ergun). Zero for the tank cases.
  fluid::Vec3 imposed_pressure_gradient{0.0, 0.0, 0.0};
};

struct CouplingStepReport {
  double dt = 0.0;
  int substeps = 0;
  fluid::StepReport fluid;
  VoidFractionStats void_fraction;
};

// Wall-clock seconds spent per part (the cost split of a run).
struct CouplingCost {
  double dem_s = 0.0, void_fraction_s = 0.0, forces_s = 0.0, fluid_s = 0.0;
};

// Time-integrated momentum exchange [N s], summed over the run.
struct MomentumLedger {
  fluid::Vec3 drag_on_grains{0, 0, 0};        // sum of beta (u_f - v) dt_DEM over all sub-steps and grains
  fluid::Vec3 drag_source_on_fluid{0, 0, 0};  // sum over cells of the explicit fluid source x V_c x dt
  fluid::Vec3 implicit_correction{0, 0, 0};   // sum over cells of -K (u^{n+1} - u^n) V_c dt (face-averaged)
  fluid::Vec3 pressure_on_grains{0, 0, 0};    // sum of -V_p grad P dt (and the imposed gradient's force)
};

class CfdDemCoupling {
 public:
  // Both solvers must describe the same box; the engine's grains get the held force (the drag) enabled.
  CfdDemCoupling(dem::Engine& engine, fluid::FluidSolver& fluid, CouplingConfig cfg);

  // alpha_f from the grains now (also as the fluid's "previous" void fraction) and the held fluid forces.
  // Called by the constructor; call again after moving grains or changing the fluid by hand.
  void initialize();
  // One CFD step; max_dt > 0 caps its length (rounded down to whole DEM steps, at least one), so that a run
  // lands on its output times.
  CouplingStepReport step(double max_dt = 0.0);
  // Steps until t_end (to the nearest DEM step), each at most max_dt (when > 0); the last one or two are
  // shortened to land there, evenly, and do not shrink the growth reference of the step after. keep_going()
  // is asked before each step. Returns the number of CFD steps. The choice of each step depends only on the
  // state and t_end, so a run resumed from a checkpoint between two steps takes the same steps.
  int advance_to(double t_end, double max_dt = 0.0, const std::function<bool()>& keep_going = {});

  double time() const { return fluid_.time(); }
  const CouplingConfig& config() const { return cfg_; }
  const CouplingCost& cost() const { return cost_; }
  const MomentumLedger& ledger() const { return ledger_; }
  const VoidFractionStats& void_fraction_stats() const { return vf_stats_; }
  const std::vector<double>& void_fraction() const { return alpha_f_; }  // flat interior cells
  // Void fraction at each grain (kernel average), in slot order of the engine's particle store.
  double void_fraction_at_grain(std::size_t slot) const;
  // Pre-flight: cell size against the grains, the coupling interval against the grains' relaxation time,
  // the explicit drag's stability in the DEM step.
  std::vector<std::string> warnings() const;
  // Particle relaxation time rho_p d^2 / (18 mu_water) of the smallest grain [s].
  double relaxation_time() const;

  // Checkpoints (coupling_state.hpp). restore_state() replaces what the constructor derived from the grains
  // and the fluid it was built with; restore the engine and the fluid states first. Throws
  // std::invalid_argument when the state belongs to another grid or grain count.
  CouplingState capture_state() const;
  void restore_state(const CouplingState& s);

 private:
  void map_grains();
  void update_grain_forces();
  // DEM sub-steps of the next CFD step (at least one): fluid stability, growth, half a cell of grain travel.
  long choose_substeps(double max_dt) const;
  CouplingStepReport step_substeps(long substeps);

  dem::Engine& engine_;
  fluid::FluidSolver& fluid_;
  CouplingConfig cfg_;
  GrainCellMap map_;
  std::vector<double> alpha_f_;
  VoidFractionStats vf_stats_;
  fluid::Array3 af_field_;
  CouplingCost cost_;
  MomentumLedger ledger_;
};

// CfdDemCoupling::warnings() for grains `p` on the whole grid `grid` of fluid `fluid` with DEM step dt (a run
// on ranks asks it of the grains gathered on one rank).
std::vector<std::string> coupling_warnings(const dem::ParticleStore& p, const fluid::Grid& grid,
                                           const fluid::FluidConfig& fluid, const CouplingConfig& cfg,
                                           double dt);
// rho_p d^2 / (18 mu) of the smallest relaxation time among `p` [s].
double relaxation_time(const dem::ParticleStore& p, double mu);

}  // namespace grainflow::coupling
