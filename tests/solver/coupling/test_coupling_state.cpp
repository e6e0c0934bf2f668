// CFD-DEM coupling checkpoints (coupling_state.hpp): engine, fluid and coupling states captured mid-run,
// encoded, decoded and restored into freshly built solvers continue bitwise as the uninterrupted coupled run;
// damaged blocks are refused.
#include <gtest/gtest.h>

#include <string>

#include "coupling_test_util.hpp"
#include "grainflow/solver/coupling/coupling_state.hpp"
#include "grainflow/solver/dem/engine_state.hpp"
#include "grainflow/solver/fluid/fluid_state.hpp"

namespace grainflow::coupling {
namespace {

using Tank = test::SinkingGrainsTank;

void expect_bitwise_equal(const Tank& a, const Tank& b) {
  EXPECT_EQ(a.coupling.time(), b.coupling.time());
  EXPECT_EQ(a.engine.time(), b.engine.time());
  const auto& p = a.engine.particles();
  const auto& q = b.engine.particles();
  EXPECT_EQ(p.x, q.x);
  EXPECT_EQ(p.z, q.z);
  EXPECT_EQ(p.vx, q.vx);
  EXPECT_EQ(p.vz, q.vz);
  EXPECT_EQ(p.held_beta, q.held_beta);
  EXPECT_EQ(a.water.alpha1().raw(), b.water.alpha1().raw());
  EXPECT_EQ(a.water.dynamic_pressure().raw(), b.water.dynamic_pressure().raw());
  for (std::size_t d = 0; d < 3; ++d)
    EXPECT_EQ(a.water.face_velocity().comp[d].raw(), b.water.face_velocity().comp[d].raw()) << d;
  EXPECT_EQ(a.coupling.void_fraction(), b.coupling.void_fraction());
  const MomentumLedger &l = a.coupling.ledger(), &m = b.coupling.ledger();
  EXPECT_EQ(l.drag_on_grains, m.drag_on_grains);
  EXPECT_EQ(l.drag_source_on_fluid, m.drag_source_on_fluid);
  EXPECT_EQ(l.implicit_correction, m.implicit_correction);
  EXPECT_EQ(l.pressure_on_grains, m.pressure_on_grains);
}

TEST(CouplingState, RestoredCoupledRunContinuesBitwise) {
  Tank whole;
  for (int s = 0; s < 5; ++s) whole.coupling.step();
  const std::string dem_bytes = dem::encode_engine_state(whole.engine.capture_state());
  const std::string fluid_bytes = fluid::encode_fluid_state(whole.water.capture_state());
  const std::string coupling_bytes = encode_coupling_state(whole.coupling.capture_state());

  Tank resumed;  // built from scratch as a resumed run builds it; its constructor mapped the initial grains
  resumed.engine.restore_state(dem::decode_engine_state(dem_bytes, "dem"));
  resumed.water.restore_state(fluid::decode_fluid_state(fluid_bytes, "fluid"));
  resumed.coupling.restore_state(decode_coupling_state(coupling_bytes, "coupling"));
  expect_bitwise_equal(whole, resumed);
  EXPECT_EQ(encode_coupling_state(resumed.coupling.capture_state()), coupling_bytes);
  for (int s = 0; s < 8; ++s) {
    whole.coupling.step();
    resumed.coupling.step();
  }
  ASSERT_GT(whole.engine.max_speed(), 1e-3);  // the grains did sink
  expect_bitwise_equal(whole, resumed);
  // The cost split continues from the captured one (wall-clock, so only its growth is checked).
  EXPECT_GE(resumed.coupling.cost().fluid_s, decode_coupling_state(coupling_bytes, "c").cost[3]);
}

std::string error_of(const std::string& bytes) {
  try {
    decode_coupling_state(bytes, "section coupling");
  } catch (const dem::StateFormatError& e) {
    return e.what();
  }
  return "";
}

TEST(CouplingState, TruncatedForeignOrCorruptBlocksAreRefused) {
  Tank t;
  const std::string bytes = encode_coupling_state(t.coupling.capture_state());
  EXPECT_NE(error_of(bytes.substr(0, bytes.size() - 9)).find("truncated"), std::string::npos);
  EXPECT_NE(error_of("GFFLDST1" + bytes.substr(8)).find("not a grainflow coupling state"), std::string::npos);
  std::string flipped = bytes;
  flipped[bytes.size() / 2] = static_cast<char>(flipped[bytes.size() / 2] ^ 0x01);
  EXPECT_NE(error_of(flipped).find("corrupt"), std::string::npos);
  // A state of another grain count does not fit.
  CouplingState s = t.coupling.capture_state();
  s.map.offset.pop_back();
  EXPECT_THROW(t.coupling.restore_state(s), std::invalid_argument);
}

}  // namespace
}  // namespace grainflow::coupling
