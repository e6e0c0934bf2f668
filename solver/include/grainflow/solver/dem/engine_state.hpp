#pragma once
// The complete dynamic state of a dem::Engine, for checkpoints and bitwise restarts (docs/dem.md,
// "Restart"). Everything the next step reads is here: every particle array in its current slot order
// (spatial reordering permutes slots), the Verlet list with its per-entry contact history and touching
// flags, the reference positions of the last build (which decide the next rebuild), the per-grain wall and
// gate histories, the gate, time, dt, the statistics and the reorder counter. The collapse engine has no
// random number generator (the packing's RNG is spent before the collapse starts), so there is none to save.
//
// Binary format (version kEngineStateVersion = 3), the envelope of binary_io.hpp: magic "GFDEMST1" (8 bytes),
// u32 version, u32 byte-order mark 0x01020304, u64 payload size, payload, u64 FNV-1a-64 of the payload. The
// payload (engine_state.cpp): the particle count and arrays (x, v, w, F, T, external force, r, m, 1/m, 1/I,
// id, type, colour; a flag and, when set, the held force arrays), the half neighbour list (row offsets,
// partner slots, row ids, the contact history layout (the names of a record's values, from the law's parts:
// contact_history.hpp), one ContactHistory record (48 B: shear_x..z, roll_x..z) and one touching byte per
// entry; each entry in the row of its pair's lower slot, partner > row), the positions of the last build, the
// wall slot count and wall histories, the gate, time, dt, the pending forced rebuild, the statistics and the
// rebuilds-since-reorder counter. A truncated, corrupt, foreign or other-version file, or one whose history
// layout differs from this build's, is rejected with a StateFormatError naming what is wrong.
#include <cstdint>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

#include "grainflow/solver/dem/binary_io.hpp"
#include "grainflow/solver/dem/contact_history.hpp"
#include "grainflow/solver/dem/engine.hpp"

namespace grainflow::dem {

// 2: half neighbour list (each pair once, in its lower slot's row), x-major cell order.
// 3: the contact history layout written before the records.
inline constexpr std::uint32_t kEngineStateVersion = 3;

struct EngineState {
  ParticleStore particles;
  // Verlet list (NeighborList internals).
  std::vector<std::uint32_t> nl_offsets, nl_neighbors, nl_row_ids;
  std::vector<ContactHistory> nl_history;
  std::vector<std::uint8_t> nl_touching;
  std::vector<double> x0, y0, z0;  // positions at the last build
  std::vector<ContactHistory> wall_history;
  std::uint64_t wall_slots = 0;
  GateConfig gate;
  double time = 0.0;
  double dt = 0.0;
  bool force_rebuild = false;
  EngineStats stats;
  std::uint64_t builds_since_reorder = 0;
};

// Serialises to / parses from the versioned, checksummed byte format above.
std::string encode_engine_state(const EngineState& s);
// `what` names the source (a file path) in error messages.
EngineState decode_engine_state(std::string_view bytes, const std::string& what = "engine state");

void write_engine_state(std::ostream& out, const EngineState& s);
EngineState read_engine_state(std::istream& in, const std::string& what = "engine state");

}  // namespace grainflow::dem
