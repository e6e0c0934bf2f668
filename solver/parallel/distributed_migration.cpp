// DistributedDem::migrate_in_place (distributed_dem.hpp, DistributedDemOptions::migration_in_place): a
// migration that moves only what changes hands.
//
// Every rank computes, for every grain it holds (owned or ghost), the ranks that held it after the last
// migration (its position then, the cuts then: the very computation that made the ghost plans) and the ranks
// that hold it now (its position now, the cuts now; a ghost's position is its owner's after every step).
// - A rank keeps the grains it still holds, in its engine, with their wall and pair histories.
// - The old owner of a grain sends its record (wall histories included) to every new holder that did not
//   hold it, and to its new owner when the owner changes (the owner's record replaces the ghost copy: its
//   held force values are the owner's alone).
// - The old owner of a contact's lower id (the one rank whose list holds every touching pair of that grain)
//   sends the contact to every new holder of both grains whose list did not hold the pair and will: one that
//   did not hold both grains, or held both as ghosts (the pairs of two ghosts are not in a rank's list, or,
//   where they are evaluated, not carried: dem::Engine::exchange_grains keeps only the pairs with a grain the
//   rank owned), and, with the pairs of two ghosts left out, that comes to own one of the two.
// The rank's list then held a touching pair exactly when it holds it now and did not receive it, so every
// touching pair of the new engine has one history, the one a full migration would give it. Each engine
// rebuilds its list at its next step, its grains reordered by cell and id (EngineConfig
// ::reorder_ids_within_cells), as after a full migration.
#include <algorithm>
#include <cstdint>
#include <vector>

#include "grainflow/solver/parallel/distributed_dem.hpp"

