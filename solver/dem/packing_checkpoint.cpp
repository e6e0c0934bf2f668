#include "grainflow/solver/dem/packing_checkpoint.hpp"

namespace grainflow::dem {

namespace {
constexpr std::string_view kMagic = "GFPACKCK";
}

std::string encode_packing_checkpoint(const PackingCheckpoint& c) {
  BinaryWriter out;
  out.put<std::uint8_t>(static_cast<std::uint8_t>(c.stage));
  out.put<std::uint64_t>(c.grains);
  out.put<std::uint64_t>(c.stage_steps);
  out.put<std::uint64_t>(c.total_steps);
  out.put<std::uint64_t>(c.fill_steps);
  out.put<std::uint8_t>(c.fill_settled ? 1 : 0);
  out.put<std::uint64_t>(c.first_restore_steps);
  out.put_bytes(encode_engine_state(c.state));
  return seal_state(kMagic, kPackingCheckpointVersion, out.bytes());
}

PackingCheckpoint decode_packing_checkpoint(std::string_view bytes, const std::string& what) {
  const std::string_view payload =
      unseal_state(bytes, kMagic, kPackingCheckpointVersion, what, "packing checkpoint");
  BinaryReader in(payload, what);
  PackingCheckpoint c;
  const auto stage = in.get<std::uint8_t>("stage");
  if (stage > static_cast<std::uint8_t>(PackingCheckpoint::Stage::restore_after_stop))
    throw StateFormatError(what + ": unknown packing stage " + std::to_string(stage));
  c.stage = static_cast<PackingCheckpoint::Stage>(stage);
  c.grains = in.get<std::uint64_t>("grains");
  c.stage_steps = in.get<std::uint64_t>("stage_steps");
  c.total_steps = in.get<std::uint64_t>("total_steps");
  c.fill_steps = in.get<std::uint64_t>("fill_steps");
  c.fill_settled = in.get<std::uint8_t>("fill_settled") != 0;
  c.first_restore_steps = in.get<std::uint64_t>("first_restore_steps");
  c.state = decode_engine_state(in.get_bytes(in.remaining(), "engine state"), what + " (engine state)");
  if (c.state.particles.size() != c.grains)
    throw StateFormatError(what + ": the engine state holds " + std::to_string(c.state.particles.size()) +
                           " grains, the checkpoint names " + std::to_string(c.grains));
  return c;
}

}  // namespace grainflow::dem
