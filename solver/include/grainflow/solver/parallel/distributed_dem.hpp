#pragma once
// The DEM on MPI ranks (docs/parallel.md, "The grains on ranks"): the tank cut into px × py boxes
// (dem::DomainCuts, x and y; z never), one per rank, each rank running a dem::Engine over the grains it owns
// and the ghosts it needs.
//
// - Ghosts: every grain within the ghost width G = 2 r_max + skin (in x and in y, periodic y by its nearest
//   image) of another box is a ghost there. Forces on a pair of an owned grain and a ghost are computed on
//   both sides (no reverse communication: the ghost's own force on its copy is not used); after every step
//   each owner sends its ghosts' state (position, velocity, angular velocity, force, torque: 15 values) to
//   the ranks that hold them, which overwrite their copies. The next step's kick and drift of a ghost then
//   use its owner's force, so a ghost's position after the drift is its owner's. The pairs of two ghosts
//   are left out of the rank's list (DistributedDemOptions::ghost_pairs_left_out): they act on ghosts only.
// - Migration (at the list rebuilds): when any owned grain may, after the next drift, have moved skin / 2
//   from where it was at the last migration (max |displacement| + dt max |v| + dt² max |F| / m, the maxima
//   over all grains of all ranks), the grains are redistributed before that step: every grain goes to the box
//   its position falls in, with its wall histories, and every touching contact goes with its two grains, its
//   history taken from the owner of the lower id (the one rank where the pair has been in the list since the
//   contact began). Only what a rank lacked moves (DistributedDemOptions::migration_in_place,
//   distributed_migration.cpp): each rank keeps in its engine the grains it still holds and adds the ones it
//   receives (dem::Engine::exchange_grains), its first step rebuilding the list with the histories carried
//   by id. Ghosts are re-selected at the same time. Between migrations no grain moves more than skin / 2, so
//   every grain within contact distance of an owned grain is in the rank's engine (G − 2 · skin / 2 =
//   2 r_max).
// - Load balance: at every `recut_every`-th migration the cut planes are re-placed at the weighted quantiles
//   of the grains' work (1 + the entries of the grain's list row), to within a sixteenth of the ghost width:
//   dem::histogram_cuts of the work binned along x and y, the bins summed over the ranks. A coupled run
//   instead fixes the cuts on the fluid boxes' faces (DistributedDemOptions::fixed_cuts_x/y) and moves them
//   with the boxes (set_fixed_cuts). The imbalance (max / mean of the ranks' work) is measured at each
//   migration over the grains each rank owned during the period that ends.
// - Rank of box (ix, iy): ix py + iy, the fluid's Cartesian order (cartesian_decomposition.hpp).
//
// Determinism: for a fixed rank grid and thread count the run is bitwise reproducible (the exchanges are
// ordered by rank and id). Across rank counts it is bitwise the same too: every engine holds its grains in
// the global (cell, id) order and cuts its force loop on the cell grid's slices, so a grain's contact terms
// are added in the same order on any rank count (DistributedDemOptions::chunks_on_cell_slices). The
// one-process dem::Engine sums in another order; docs/parallel.md states the measured agreement with it.
#include <mpi.h>

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "grainflow/solver/dem/domain_cuts.hpp"
#include "grainflow/solver/dem/engine.hpp"
#include "grainflow/solver/dem/engine_state.hpp"
#include "grainflow/solver/parallel/grain_transfer.hpp"

