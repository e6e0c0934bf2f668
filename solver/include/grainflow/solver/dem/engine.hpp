#pragma once
// The DEM step loop: kick, drift, (rebuild), forces, kick. Deterministic: every particle sums its own
// contacts in neighbour-list order, and the only reductions are max / or (exact in any order), so results
// are bitwise identical for the same input and build, whatever the thread count.
#include <cstdint>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <vector>

#include "grainflow/api/physical_constants.hpp"
#include "grainflow/solver/dem/gate.hpp"
#include "grainflow/solver/dem/material.hpp"
#include "grainflow/solver/dem/neighbor_list.hpp"
#include "grainflow/solver/dem/pair_batch.hpp"
#include "grainflow/solver/dem/particles.hpp"
#include "grainflow/solver/dem/walls.hpp"

namespace grainflow::dem {
namespace force_loop {
struct KickDrift;  // solver/dem/force_loop/kick_drift.hpp
struct WallPass;   // solver/dem/force_loop/wall_contacts.hpp
}  // namespace force_loop

struct EngineConfig {
  double dt = 2e-6;                   // s, > 0 (ignored when dt_rayleigh_fraction > 0)
  double dt_rayleigh_fraction = 0.0;  // if > 0: dt = this x Rayleigh time of the smallest grain (e.g. 0.1)
  Vec3 gravity{0.0, 0.0, -physical_constants::gravity};  // m/s^2
  double skin = 2e-4;               // Verlet skin (m), >= 0; rebuild when a grain moved > skin/2
  int reorder_every = 20;           // spatial sort by cell every N rebuilds (0: never)
  int threads = 0;                  // OpenMP threads (0: omp_get_max_threads())
  bool limit_normal_force = false;  // LIGGGHTS limitForce: clamp tensile Fn to 0 (default off, as LIGGGHTS)
  // The cell grid's edge is at least this (m); 0: the cut-off 2 r_max + skin of the engine's own grains. A
  // run on ranks gives every rank's engine the cut-off of all grains, so that their cells, hence their slot
  // orders, are those of one rank.
  double min_cell_size = 0.0;
  // The force loop's chunks on the cell grid's x slices instead of runs of equal rows (neighbor_list.hpp,
  // chunks()): a grain's sums then come in an order fixed by the cell grid, not by the engine's grain count,
  // so engines over the same cells (a run on ranks, min_cell_size) sum a grain shared with another engine
  // alike. Off: the one-process engine's order.
  bool chunks_on_cell_slices = false;
  // A spatial sort orders the grains of one cell by permanent id (CellGrid::sorted_order): the order after a
  // reorder then depends on the grains' cells and ids only. A run on ranks sets it, so that a rank that keeps
  // its grains through a migration and appends the ones it receives (exchange_grains) holds them in the
  // order of one rank. Off: a stable sort of the current order (the one-process engine's).
  bool reorder_ids_within_cells = false;
  TankConfig tank;
  GateConfig gate;
};

// A grain that left the domain (or whose state became non-finite).
struct LostParticleEvent {
  std::uint32_t id = 0;
  Vec3 position;
  double time = 0.0;
  std::string cause;
  std::string message() const;
};

class ParticleLostError : public std::runtime_error {
 public:
  explicit ParticleLostError(const LostParticleEvent& e) : std::runtime_error(e.message()), event_(e) {}
  const LostParticleEvent& event() const { return event_; }

 private:
  LostParticleEvent event_;
};

// Pre-flight diagnostics: errors make the run impossible, warnings are risky settings.
struct Preflight {
  std::vector<std::string> errors;
  std::vector<std::string> warnings;
  double rayleigh_time = 0.0;  // of the smallest grain (s)
  double dt_fraction = 0.0;    // dt / rayleigh_time
};

// Rayleigh time pi r sqrt(rho/G) / (0.1631 nu + 0.8766), G = Y / (2(1+nu))  (Li et al. 2005)
double rayleigh_time(double radius, const Material& m);
Preflight preflight(const EngineConfig& cfg, const MaterialSet& mats, const ParticleStore& p);
// The configuration with dt resolved from dt_rayleigh_fraction (if set); throws std::invalid_argument when
// the fraction is set but no grain exists or materials are invalid.
EngineConfig resolve_time_step(EngineConfig cfg, const MaterialSet& mats, const ParticleStore& p);

struct EngineStats {
  std::uint64_t steps = 0;
  std::uint64_t rebuilds = 0;
  std::uint64_t reorders = 0;
  double max_overlap_ratio = 0.0;  // max dn / d seen so far (warning when > 1%)
};

struct EngineState;  // engine_state.hpp

// A touching contact between the grains of permanent ids a < b, its history seen from a (as the half list
// keeps it in the row of a).
struct ContactRecord {
  std::uint32_t a = 0, b = 0;
  ContactHistory history;
};

class Engine {
 public:
  // Validates (throws std::invalid_argument with every error of preflight()) and builds the first list;
  // `ghost_by_slot` (one flag per grain, or empty) as set_ghost_grains() before that build.
  Engine(const EngineConfig& cfg, const MaterialSet& mats, ParticleStore particles,
         std::vector<std::uint8_t> ghost_by_slot = {});
  // An engine resumed from `state` without the first list build and force evaluation of the constructor
  // above: the state's grains, histories, forces and dt (cfg's dt and dt_rayleigh_fraction are replaced by
  // the state's dt), restore_state()'s checks. A state whose list is not a real Verlet list (only the pairs
  // that carry a history, e.g. a rank's grains after a migration, parallel::DistributedDem) must ask for a
  // rebuild (force_rebuild): the histories are then carried into the new list by permanent id.
  Engine(const EngineConfig& cfg, const MaterialSet& mats, const EngineState& state);

