#pragma once
// Filling the column behind the closed gate: grains inserted without overlap on a jittered lattice,
// settled under gravity with a fill friction that sets the solid fraction (low: dense, high: loose), then the
// true friction restored and the column settled again (quenched first where it does not settle by itself).
// Coloured vertical strips from the initial x.
// Deterministic for a seed.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "grainflow/solver/dem/engine.hpp"
#include "grainflow/solver/dem/material.hpp"
#include "grainflow/solver/dem/packing_checkpoint.hpp"
#include "grainflow/solver/dem/particles.hpp"

namespace grainflow::dem {

// Where a packing is, for progress reports: the stage, the steps done, and the settling kinetic energy
// against the threshold that ends the stage.
struct PackingProgress {
  enum class Stage { fill, restore, quench } stage = Stage::fill;
  std::size_t grains = 0;             // grains placed on the insertion lattice (all of them, at once)
  std::uint64_t steps = 0;            // steps done in all stages so far
  std::uint64_t stage_steps = 0;      // steps done in this stage
  std::uint64_t stage_min_steps = 0;  // the stage does not end before (the fill: the free-fall time)
  std::uint64_t stage_max_steps = 0;  // nor after
  double kinetic_ratio = 0.0;         // KE / (N m g d) now
  double kinetic_tolerance = 0.0;     // the stage ends once kinetic_ratio is below this (and min_steps done)
  // The restore and the quench: the grains at the speed threshold or above now, and how many of them may be
  // left when the restore ends (PackingConfig::fast_grain_share).
  std::uint64_t fast_grains = 0, fast_grains_allowed = 0;
  double sim_time = 0.0;          // simulated time of the packing (s)
  std::uint64_t check_steps = 0;  // steps between two checks (PackingConfig::check_every)
  std::uint64_t quench_steps =
      0;  // the quench's length (a restore that has not settled by its max ends in it)
};

struct PackingConfig;

// The DEM that settles the column: one process's Engine (the default) or the grains on MPI ranks
// (solver/run/mpi/run_on_ranks.cpp). What pack_column() asks of it, each over all grains.
class PackingDem {
 public:
  virtual ~PackingDem() = default;
  virtual void run(std::uint64_t steps) = 0;
  virtual double time() const = 0;                             // [s]
  virtual double kinetic_energy() = 0;                         // translational and rotational [J]
  virtual double max_speed() = 0;                              // [m/s]
  virtual std::uint64_t grains_faster_than(double speed) = 0;  // how many move at `speed` [m/s] or faster
  virtual double total_mass() const = 0;                       // [kg]
  // packing_materials(cfg, filling) from now on.
  virtual void set_materials(bool filling) = 0;
  // Every grain's velocity and spin to zero.
  virtual void stop_grains() = 0;
  // The quench's rule: each grain moving against its force stopped (stop_grains_moving_against_their_force).
  virtual void quench_grains() = 0;
  // Every grain (one process: the engine's slot order; on ranks: id order).
  virtual ParticleStore grains() = 0;
  // The whole dynamic state, for a checkpoint (on ranks: gathered on rank 0).
  virtual EngineState state() = 0;
  // Continue from a checkpoint's state, with the fill's materials (`filling`) or the true ones.
  virtual void resume(const EngineState& state, bool filling) = 0;
};
// The DEM of a packing from its configuration and the grains on the insertion lattice (packing_engine_config,
// packing_materials(cfg, true)).
using MakePackingDem =
    std::function<std::unique_ptr<PackingDem>(const PackingConfig& cfg, ParticleStore lattice)>;

struct PackingConfig {
  double column_length = 0.0975;  // l0 (m): from the end wall x = 0 to the gate face
  double column_height = 0.049;   // h0 (m): with phi_target sets the number of grains
  double width = 0.004;           // slab width along y (m): the period, or the distance between side walls
  bool side_walls = false;        // frictional side walls at y = 0 and y = width instead of a periodic slab
  double diameter = 8e-4;         // mean grain diameter d (m)
  double size_spread = 0.0;       // diameters uniform in d (1 +- size_spread), in [0, 0.5]; 0: equal grains
  double phi_target = 0.61;       // solid fraction aimed at (paper 0.61)
  Material grain;                 // grain material
  Interaction grain_grain;        // true grain-grain interaction (restored after filling)
  Material wall;
  Interaction grain_wall;
  // The contact law's normal part while filling and settling too (MaterialSet::normal_model).
  NormalModel normal_model = NormalModel::hertz;
  double characteristic_velocity = 1.0;  // m/s, for the linear spring
  // mu (grain-grain and grain-wall) while filling: 0.1 gives phi ~ 0.61 for equal grains; fill_friction_for()
  // maps a target phi onto it.
  double fill_friction = 0.1;
  // mu_r (grain-grain and grain-wall) while filling: 0 for every target the sliding friction reaches; the
  // loosest targets need rolling resistance too (fill_friction_for()).
  double fill_rolling_friction = 0.0;
  double fill_restitution = 0.3;  // e while filling (faster settling)
  double dt = 3e-6;               // s (19% of the Rayleigh time of 0.8 mm glass, Y = 50 MPa)
  double skin = 2e-4;             // m
  double gate_thickness = 0.002;  // m
  std::uint64_t seed = 1;
  int strips = 6;                 // number of vertical colour strips over l0
  double lattice_spacing = 1.05;  // insertion lattice spacing / d (> 1 + 2 jitter)
  double jitter = 0.02;           // insertion jitter amplitude / d
  double ke_tolerance = 1e-5;     // settled when KE / (N m g d) below this
  double speed_tolerance = 5e-4;  // ... and, once mu is restored, the grains slower than this (m/s)
  // ... all but this share of them: floor(share N) grains may still move faster. 1e-5 keeps "every grain"
  // below 100 000 grains; at a million grains some grain somewhere (a sphere rolling on the floor, a
  // rattler) is always above the threshold, and the every-grain test never ended the restore of the
  // full-width paper-resolution D1 column (1 087 081 grains: 20 000 steps, every grain stopped, 4 000 more).
  double fast_grain_share = 1e-5;
  std::uint64_t rest_check_steps =
      3000;  // after settling: steps run on, gate closed, to check the column stays at rest
  std::uint64_t check_every = 1000;
  std::uint64_t max_fill_steps = 400000;
  std::uint64_t restore_steps = 20000;  // max steps of each settle with the true friction restored
  // The quench, for a column of quench_min_grains or more that the restore has not settled after quench_after
  // steps: every quench_every steps
  // each grain moving against its force is stopped (quench.hpp), for quench_steps steps; then the column
  // settles again (restore_steps at most) under the same test. The contact damping leaves the slow collective
  // modes of a large bed nearly undamped (they compress the contacts in phase, so the relative velocities at
  // the contacts are small): the full-width paper-resolution D1 column (1 087 081 grains) rings at e = 0.9
  // with a period of about 2000 steps and keeps 30 000 to 50 000 grains above speed_tolerance at its peaks,
  // and stopping every grain once only rings it again from the stored elastic energy. The quench takes a
  // grain's kinetic energy as it passes its equilibrium, so it removes those modes, and it lets a grain that
  // topples from the surface fall until it lands (stopping every grain at fixed intervals holds it balanced
  // instead, and it topples after the quench). check_every must be a multiple of quench_every.
  //
  // A smaller column that the restore has not settled after restore_steps, its energy below ke_tolerance,
  // has every grain stopped once and settles again (restore_steps at most): the fallback for a sphere rolling
  // on the floor under a void of the pile, which nothing else stops without rolling resistance (a
  // polydisperse column: a small grain at ~0.8 mm/s, w r = v). Below quench_min_grains the slow modes of the
  // bed are fast enough for the contacts to damp (the tiny presets' columns settle within 7000 steps, the
  // full-width one rings for 20 000), and every column measured in the docs packs as before the quench.
  std::uint64_t quench_min_grains = 100000;
  std::uint64_t quench_after = 4000;
  std::uint64_t quench_every = 10;
  std::uint64_t quench_steps = 6000;
  int threads = 0;
  bool verbose = false;  // progress lines (step, KE ratio) on stderr
  // Called every check_every steps with where the packing is; returning true stops the packing at once
  // (PackingResult::cancelled). Lets a run report progress and honour cancellation while it packs.
  std::function<bool(const PackingProgress& progress)> should_stop;
  // The DEM that settles the grains; empty: one process's Engine (one_process_packing_dem).
  MakePackingDem make_dem;
  // Checkpoints (packing_checkpoint.hpp), for a packing of hours that a crash, a cancel or a restart must not
  // lose. checkpoint_due is asked at every check that does not end its stage (moment check), at the end of
  // the fill and of the first settle when a second follows (stage_end), and when should_stop cancels at a
  // check that does not end its stage (cancel); when it says yes, save_checkpoint is handed one. Both
  // empty: none.
  enum class CheckpointMoment { check, stage_end, cancel };
  std::function<bool(const PackingProgress& progress, CheckpointMoment moment)> checkpoint_due;
  std::function<void(const PackingCheckpoint& checkpoint)> save_checkpoint;
  // Continue from this checkpoint instead of from the lattice (throws std::invalid_argument when its grain
  // count is not the lattice's). One process: bitwise the packing it was cut from, on any thread count. On
  // ranks: another packing of the column, the same to rounding at first (the ranks continue in the slot
  // order of a fresh decomposition, not the one the cut run had reached).
  std::shared_ptr<const PackingCheckpoint> resume_from;
};

struct PhiSample {
  double z = 0.0;    // slab centre height (m)
  double phi = 0.0;  // solid fraction of the slab (column interior in x)
};

struct PackingResult {
  ParticleStore particles;
  // Solid fraction of the column interior: 3 d from the end wall, gate, floor and surface, and with side
  // walls 3 d from them too where the slab is at least 12 d wide (else over the whole width).
  double phi = 0.0;
  // Spread of phi over the interior: the standard deviation, the lowest and the highest of the solid
  // fractions of the interior cut into boxes about 4 d long (x) and 4 d high (z), at least two each way, over
  // the interior's width.
  double phi_spread = 0.0, phi_min = 0.0, phi_max = 0.0;
  double surface_height = 0.0;     // mean of the highest grain top per 2d-wide x bin (m)
  std::vector<PhiSample> profile;  // phi per slab of thickness d in the interior
  std::uint64_t fill_steps = 0, restore_steps = 0;
  bool settled = false;
  // The column had settled (KE below tolerance) but some grain kept rolling, so every grain was stopped once
  // and the column settled again (pack_column(); restore_steps counts both settles).
  bool velocities_reset = false;
  // The restore of a large column had not settled after quench_after steps, so the column was quenched and
  // settled again (PackingConfig::quench_steps; restore_steps counts both settles, not the quench).
  bool quenched = false;
  std::uint64_t quench_steps = 0;
  bool cancelled = false;  // stopped by PackingConfig::should_stop: the grains are not a usable packing
  double final_kinetic_ratio = 0.0;  // KE / (N m g d) at the end
  double max_speed = 0.0;            // m/s at the end
  std::uint64_t fast_grains = 0;     // grains at speed_tolerance or faster at the end
  double rest_max_speed =
      0.0;  // max grain speed after rest_check_steps more steps (same engine, gate closed)
  // Continued from PackingConfig::resume_from: the steps it had done (0: packed from the lattice).
  std::uint64_t resumed_at_step = 0;
  std::uint64_t checkpoints_written = 0;
};

// Engine configuration of the filled tank (gate closed at x = l0); also used to continue from a packing.
EngineConfig packing_engine_config(const PackingConfig& cfg);
MaterialSet packing_materials(const PackingConfig& cfg, bool filling);

// The configuration by value: pack_column() drops its resume_from once the DEM holds the checkpoint's state,
// which frees the checkpoint (0.7 GB at a million grains) for the rest of the packing where the caller moved
// its last reference in.
PackingResult pack_column(PackingConfig cfg);
// One process's Engine as the packing's DEM.
std::unique_ptr<PackingDem> one_process_packing_dem(const PackingConfig& cfg, ParticleStore lattice);

// The fill frictions (sliding mu, rolling mu_r) that pack a column of equal grains (or of diameters
// d (1 +- size_spread)) to the interior solid fraction phi_target, from the calibration table in packing.cpp
// (docs/dem.md "Packing"): linear between its points, clamped to its ends. mu = 0.1 + 0.25 size_spread and
// mu_r = 0 at phi_target = 0.61.
struct FillFriction {
  double sliding = 0.1, rolling = 0.0;
};
FillFriction fill_friction_for(double phi_target, double size_spread);
// The interior solid fractions the fill reaches with the calibrated fill frictions (equal grains): a target
// outside cannot be reached within 0.01.
struct PhiRange {
  double min = 0.0, max = 0.0;
};
PhiRange reachable_phi_range();

// Solid fraction of [x0, x1] x [0, width] x [z0, z1] (exact slab fractions per axis; a sphere cut by both
// an x and a z face is counted with the product of its two fractions).
double solid_fraction(const ParticleStore& p, double x0, double x1, double z0, double z1, double width);
// The same over [x0, x1] x [y0, y1] x [z0, z1], cut in y too (a slab between side walls).
double solid_fraction(const ParticleStore& p, double x0, double x1, double y0, double y1, double z0,
                      double z1);
double surface_height(const ParticleStore& p, double x0, double x1, double bin);

// Binary packing file (positions, radii, ids, types, colours) for caching and for the LIGGGHTS writer.
void save_packing(const std::string& path, const ParticleStore& p, double density);
ParticleStore load_packing(const std::string& path);

}  // namespace grainflow::dem
