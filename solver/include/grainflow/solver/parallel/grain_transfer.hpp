#pragma once
// What moves between ranks when grains change hands (parallel::DistributedDem): a grain's record (every
// array of dem::ParticleStore and its wall histories) and a contact's record (the two permanent ids and the
// pair's history), packed as doubles; and the engine state a rank resumes from after receiving them. No MPI
// here: the records are plain buffers, testable on one process.
//
// Grain record: x y z, vx vy vz, wx wy wz, fx fy fz, tx ty tz, ex ey ez, radius, mass, 1/m, 1/I, id, type,
// colour (25 values; the integers are exact in a double), then the seven held-force values (beta, u_ref,
// impulse) where the store keeps them, then a bit mask of the wall slots that hold a history and those
// histories (dem::kContactHistoryValues each): most grains touch no wall, so a record is 26 values, not the
// 62 of all six slots.
// Contact record: id a, id b (a < b), the history seen from a (its tangential spring and rolling torque as
// the half neighbour list stores it in a's row; negated when seen from b).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "grainflow/solver/dem/contact_history.hpp"
#include "grainflow/solver/dem/engine.hpp"
#include "grainflow/solver/dem/engine_state.hpp"
#include "grainflow/solver/dem/particles.hpp"

namespace grainflow::parallel {

// A touching contact between grains a < b (permanent ids), its history seen from a.
using ContactRecord = dem::ContactRecord;

// Grains with their wall histories (wall_slots per grain, in grain order) and contact histories.
struct GrainSet {
  dem::ParticleStore grains;
  std::vector<dem::ContactHistory> wall;
  std::size_t wall_slots = 0;
  std::vector<ContactRecord> contacts;
};

inline constexpr std::size_t kGrainValues = 25;
inline constexpr std::size_t kHeldValues = 7;
inline constexpr std::size_t kContactValues = 2 + dem::kContactHistoryValues;

// The size of a record whose grain has `walls_touched` wall slots with a history.
std::size_t grain_record_size(bool held, std::size_t walls_touched);

// Room for n more grains in every array of `set` (its store and wall histories).
void reserve_grains(GrainSet& set, std::size_t n);

// Appends the grains of `p` at `slots`, in that order, to `set`'s store (held values where `set` keeps them:
// p's, or zero), array by array: what append_grain() then read_grain() give for each, without the record
// between them. The wall histories are the caller's to append.
void append_grains_at(const dem::ParticleStore& p, const std::vector<std::uint32_t>& slots, GrainSet& set);

// The history seen from the other grain of the pair.
dem::ContactHistory negated(dem::ContactHistory h);

// Appends grain `slot` of `p` (held values where p keeps them) and its wall histories wall[0, wall_slots).
void append_grain(const dem::ParticleStore& p, std::size_t slot, const dem::ContactHistory* wall,
                  std::size_t wall_slots, std::vector<double>& out);
// Reads one grain record, appending the grain to `set` (whose store keeps held values exactly when the
// record has them: enable_held_force() before the first read). Returns the position after the record.
const double* read_grain(const double* in, GrainSet& set);

// `count` records without wall histories (append_grain with no wall slots, held values where `held`), one
// after the other from `in`, read into `out` at slot = id, when their ids are exactly 0 .. count - 1 (each
// once): the grains in id order without a sort. Returns false, and leaves `out` unspecified, otherwise.
// `out` keeps held values exactly when `held` (enable_held_force() before).
bool read_grains_at_their_ids(const double* in, std::size_t count, bool held, dem::ParticleStore& out);

void append_contact(const ContactRecord& c, std::vector<double>& out);
const double* read_contact(const double* in, ContactRecord& c);

// A block: the grain count, the grain records, the contact count, the contact records, of all of `set`.
void append_grain_block(const GrainSet& set, std::vector<double>& out);
// Appends a block's grains and contacts to `set`; returns the position after the block.
const double* read_grain_block(const double* in, GrainSet& set);

// The touching contacts of an engine state (its list entries with a non-empty history), seen from the lower
// id, ordered by (a, b).
std::vector<ContactRecord> contact_records(const dem::EngineState& s);

// The grains of `set` in id order with their wall histories, a list holding only the contacts of `set`
// whose two grains are in it (a pseudo-list: the engine must rebuild before its first force evaluation, and
// force_rebuild is set; the histories are then carried into the real list by id), the reference positions
// the current ones; the gate, time, dt, statistics of `clock`. Throws std::invalid_argument for a grain id
// held twice or wall histories that do not match the grains. fill_engine_state() writes into `out`, whose
// arrays keep their memory from one call to the next.
dem::EngineState engine_state_of(const GrainSet& set, const dem::EngineState& clock);
void fill_engine_state(const GrainSet& set, const dem::EngineState& clock, dem::EngineState& out);

// Empties every array of `set`, keeping their memory.
void clear_grains(GrainSet& set);

// The grains of `state` with their wall histories and touching contacts.
GrainSet grain_set_of(const dem::EngineState& state);

}  // namespace grainflow::parallel