  void step();
  // Throws ParticleLostError when a grain leaves the domain; the force arrays may then hold the next step's
  // starting values (body forces) instead of the last evaluation's.
  void run(std::uint64_t steps);

  double time() const { return time_; }
  const ParticleStore& particles() const { return p_; }
  ParticleStore& particles() { return p_; }  // e.g. external (fluid) force; positions only via set_state
  const EngineConfig& config() const { return cfg_; }
  const EngineStats& stats() const { return stats_; }
  const Preflight& preflight_report() const { return preflight_; }
  std::vector<std::string> warnings() const;
  const NeighborList& neighbors() const { return nl_; }
  // Contact history of grain `id` with the plane `plane` (tank_planes order) or the gate (plane = planes);
  // roll = 0 while no rolling history is kept.
  ContactHistory wall_history(std::uint32_t id, std::size_t plane) const;
  // The same by slot (the bulk form, e.g. for sending grains to another rank).
  ContactHistory wall_history_at(std::size_t slot, std::size_t plane) const {
    return combine_history(wall_history_view(), slot * wall_slots_ + plane);
  }
  std::size_t wall_slots() const { return wall_slots_; }

  // Replace materials (e.g. reduced friction while filling, then restore mu). Histories are kept.
  void set_materials(const MaterialSet& mats);
  void set_gate(const GateConfig& gate);
  void set_time(double t) { time_ = t; }
  // Forces a rebuild (and reorder) on the next step, e.g. after editing positions.
  void invalidate_neighbors() { force_rebuild_ = true; }
  // The grains that are another process's copies (the ghosts of a run on ranks, parallel::DistributedDem):
  // one flag per slot, or none (empty). From the next list build on, the list leaves out the pairs of two
  // ghosts: only ghosts feel their forces, so a ghost's force here is then incomplete, and its owner's
  // replaces it. The flags follow their grains through reorders; a new state clears them.
  void set_ghost_grains(std::vector<std::uint8_t> by_slot);
  const std::vector<std::uint8_t>& ghost_grains() const { return ghost_; }
  // The permutation of the last spatial sort (stats().reorders counts them): slot k took the grain of slot
  // order[k] before it. Lets a caller that keeps per-slot data follow a reorder without a search by id.
  const std::vector<std::uint32_t>& last_reorder() const { return last_reorder_; }
  // A rank's grains changed in place at a migration (parallel::DistributedDem), instead of through a new
  // state (replace_state), so that what a rank keeps is not copied out and back (grain_exchange.cpp):
  // - the grains flagged in `keep` (one flag per slot) stay, in their slots' order; those of `received`
  //   follow, with their wall histories (`received_wall`, wall_slots() per grain), except that a received
  //   grain whose id a kept slot holds overwrites that slot (its owner's record replacing a copy);
  // - the list's touching entries between two kept grains keep their histories where `pairs_from` (one flag
  //   per slot, or empty: every entry) flags one of the two; `contacts` add the pairs the list did not hold,
  //   by id (a contact naming a grain not held here is ignored);
  // - the ghost flags are cleared (set_ghost_grains), and the next step rebuilds the list with a reorder,
  //   carrying the histories by id as after replace_state().
  // Throws std::invalid_argument for flags or wall histories that do not match the grains, or a grain
  // received twice.
  void exchange_grains(const std::vector<std::uint8_t>& keep, const std::vector<std::uint8_t>& pairs_from,
                       const ParticleStore& received, const std::vector<ContactHistory>& received_wall,
                       const std::vector<ContactRecord>& contacts);

