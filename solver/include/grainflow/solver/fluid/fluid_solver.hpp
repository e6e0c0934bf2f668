#pragma once
// grainflow::fluid::FluidSolver — volume-averaged two-fluid (water/air) Navier–Stokes with PISO and a bounded
// VOF free surface (paper §2.1, eqs 1–4), on a uniform Cartesian grid.
//
// Discretisation choice: staggered MAC grid. Velocity components live on the faces normal to them, so the
// face fluxes that the continuity equation and the VOF transport need are the unknowns themselves (no
// Rhie–Chow interpolation, no pressure checkerboard), and pressure, gravity (g·X ∇ρ_f) and surface tension
// are all evaluated as face differences of cell values: the "balanced-force" form in which a fluid at rest
// with a flat interface is an exact discrete equilibrium (still water stays still to solver tolerance).
//
// Equations per step (α_f^n → α_f^{n+1} supplied by the caller, α_1, ρ_f, μ_f at time n):
//   momentum (eq 2, non-conservative form, divided by nothing: face unknowns u_f)
//     α_f ρ_f (u − uⁿ)/Δt + α_f ρ_f (uⁿ·∇)uⁿ = −α_f (∇P_m + (g·X)∇ρ_f) + ∇·(α_f τ(u)) + f_s − K u + S
//   with P_m = P − ρ_f g·X, τ = μ_f(∇u + ∇uᵀ), f_s = σ κ ∇α_1 (CSF, Brackbill 1992), K the implicit
//   particle coefficient [kg m⁻³ s⁻¹] and S the explicit particle source [N m⁻³] (fluid side of −F_pf).
//   The gravity weight of each face cell is that of the water between the two cell centres (1-D slab
//   placement of each cell's water, see compute_body), not the mean of the two cell densities.
//   continuity (volumetric): (α_f^{n+1} − α_f^n)/Δt + ∇·(α_f u) = 0.
// PISO (Issa 1986): A u = H(u) − α_f ∇P_m with the diagonal A = α_f ρ_f/Δt + K (the particle drag implicit)
// and H holding the old time level, the explicit advection (evaluated once, at uⁿ), the viscous stress, S,
// gravity and f_s. The predictor uses the old pressure; each of the n_correctors correctors re-evaluates the
// viscous part of H with the latest velocity (the neighbour coupling PISO's correctors iterate on), solves
//   ∇·(α_f²/A ∇P_m) = ∇·(α_f H/A) + (α_f^{n+1} − α_f^n)/Δt
// (coefficient α_f Δt/ρ_f without particles) by MG-preconditioned CG to the relative tolerance, and corrects
// u. The viscous iteration u ← uⁿ + Δt/ρ L(u) is stable and first-order accurate for Δt λ_max(L) < 1, which
// the viscous time-step limit (factor 0.3) guarantees; a diagonal (Jacobi) split of the viscous operator was
// tried first and rejected: with a fixed number of correctors its splitting error does not vanish under
// refinement at Δt ∝ h² (Taylor–Green stalled at 0.6 %). The VOF step then uses the final fluxes
// φ = α_f u·S, which satisfy the volumetric continuity, so α_1
// stays bounded when α_f moves (see vof.hpp).
#include <functional>
#include <memory>
#include <vector>

#include "grainflow/solver/fluid/config.hpp"
#include "grainflow/solver/fluid/decomposition.hpp"
#include "grainflow/solver/fluid/field.hpp"
#include "grainflow/solver/fluid/fluid_state.hpp"
#include "grainflow/solver/fluid/pressure_solver.hpp"
#include "grainflow/solver/fluid/time_step.hpp"
#include "grainflow/solver/fluid/vof.hpp"

namespace grainflow::fluid {

struct StepReport {
  double dt = 0.0;
  double time = 0.0;                         // simulated time after the step [s]
  std::vector<PressureSolveStats> pressure;  // one per corrector
  VofStats vof;
  double max_divergence = 0.0;  // max |Σ_out φ + V Δα_f/Δt| / V after the last corrector [1/s]
};

class FluidSolver {
 public:
  explicit FluidSolver(FluidConfig cfg);
  // One box of the grid cut over processes (decomposition.hpp): `cfg` is the whole grid's configuration,
  // `dec` (which must outlive the solver) the box, its boundaries, halo exchange, reductions and pressure
  // solver. grid(), config().grid and config().bc are then the box's, every field is the box's (local index
  // 0 at the box's lower corner), and the steps are collective: every box calls the same sequence of set-up,
  // step and diagnostic calls. The diagnostics (water_volume, max_speed, kinetic_energy, the step report)
  // are over all boxes; the probes (velocity_at, ...) and the cell read-outs are the box's.
  // normalized_config(cfg).grid is the whole grid `dec` must be built on (collapsed directions set).
  FluidSolver(FluidConfig cfg, FluidDecomposition& dec);
  static FluidConfig normalized_config(FluidConfig cfg);

  // ---- set-up --------------------------------------------------------------------------------------------
  // α_1 from a function of the cell centre (x, y, z) → [0, 1]; volume fraction per cell (call once).
  void set_alpha1(const std::function<double(double, double, double)>& f);
  // Sub-sampled (s^3 points per cell) indicator: α_1 = fraction of the cell with inside(x, y, z) true.
  void set_alpha1_indicator(const std::function<bool(double, double, double)>& inside, int samples = 4);
  void set_velocity(const std::function<Vec3(double, double, double)>& f);  // sampled on the faces
  // Initial pressure: hydrostatic P_m consistent with the current α_1 (optional; speeds up the first step).
  void set_hydrostatic_pressure();

