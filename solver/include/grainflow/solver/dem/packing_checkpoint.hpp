#pragma once
// A packing cut at one of its checks, to be continued later (a crash, a cancelled job, a daemon restart):
// the stage it was in, the steps done, and the whole engine state (engine_state.hpp). pack_column() given one
// (PackingConfig::resume_from) continues from it and produces bitwise the packing it was cut from.
//
// Binary format (version kPackingCheckpointVersion = 1): two sealed blocks (the envelope of binary_io.hpp),
// one after the other. The first, magic "GFPACKCK": u8 stage, u64 grains, u64 stage_steps, u64 total_steps,
// u64 fill_steps, u8 fill_settled, u64 first_restore_steps. The second: the engine state (engine_state.hpp).
// Two blocks rather than one around both, so that writing a million-grain state costs one encoded copy of
// it, not three.
#include <cstdint>
#include <iosfwd>
#include <string>
#include <string_view>

#include "grainflow/solver/dem/engine_state.hpp"

namespace grainflow::dem {

inline constexpr std::uint32_t kPackingCheckpointVersion = 1;

struct PackingCheckpoint {
  // fill: settling with the fill's materials; restore: the true materials, first settle; restore_after_stop:
  // every grain stopped once and settling again; quench: the grains moving against their forces stopped every
  // PackingConfig::quench_every steps; restore_after_quench: settling again (pack_column()).
  enum class Stage : std::uint8_t {
    fill = 0,
    restore = 1,
    restore_after_stop = 2,
    quench = 3,
    restore_after_quench = 4
  };
  Stage stage = Stage::fill;
  std::uint64_t grains = 0;               // grains on the insertion lattice (a check against the spec)
  std::uint64_t stage_steps = 0;          // steps done in this stage
  std::uint64_t total_steps = 0;          // steps done in all stages
  std::uint64_t fill_steps = 0;           // the fill's steps (restore stages)
  bool fill_settled = false;              // whether the fill ended settled (restore stages)
  std::uint64_t first_restore_steps = 0;  // the first settle's steps (the stages after it)
  EngineState state;
};

std::string encode_packing_checkpoint(const PackingCheckpoint& c);
void write_packing_checkpoint(std::ostream& out, const PackingCheckpoint& c);
// Throws StateFormatError for a truncated, corrupt, foreign or other-version block; `what` names the source.
PackingCheckpoint decode_packing_checkpoint(std::string_view bytes,
                                            const std::string& what = "packing checkpoint");

}  // namespace grainflow::dem