namespace grainflow::parallel {

struct DistributedDemOptions {
  int px = 0, py = 0;   // boxes along x and y; 0, 0: chosen from the rank count (least cut area)
  int recut_every = 1;  // re-place the cuts at every n-th migration (0: keep the first cuts)
  // Fixed cut planes (x: 0 = x[0] < ... < x[px] = tank length; y likewise over the width), kept for the whole
  // run: the boxes of the fluid grid in a coupled run (the grains and the cells then share the cuts). Empty:
  // the cuts follow the work (above). px, py and recut_every are then ignored.
  std::vector<double> fixed_cuts_x, fixed_cuts_y;
  // Every grain carries the held force (dem::ParticleStore::enable_held_force) from the start, whether or
  // not the grains given to the constructor do: the coupling's drag and pressure forces, set per owned grain
  // between runs and migrating with it.
  bool held_force = false;
  // Every rank's engine cuts its force loop on the cell grid's x slices (dem::EngineConfig
  // ::chunks_on_cell_slices): a grain's sums are then in the same order on any rank count, and a run is
  // bitwise the same as on one rank. false: runs of equal rows, the one-process engine's cut (the benchmark
  // measures the slices' cost against it).
  bool chunks_on_cell_slices = true;
  // Every rank's list leaves out the pairs of two ghosts (dem::Engine::set_ghost_grains), whose forces act on
  // ghosts only, and a ghost's force is its owner's. Their histories are never needed: a migration takes
  // every contact's history from the owner of its lower id, where the pair is in the list. An owned grain's
  // sums are unchanged, so the run is bitwise the same either way. false: those pairs are evaluated too (the
  // benchmark measures what leaving them out saves).
  bool ghost_pairs_left_out = true;
  // A migration changes each rank's engine in place (dem::Engine::exchange_grains): a rank keeps the grains
  // it still holds, and receives only the grains it did not hold (and, from the old owner, the record of a
  // grain it comes to own), and the touching contacts its list did not hold. The run is bitwise the same as
  // with false: every grain goes to every rank where it belongs, with its histories, and each rank rebuilds
  // its list from them (the benchmark measures what moving only the changes saves).
  bool migration_in_place = true;
  // The cuts that follow the work are placed per slab (dem::per_slab_cuts): the x planes at the quantiles of
  // the work along x, then each x slab's own y planes at the quantiles of its grains' work along y. A brick
  // (false) shares the y planes between the slabs; it cannot follow a column that is deeper behind than at
  // its front, and leaves 1.046 max / mean work on 8 x 8 boxes where the slabs' own planes leave 1.008
  // (docs/scaling.md, "The work imbalance"). Fixed cuts are always a brick (the fluid grid's boxes).
  bool cuts_per_slab = true;
};

struct DistributedDemStats {
  std::uint64_t steps = 0;
  std::uint64_t migrations = 0;  // redistributions of the grains (the first one included)
  std::uint64_t recuts = 0;
  double imbalance = 1.0;        // max / mean work of the ranks over the period ending at the last migration
  double worst_imbalance = 1.0;  // the largest such value so far, and the time it was measured
  double worst_imbalance_time = 0.0;
  std::uint64_t ghost_values_sent = 0;  // doubles this rank sent in the per-step ghost updates, in total
  double migration_s = 0.0;             // wall time this rank spent in migrations (re-cuts included)
  double exchange_s = 0.0;  // wall time in the per-step ghost updates and the step's reduction (with the
                            // pass over the owned grains that computes its maxima)
  double compute_s = 0.0;   // wall time in this rank's engine steps (list builds included)
  std::uint64_t migration_grains_sent = 0;  // grain records this rank sent in migrations, in total
};

class DistributedDem {
 public:
  // Collective over comm (px py = its size). `grains` is read on rank 0 only (the others pass an empty
  // store): grains without contact history (a fresh packing); the first forces are evaluated as by the
  // one-process engine's constructor. Throws std::invalid_argument (on every rank) for a rank grid that does
  // not fit the tank or settings the engine refuses.
  DistributedDem(MPI_Comm comm, const dem::EngineConfig& cfg, const dem::MaterialSet& mats,
                 const dem::ParticleStore& grains, const DistributedDemOptions& opt = {});
  // From one engine state on rank 0 (a checkpoint, gather_state() of a run on any rank count, or a
  // one-process engine's capture_state()): grains, forces and contact and wall histories kept.
  DistributedDem(MPI_Comm comm, const dem::EngineConfig& cfg, const dem::MaterialSet& mats,
                 const dem::EngineState& state, const DistributedDemOptions& opt = {});
  ~DistributedDem();
  DistributedDem(const DistributedDem&) = delete;
  DistributedDem& operator=(const DistributedDem&) = delete;

  // Collective. Throws dem::ParticleLostError on every rank when a grain leaves the domain on any.
  void run(std::uint64_t steps);