  // ---- coupling interface (cell fields, interior indices (i, j, k), ghosts handled by the solver) -------
  // Void fraction for the END of the next step; the solver keeps the previous one for ∂α_f/∂t. Values must
  // lie in (0, 1]. set_void_fraction_now() sets both (initial state, no ∂α_f/∂t).
  void set_void_fraction(const Array3& alpha_f_next);
  void set_void_fraction_now(const Array3& alpha_f);
  // Momentum exchange per unit volume: the fluid feels −K u_f + S (K >= 0 [kg m^-3 s^-1], S [N m^-3]).
  // Both are held until changed; clear with fill(0).
  Array3& particle_implicit_coefficient() { return K_; }
  std::array<Array3, 3>& particle_explicit_source() { return S_; }

  // ---- time stepping
  // ---------------------------------------------------------------------------------------
  TimeStepLimits suggest_time_step() const;  // from the current state and the last dt
  StepReport step(double dt);                // one PISO + VOF step of exactly dt
  StepReport advance();                      // step(suggest_time_step().chosen)
  // Steps until time t_end (last step shortened to land on t_end). Returns the number of steps.
  int advance_to(double t_end);
  // The last step's dt, the reference of the growth limit [s]. A caller that shortens a step to land on an
  // output time may restore the reference to what it was before (set_growth_reference), as advance_to() does.
  double last_dt() const { return dt_old_; }
  void set_growth_reference(double dt) { dt_old_ = dt; }

  // ---- checkpoints (fluid_state.hpp) ----------------------------------------------------------------------
  // The state between two steps; restore_state() continues bitwise as the captured solver would. Throws
  // std::invalid_argument when the state belongs to another grid.
  FluidState capture_state() const;
  void restore_state(const FluidState& s);
  // Refills the ghost layers of the state's fields (halo exchange and boundary conditions) from their
  // interior values: after a state whose interior alone was set (one box's part of a whole-grid state).
  // Collective.
  void fill_state_ghosts();

  // ---- read-out
  // --------------------------------------------------------------------------------------------
  const FluidConfig& config() const { return cfg_; }
  const Grid& grid() const { return cfg_.grid; }
  double time() const { return time_; }
  long steps() const { return steps_; }
  const Array3& alpha1() const { return alpha1_; }
  const Array3& void_fraction() const { return af_; }
  const Array3& dynamic_pressure() const { return p_; }  // P_m [Pa]
  const Array3& density() const { return rho_; }
  const Array3& viscosity() const { return mu_; }
  const FaceVector& face_velocity() const { return u_; }
  const FaceVector& face_flux() const { return phi_; }  // φ = α_f u·S [m^3/s]

  Vec3 cell_velocity(int i, int j, int k) const;           // face average [m/s]
  Vec3 cell_pressure_gradient(int i, int j, int k) const;  // total ∇P = ∇P_m + (g·X)∇ρ + ρ g [Pa/m]
  double cell_pressure(int i, int j, int k) const;         // P = P_m + ρ g·X [Pa]
  // Point probes (x inside the whole grid; clamped to it otherwise). Velocity: trilinear from the staggered
  // faces; α_1, ρ_f, μ_f: trilinear from cell centres; ∇P: value of the containing cell. On a box the
  // trilinear probes also read the halo on sides facing another box, so a point within a cell of the box
  // (a grain owned by the box whose centre lies near or just beyond its cut) gets the whole grid's value;
  // the state's ghosts must be current (they are after every step and set-up call).
  Vec3 velocity_at(const Vec3& x) const;
  double alpha1_at(const Vec3& x) const;
  double density_at(const Vec3& x) const;
  double viscosity_at(const Vec3& x) const;
  Vec3 pressure_gradient_at(const Vec3& x) const;
  std::array<int, 3> cell_of(const Vec3& x) const;

  // Diagnostics.
  double water_volume() const;    // Σ α_f α_1 V [m^3]
  double max_speed() const;       // max over cells of |cell_velocity| [m/s]
  double kinetic_energy() const;  // Σ ½ α_f ρ |u_cell|² V [J]

 private:
  void allocate();
  void set_domain(const Grid& whole);  // domain_lo_, domain_hi_
  // The trilinear probes' range of the lower corner's index: [lo, hi - 1] per direction (face_component:
  // the component of a face field, -1 for a cell field).
  std::array<std::array<int, 3>, 2> probe_range(int face_component) const;
  void update_properties();
  double gx(const std::array<int, 3>& P, int d) const;  // g·X at face P of direction d
  void build_h(const FaceVector& u, double dt);
  void assemble_pressure(double dt);
  void fill_pressure_ghosts();
  void correct_velocity();
  void compute_body();
  void compute_curvature();
  double open_face_pressure(const std::array<int, 3>& face, int d, const std::array<int, 3>& inside) const;

  FluidConfig cfg_;                               // grid and bc: the box's
  Vec3 domain_lo_{0, 0, 0}, domain_hi_{0, 0, 0};  // the whole grid's extent
  std::unique_ptr<FluidDecomposition> own_dec_;
  FluidDecomposition* dec_ = nullptr;
  double time_ = 0.0, dt_old_ = 0.0;
  long steps_ = 0;
  Array3 af_, af_next_, alpha1_, rho_, mu_, am_, p_, K_, kappa_;
  std::array<Array3, 3> S_;
  FaceVector u_, u_old_, phi_, adv_, visc_, vdiag_, A_, H_, body_, dface_;
  std::unique_ptr<PressureEquationSolver> psolver_;
  VofWorkspace vof_work_;
  std::vector<double> b_, x_;
  std::array<std::vector<double>, 6> coeff_;
};

}  // namespace grainflow::fluid
