// The spec hash: same physics -> same hash; execution and output settings and unused groups do not count.
#include <gtest/gtest.h>

#include "grainflow/api/parameter.hpp"
#include "grainflow/api/presets.hpp"
#include "grainflow/api/spec_io.hpp"

namespace grainflow::api {
namespace {

JobSpec d1() {
  JobSpec s;
  make_preset("D1", s);
  return s;
}

TEST(Hash, IsAStableSha256HexString) {
  const std::string h = spec_hash(d1());
  EXPECT_EQ(h.size(), 64u);
  EXPECT_EQ(h.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_EQ(spec_hash(d1()), h);
}

TEST(Hash, PinnedValueOfTheD1Preset) {
  // Pinned so that an accidental change of the canonical form (formatting, key order, a renamed field) is
  // caught: result reuse across versions depends on it. Update it only with an intended physics change to
  // the table or the D1 preset, and say so in the commit. (Changed for numerics.min_void_fraction,
  // for the calibrated grains.rolling_friction = 0.14 of the collapse presets, and for the deposit
  // rest criterion numerics.rest_criterion / rest_window_T / rest_speed, which decide when a run ends, and
  // for the contact-law parameters grains.contact_model / characteristic_velocity / wall_restitution.
  // fluid.drag_model leaves it: the fluid group is not hashed for a dry collapse.)
  EXPECT_EQ(spec_hash(d1()), "8f68729cebf2af1be78f135a60c26392978a3e17b4768894b7ee3e9c5af9040f");
}

TEST(Hash, ThreadsOutputAndLabelsDoNotChangeIt) {
  const std::string h = spec_hash(d1());
  JobSpec s = d1();
  s.numerics.threads = 8;
  s.output.series_interval_T = 0.01;
  s.output.snapshot_interval_T = 2.0;
  s.output.checkpoint_interval_s = 60.0;
  s.scenario.preset = api::scenario_preset::none;
  s.scenario.resolution = api::scenario_resolution::tiny;
  EXPECT_EQ(spec_hash(s), h);
}

TEST(Hash, UnusedGroupsDoNotChangeIt) {
  const std::string h = spec_hash(d1());
  JobSpec s = d1();
  s.dam_break.width = 0.1;           // not a dam break
  s.settling.release_height = 0.01;  // not a settling case
  s.fluid.water_viscosity = 0.01;    // dry run without air: no fluid solved
  EXPECT_EQ(spec_hash(s), h);
  s.fluid.air_in_dry_runs = true;  // now the fluid is solved and its properties matter
  EXPECT_NE(spec_hash(s), h);
}

TEST(Hash, EveryPhysicsParameterOfACollapseChangesIt) {
  const JobSpec base = d1();
  const std::string h = spec_hash(base);
  int changed = 0;
  for (const auto& p : parameters()) {
    if (!p.physics || p.group == "dam_break" || p.group == "settling" || p.group == "fluid") continue;
    JobSpec s = base;
    nlohmann::json v = p.get(s);
    switch (p.kind) {
      case ParameterKind::Number:
        v = v.get<double>() == p.max ? p.min + 0.5 * (p.max - p.min) : p.max;
        break;
      case ParameterKind::OptionalNumber:
        v = p.max;
        break;
      case ParameterKind::Integer:
        v = v.get<std::int64_t>() + 1;
        break;
      case ParameterKind::Boolean:
        v = !v.get<bool>();
        break;
      case ParameterKind::Enum:
        v = p.allowed.back() == v.get<std::string>() ? p.allowed.front() : p.allowed.back();
        break;
    }
    p.set(s, v);
    if (p.path == "scenario.kind") continue;  // changes which groups count; covered above
    EXPECT_NE(spec_hash(s), h) << p.path;
    ++changed;
  }
  EXPECT_GT(changed, 30);
}

TEST(Hash, InputKeyOrderAndNumberSpellingDoNotMatter) {
  JobSpec a = d1(), b = d1();
  ASSERT_TRUE(apply_json(nlohmann::json::parse(R"({"gate": {"speed": 2, "thickness": 0.002},
                                                   "grains": {"friction": 0.5}})"),
                         a)
                  .ok());
  ASSERT_TRUE(apply_json(nlohmann::json::parse(R"({"grains": {"friction": 5e-1},
                                                   "gate": {"thickness": 2e-3, "speed": 2.0}})"),
                         b)
                  .ok());
  EXPECT_EQ(spec_hash(a), spec_hash(b));
}

}  // namespace
}  // namespace grainflow::api
