#include "grainflow/solver/dem/packing_checkpoint.hpp"

#include <ostream>
#include <stdexcept>

namespace grainflow::dem {

namespace {

constexpr std::string_view kMagic = "GFPACKCK";

std::string sealed_header(const PackingCheckpoint& c) {
  BinaryWriter out;
  out.put<std::uint8_t>(static_cast<std::uint8_t>(c.stage));
  out.put<std::uint64_t>(c.grains);
  out.put<std::uint64_t>(c.stage_steps);
  out.put<std::uint64_t>(c.total_steps);
  out.put<std::uint64_t>(c.fill_steps);
  out.put<std::uint8_t>(c.fill_settled ? 1 : 0);
  out.put<std::uint64_t>(c.first_restore_steps);
  return seal_state(kMagic, kPackingCheckpointVersion, out.bytes());
}

}  // namespace

std::string encode_packing_checkpoint(const PackingCheckpoint& c) {
  return sealed_header(c) + encode_engine_state(c.state);
}

void write_packing_checkpoint(std::ostream& out, const PackingCheckpoint& c) {
  const std::string header = sealed_header(c);
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  write_engine_state(out, c.state);
  if (!out) throw std::runtime_error("cannot write the packing checkpoint");
}

PackingCheckpoint decode_packing_checkpoint(std::string_view bytes, const std::string& what) {
  // The first block's length from its envelope: magic, u32 version, u32 byte-order mark, u64 payload size,
  // payload, u64 checksum (unseal_state checks each).
  constexpr std::size_t head = 8 + 4 + 4 + 8, tail = 8;
  std::size_t first = bytes.size();
  if (bytes.size() >= head) {
    BinaryReader sizes(bytes.substr(16, 8), what);
    const auto payload = sizes.get<std::uint64_t>("payload size");
    if (payload <= bytes.size() - head - tail) first = head + payload + tail;
  }
  const std::string_view payload =
      unseal_state(bytes.substr(0, first), kMagic, kPackingCheckpointVersion, what, "packing checkpoint");
  BinaryReader in(payload, what);
  PackingCheckpoint c;
  const auto stage = in.get<std::uint8_t>("stage");
  if (stage > static_cast<std::uint8_t>(PackingCheckpoint::Stage::restore_after_quench))
    throw StateFormatError(what + ": unknown packing stage " + std::to_string(stage));
  c.stage = static_cast<PackingCheckpoint::Stage>(stage);
  c.grains = in.get<std::uint64_t>("grains");
  c.stage_steps = in.get<std::uint64_t>("stage_steps");
  c.total_steps = in.get<std::uint64_t>("total_steps");
  c.fill_steps = in.get<std::uint64_t>("fill_steps");
  c.fill_settled = in.get<std::uint8_t>("fill_settled") != 0;
  c.first_restore_steps = in.get<std::uint64_t>("first_restore_steps");
  if (in.remaining() != 0)
    throw StateFormatError(what + " has " + std::to_string(in.remaining()) +
                           " unexpected bytes in its header");
  c.state = decode_engine_state(bytes.substr(first), what + " (engine state)");
  if (c.state.particles.size() != c.grains)
    throw StateFormatError(what + ": the engine state holds " + std::to_string(c.state.particles.size()) +
                           " grains, the checkpoint names " + std::to_string(c.grains));
  return c;
}

}  // namespace grainflow::dem