  double time() const { return time_; }
  double dt() const { return cfg_.dt; }
  int rank() const { return rank_; }
  int ranks() const { return size_; }
  int px() const { return cuts_.px(); }
  int py() const { return cuts_.py(); }
  double ghost_width() const { return ghost_width_; }
  const dem::DomainCuts& cuts() const { return cuts_; }
  const DistributedDemStats& stats() const { return stats_; }
  std::size_t owned() const { return owned_ids_.size(); }
  std::size_t ghosts() const;
  // This rank's engine (null while it holds no grain): its owned grains and its ghosts.
  const dem::Engine* local_engine() const { return engine_.get(); }
  // The same for a caller that sets the owned grains' held forces between two run() calls (the coupling on
  // ranks); positions, velocities and the grain count are the engine's own.
  dem::Engine* local_engine() { return engine_.get(); }
  // The engine slots of the owned grains (in id order), valid until the next run().
  const std::vector<std::uint32_t>& owned_slots() const { return owned_slot_; }

  // The owned grains of every rank, in id order, on rank 0 (an empty store elsewhere). Collective. The
  // second form refills `out`, reusing its memory (an output's gather at 1M grains is mostly first-touch
  // page faults otherwise; docs/parallel.md).
  dem::ParticleStore gather_grains() const;
  void gather_grains(dem::ParticleStore& out) const;
  // The whole run as one engine state on rank 0 (empty elsewhere): the grains in id order, their wall
  // histories and touching contacts, a rebuild due (grain_transfer.hpp). A one-process engine resumes it
  // with dem::Engine(cfg, mats, state), a run on any number of ranks with the constructor above. Collective.
  dem::EngineState gather_state() const;
  // Over all grains, the ranks' partial sums added in rank order (identical on every rank). Collective.
  double kinetic_energy() const;
  dem::Vec3 momentum() const;
  // The largest grain speed over all ranks (exact in any order). Collective.
  double max_speed() const;
  // How many grains, over all ranks, move at `speed` or faster (m/s). Collective.
  std::uint64_t grains_faster_than(double speed) const;
  // Max / mean over the ranks of the work (1 + list entries per grain, dem::grain_work) of the grains each
  // owns now. Collective.
  double work_imbalance() const;
  // Cuts whose boxes would hold equal shares of the owned grains' work now (balanced_cuts_over_ranks), every
  // box at least max(min_width, ghost width) wide and every plane on a multiple of snap (when > 0); a brick,
  // or per slab; the same on every rank. Collective.
  dem::DomainCuts balanced_cuts_now(double min_width, double snap, bool per_slab = false) const;
  // A run on fixed cuts (DistributedDemOptions::fixed_cuts_x/y) moves them: the planes from now on, the
  // grains redistributed at once (a migration). Collective; throws std::invalid_argument for planes that do
  // not fit (as the constructor) and std::logic_error on cuts that follow the work.
  void set_fixed_cuts(std::vector<double> x, std::vector<double> y);
  // The grains' materials from now on (every rank calls it with the same set; no communication).
  void set_materials(const dem::MaterialSet& mats);
  // Every grain at rest: the velocities and spins of this rank's grains, owned and ghosts, set to zero
  // (every rank calls it; no communication).
  void stop_grains();
  // The packing's quench: dem::stop_grains_moving_against_their_force on this rank's grains, owned and
  // ghosts (every rank calls it; no communication). A ghost holds its owner's velocity and force after each
  // step (exchange_ghosts), so it is stopped where its owner is.
  void quench_grains();