namespace grainflow::parallel {

namespace {
bool holds(const std::vector<int>& d, std::uint32_t begin, std::uint32_t end, int r) {
  return std::find(d.begin() + begin, d.begin() + end, r) != d.begin() + end;
}
}  // namespace

void DistributedDem::migrate_in_place() {
  const auto R = static_cast<std::size_t>(size_);
  const std::size_t n = engine_ ? engine_->particles().size() : 0;
  // The holders of slot s (owner first) after the last migration, old_d[old_at[s], old_at[s + 1]), and now,
  // new_d[new_at[s], new_at[s + 1]).
  std::vector<int> old_d, new_d, d;
  std::vector<std::uint32_t> old_at(n + 1, 0), new_at(n + 1, 0);
  std::vector<std::uint8_t> keep(n, 0);
  old_d.reserve(n + n / 4);
  new_d.reserve(n + n / 4);
  const dem::ParticleStore empty;
  const dem::ParticleStore& p = engine_ ? engine_->particles() : empty;
  for (std::size_t s = 0; s < n; ++s) {
    destinations(held_cuts_, xm_slot_[s], ym_slot_[s], d);
    old_d.insert(old_d.end(), d.begin(), d.end());
    old_at[s + 1] = static_cast<std::uint32_t>(old_d.size());
    destinations(p.x[s], p.y[s], d);
    new_d.insert(new_d.end(), d.begin(), d.end());
    new_at[s + 1] = static_cast<std::uint32_t>(new_d.size());
    keep[s] = std::find(d.begin(), d.end(), rank_) != d.end() ? 1 : 0;
  }
  // The grains this rank owned that go where they were not, or to a new owner.
  grains_to_.resize(R);
  for (auto& g : grains_to_) g.clear();
  for (std::size_t s = 0; s < n; ++s) {
    if (!owned_mask_[s]) continue;
    for (std::uint32_t k = new_at[s]; k < new_at[s + 1]; ++k) {
      const int q = new_d[k];
      if (q == rank_) continue;
      if (k == new_at[s] || !holds(old_d, old_at[s], old_at[s + 1], q))
        grains_to_[static_cast<std::size_t>(q)].push_back(static_cast<std::uint32_t>(s));
    }
  }
  // The touching contacts whose lower id this rank owned, to the new holders of both grains that lacked them.
  std::vector<std::vector<ContactRecord>> contacts_out(R);
  if (engine_) {
    const dem::NeighborList& nl = engine_->neighbors();
    for (std::size_t i = 0; i < nl.rows(); ++i)
      for (std::uint32_t e = nl.begin(i); e < nl.end(i); ++e) {
        if (nl.history_empty(e)) continue;
        const std::uint32_t j = nl.neighbor(e);
        const bool row_lower = p.id[i] < p.id[j];
        const std::size_t a = row_lower ? i : j, b = row_lower ? j : i;
        if (!owned_mask_[a]) continue;
        for (std::uint32_t k = new_at[a]; k < new_at[a + 1]; ++k) {
          const int q = new_d[k];
          if (q == rank_ || !holds(new_d, new_at[b], new_at[b + 1], q)) continue;
          // A pair of two ghosts on q is not in q's list (ghost_pairs_left_out): q needs it only where it
          // comes to own one of the two.
          if (opt_.ghost_pairs_left_out && new_d[new_at[a]] != q && new_d[new_at[b]] != q) continue;
          // q's list held the pair when q held both grains and owned b (a was this rank's).
          const bool had = holds(old_d, old_at[a], old_at[a + 1], q) &&
                           holds(old_d, old_at[b], old_at[b + 1], q) && old_d[old_at[b]] == q;
          if (had) continue;
          contacts_out[static_cast<std::size_t>(q)].push_back(
              row_lower ? ContactRecord{p.id[i], p.id[j], nl.history(e)}
                        : ContactRecord{p.id[j], p.id[i], negated(nl.history(e))});
        }
      }
  }
  // One block per rank: grain count, grain records, contact count, contact records.
  std::vector<double>& send = send_buffer_;
  send.clear();
  std::vector<int> send_counts(R, 0);
  std::vector<dem::ContactHistory> wall(wall_slots_);
  for (std::size_t r = 0; r < R; ++r) {
    const std::size_t before = send.size();
    send.push_back(static_cast<double>(grains_to_[r].size()));
    for (const std::uint32_t s : grains_to_[r]) {
      for (std::size_t w = 0; w < wall_slots_; ++w) {
        const dem::ContactHistory h = engine_->wall_history_at(s, w);
        wall[w] = h.empty() ? dem::ContactHistory{} : h;  // as a record reads it
      }
      append_grain(p, s, wall.data(), wall_slots_, send);
    }
    send.push_back(static_cast<double>(contacts_out[r].size()));
    for (const ContactRecord& c : contacts_out[r]) append_contact(c, send);
    send_counts[r] = static_cast<int>(send.size() - before);
    stats_.migration_grains_sent += grains_to_[r].size();
  }
  std::vector<int> recv_counts(R);
  MPI_Alltoall(send_counts.data(), 1, MPI_INT, recv_counts.data(), 1, MPI_INT, comm_);
  std::vector<int> send_displs(R, 0), recv_displs(R, 0);
  int recv_total = recv_counts[0];
  for (std::size_t r = 1; r < R; ++r) {
    send_displs[r] = send_displs[r - 1] + send_counts[r - 1];
    recv_displs[r] = recv_displs[r - 1] + recv_counts[r - 1];
    recv_total += recv_counts[r];
  }
  std::vector<double>& recv = recv_buffer_;
  recv.resize(static_cast<std::size_t>(recv_total));
  MPI_Alltoallv(send.data(), send_counts.data(), send_displs.data(), MPI_DOUBLE, recv.data(),
                recv_counts.data(), recv_displs.data(), MPI_DOUBLE, comm_);
  GrainSet& in = local_;
  clear_grains(in);
  in.wall_slots = wall_slots_;
  if (held_ && !in.grains.held_force_enabled()) in.grains.enable_held_force();
  for (std::size_t r = 0; r < R; ++r)
    if (recv_counts[r] > 0) read_grain_block(recv.data() + recv_displs[r], in);

  const auto kept = static_cast<std::size_t>(std::count(keep.begin(), keep.end(), std::uint8_t{1}));
  if (kept + in.grains.size() == 0) {
    engine_.reset();
  } else if (engine_) {
    engine_->exchange_grains(keep, owned_mask_, in.grains, in.wall, in.contacts);
  } else {
    dem::EngineState clock;
    clock.gate = gate_;
    clock.time = time_;
    clock.dt = cfg_.dt;
    fill_engine_state(in, clock, state_);
    engine_ = std::make_unique<dem::Engine>(cfg_, mats_, state_);
  }
  plan_ghosts(engine_ ? engine_->particles() : empty);
  finish_migration(false);
}

}  // namespace grainflow::parallel