  // Restart (engine_state.hpp, docs/dem.md "Restart"): the whole dynamic state, and its restoration into an
  // engine built with the same configuration, materials and grains (throws std::invalid_argument naming
  // what does not fit). The steps after a restore are bitwise those the saved engine would have taken.
  EngineState capture_state() const;
  void restore_state(const EngineState& state);
  void save_state(std::ostream& out) const;  // the binary format of engine_state.hpp
  void restore_state(std::istream& in);      // throws StateFormatError for a truncated or foreign file
  // Another set of grains for this engine, from a state of the same configuration, materials and dt but of
  // any size (e.g. a rank's grains after a migration, parallel::DistributedDem): what restore_state() sets,
  // and the cell grid for the state's largest radius. The engine's arrays keep their capacity, so a state
  // of about the same size costs no new memory. Throws std::invalid_argument as restore_state().
  void replace_state(const EngineState& state);

  // Diagnostics (fixed-order block sums: identical for any thread count).
  double kinetic_energy() const;  // translational + rotational (J)
  double max_speed() const;
  // How many grains move at `speed` or faster (m/s).
  std::size_t grains_faster_than(double speed) const;
  Vec3 momentum() const;
  std::size_t memory_bytes() const;

 private:
  // What both constructors set up from cfg_, mats_ and p_: the pre-flight checks (throwing their errors),
  // the pair table, the walls and their (zero) histories, the cell grid; throws ParticleLostError for a grain
  // outside the domain.
  void set_up();
  // restore_state() after its checks: every array from the state.
  void apply_state(const EngineState& state);
  void rebuild(bool reorder);
  // One step is kick_drift(), finish_step() (rebuild if due, forces), then the closing kick: run(). Within
  // run(), finish_step(true) also does the closing kick and the next step's kick and drift, chunk by chunk
  // inside the force loop.
  void kick_drift();
  void end_drift(double max_d2, unsigned lost);  // time, lost-grain check and displacement after a drift
  void finish_step(bool drift_next);
  void compute_forces();
  void compute_forces(bool drift_next, double& max_d2, unsigned& lost);
  // The force loop's schedule over its passes (force_schedule.cpp, solver/dem/force_loop/).
  template <class Normal, bool kRolling, bool kPeriodic>
  void compute_forces_impl(bool drift_next, double& max_d2, unsigned& lost);
  force_loop::KickDrift kick_drift_pass();
  force_loop::WallPass wall_pass();
  void check_domain();
  int threads() const;
  // Allocates the rolling histories (pairs and walls, zero-filled) once rolling friction is first on; they
  // are kept from then on, so that switching it off again keeps the stored torques as before.
  void enable_rolling_history();

  EngineConfig cfg_;
  MaterialSet mats_;
  PairTable table_;
  ParticleStore p_;
  Gate gate_;
  std::vector<PlaneWall> planes_;
  CellGrid grid_;
  NeighborList nl_;
  std::vector<double> x0_, y0_, z0_;      // positions at the last build
  std::vector<ShearHistory> wall_shear_;  // wall_slots_ per particle: planes..., gate
  std::vector<RollHistory> wall_roll_;    // the same layout; empty until enable_rolling_history()
  HistoryView wall_history_view() const {
    return {wall_shear_.data(), wall_roll_.empty() ? nullptr : wall_roll_.data()};
  }
  HistoryArrays wall_history_arrays() {
    return {wall_shear_.data(), wall_roll_.empty() ? nullptr : wall_roll_.data()};
  }
  std::size_t wall_slots_ = 0;
  // One byte per grain: bit s set where wall slot s may hold a non-zero history (clear: it holds zero). The
  // force loop reads a slot's history only where its bit is set, not the 4-6 slots of 24-48 B of every
  // grain every step. A set bit is always safe (the slot is then tested as before).
  std::vector<std::uint8_t> wall_held_;
  std::vector<std::uint8_t> wall_near_;  // the force loop's scratch: grains that need the wall law this step
  void mark_held_walls();                // recomputes wall_held_ from the histories (after a restore)
  std::vector<std::uint8_t> ghost_;      // set_ghost_grains(): a flag per slot, or empty
  std::vector<std::uint32_t> last_reorder_;  // last_reorder()
  std::vector<PairBatch> batches_;        // one per OpenMP thread: the force loop's scratch (pair_batch.hpp)
  std::vector<std::size_t> chunk_split_;  // the force loop's cut of a pass's chunks among the threads
  double time_ = 0.0;
  double max_displacement_sq_ = 0.0;  // since the last build, from the last kick_drift()
  bool force_rebuild_ = false;
  bool body_forces_set_ = false;  // the fused drift has set the next evaluation's F = m g + external, T = 0
  bool compute_forces_setup_ = false;  // setup evaluation: no shear update (LIGGGHTS setupflag)
  bool rolling_ = false;
  Preflight preflight_;
  EngineStats stats_;
  std::uint64_t builds_since_reorder_ = 0;
};

}  // namespace grainflow::dem