 private:
  void join(MPI_Comm comm);  // comm_ (a duplicate of comm), rank_, size_
  bool fixed_cuts() const;
  void use_fixed_cuts();  // cuts_ and cut_opt_ from the options' fixed planes, checked
  void set_up(const dem::EngineConfig& cfg, const dem::MaterialSet& mats, const dem::ParticleStore* root);
  void owned_set(GrainSet& out) const;  // the owned grains and the contacts this rank sends
  // Sends `owned` (this rank's grains and the contacts whose lower id it owns; `positions` holds every grain
  // this rank has, for a contact partner it does not own) to the new owners and ghost holders, and resumes
  // this rank's engine from what it receives. Collective.
  void distribute(const GrainSet& owned, const dem::ParticleStore& positions, bool fresh);
  // The migration in place (DistributedDemOptions::migration_in_place, distributed_migration.cpp): each rank
  // sends only what a rank did not hold, and changes its engine with dem::Engine::exchange_grains.
  // Collective.
  void migrate_in_place();
  // From this rank's grains after a migration (`held`: every grain it holds, in any order): the owned ids,
  // the ghost plans and the positions of this migration.
  void plan_ghosts(const dem::ParticleStore& held);
  // After the engine took its new grains: its slots and ghost flags, the cuts held, the counters.
  void finish_migration(bool fresh);
  void migrate();
  void recut(const std::vector<double>& xyw);  // x, y, id, work of every owned grain
  // dem::histogram_cuts of every rank's xyw under `opt`: the work binned along x and y in bins of a
  // sixteenth of the ghost width, the bins summed over the ranks (one MPI_Allreduce). Per slab, then
  // dem::per_slab_cuts: each x slab's work binned along y, summed over the ranks (a second MPI_Allreduce).
  // Collective.
  dem::DomainCuts balanced_cuts_over_ranks(const std::vector<double>& xyw, const dem::DomainCutOptions& opt,
                                           bool per_slab) const;
  void measure_imbalance(const std::vector<double>& owned_work);
  std::vector<double> owned_work() const;
  void destinations(double x, double y, std::vector<int>& out) const;  // owner first, then ghost ranks
  // The same under other cuts (those of the last migration).
  void destinations(const dem::DomainCuts& cuts, double x, double y, std::vector<int>& out) const;
  // The engine slots of the owned grains, the ghost plans' grains and the migration's positions, after a
  // new set of grains (by id) or a reorder (by its permutation). Returns whether anything was remapped.
  bool map_slots();
  void exchange_ghosts();
  // Over the owned grains: max |x - x_migration|^2, max |v|^2, max (|F| / m)^2.
  std::array<double, 3> motion_maxima() const;
  int engine_threads() const;  // the engine's OpenMP threads

  MPI_Comm comm_ = MPI_COMM_NULL;
  int rank_ = 0, size_ = 1;
  dem::EngineConfig cfg_;
  dem::MaterialSet mats_;
  DistributedDemOptions opt_;
  dem::DomainCutOptions cut_opt_;
  dem::DomainCuts cuts_;
  dem::DomainCuts held_cuts_;  // the cuts of the last migration: the ghost plans follow them until the next
  double ghost_width_ = 0.0;
  bool held_ = false;
  std::size_t wall_slots_ = 0;
  double time_ = 0.0;
  dem::GateConfig gate_;
  std::unique_ptr<dem::Engine> engine_;
  std::vector<std::uint32_t> owned_ids_;  // sorted
  std::vector<std::uint32_t> local_ids_;  // this rank's grains (owned and ghosts), sorted
  std::vector<double> xm_, ym_, zm_;      // their positions at the last migration, local_ids_ order
  std::vector<double> xm_slot_, ym_slot_, zm_slot_;  // the same per engine slot
  std::vector<std::uint8_t> owned_mask_;             // per engine slot: 1 for an owned grain
  std::vector<std::uint32_t> owned_slot_;
  struct Partner {
    int rank = 0;
    std::vector<std::uint32_t> ids;    // sorted
    std::vector<std::uint32_t> slots;  // engine slot of ids[k]
    std::vector<double> buffer;
  };
  std::vector<Partner> send_, recv_;
  // The migration's buffers, kept between migrations: their memory is reused, not faulted in again. The
  // gathers (outputs and checkpoints) use the same ones, never while a migration does: the owned set, this
  // rank's records (send) and all ranks' records on rank 0 (receive).
  std::vector<std::vector<std::uint32_t>> grains_to_, contacts_to_;  // per rank: owned indices, contacts
  mutable std::vector<double> send_buffer_, recv_buffer_;
  mutable GrainSet owned_buffer_;
  GrainSet local_;
  dem::EngineState state_;
  std::uint64_t reorders_seen_ = ~std::uint64_t{0};  // the engine's reorders the slot maps follow (~0: none)
  std::uint64_t migrations_since_recut_ = 0;
  bool migrate_next_ = false;
  std::uint64_t steps_at_migration_ = 0;  // stats_.steps at the last migration
  DistributedDemStats stats_;
};

}  // namespace grainflow::parallel
