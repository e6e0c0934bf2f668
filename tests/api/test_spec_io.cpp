// Parsing spec documents and --set overrides: every error is named by its field, all at once.
#include <gtest/gtest.h>

#include "grainflow/api/parameter.hpp"
#include "grainflow/api/spec_io.hpp"

namespace grainflow::api {
namespace {

using nlohmann::json;

bool has_error(const SpecReport& r, const std::string& field) {
  for (const auto& e : r.errors)
    if (e.field == field) return true;
  return false;
}

TEST(SpecIo, PartialDocumentOverlaysDefaults) {
  JobSpec spec;
  const auto report =
      apply_json(json::parse(R"({"grains": {"diameter": 0.001}, "tank": {"sides": "walls"}})"), spec);
  EXPECT_TRUE(report.ok());
  EXPECT_DOUBLE_EQ(spec.grains.diameter, 0.001);
  EXPECT_EQ(spec.tank.sides, tank_sides::walls);
  EXPECT_DOUBLE_EQ(spec.grains.density, JobSpec{}.grains.density);
}

TEST(SpecIo, AllErrorsAreReportedAtOnceAndValidFieldsStillApply) {
  JobSpec spec;
  const auto doc = json::parse(R"({
    "grains": {"diameter": -1, "densty": 2500, "friction": "high", "restitution": 0.5},
    "tnak": {},
    "fluid": 3,
    "numerics": {"seed": 1.5}
  })");
  const auto report = apply_json(doc, spec);
  EXPECT_EQ(report.errors.size(), 6u) << report.to_json().dump(2);
  EXPECT_TRUE(has_error(report, "grains.diameter"));
  EXPECT_TRUE(has_error(report, "grains.densty"));
  EXPECT_TRUE(has_error(report, "grains.friction"));
  EXPECT_TRUE(has_error(report, "tnak"));
  EXPECT_TRUE(has_error(report, "fluid"));
  EXPECT_TRUE(has_error(report, "numerics.seed"));
  EXPECT_DOUBLE_EQ(spec.grains.restitution, 0.5);
  EXPECT_DOUBLE_EQ(spec.grains.diameter, JobSpec{}.grains.diameter) << "a rejected value must not be applied";
}

TEST(SpecIo, UnknownFieldsGetASuggestion) {
  JobSpec spec;
  const auto report = apply_json(json::parse(R"({"grains": {"diamter": 0.001}})"), spec);
  ASSERT_EQ(report.errors.size(), 1u);
  EXPECT_NE(report.errors[0].message.find("did you mean grains.diameter?"), std::string::npos)
      << report.errors[0].message;
  EXPECT_EQ(suggest_field("completely.different.thing"), "");
}

TEST(SpecIo, NonObjectDocumentIsRejected) {
  JobSpec spec;
  EXPECT_FALSE(apply_json(json::array(), spec).ok());
  EXPECT_FALSE(apply_json(json(3), spec).ok());
}

TEST(SpecIo, SetOverrides) {
  JobSpec spec;
  EXPECT_TRUE(apply_set("column.l0=0.05", spec).ok());
  EXPECT_DOUBLE_EQ(spec.column.l0, 0.05);
  EXPECT_TRUE(apply_set("numerics.end_time=0.5", spec).ok());
  ASSERT_TRUE(spec.numerics.end_time.has_value());
  EXPECT_TRUE(apply_set("numerics.end_time=null", spec).ok());
  EXPECT_FALSE(spec.numerics.end_time.has_value());
  EXPECT_TRUE(apply_set("tank.sides=walls", spec).ok());
  EXPECT_FALSE(apply_set("tank.sides=open", spec).ok());
  EXPECT_FALSE(apply_set("column.l0", spec).ok());
  EXPECT_FALSE(apply_set("=3", spec).ok());
  EXPECT_FALSE(apply_set("column.l0=abc", spec).ok());
  EXPECT_FALSE(apply_set("column.l1=0.1", spec).ok());
  EXPECT_TRUE(has_error(apply_set("column.l0=-0.1", spec), "column.l0"));
}

TEST(SpecIo, CanonicalJsonRoundTripsAndHasEveryParameter) {
  JobSpec spec;
  spec.grains.diameter = 0.00123;
  spec.numerics.dem_dt = 1e-6;
  const json canonical = to_json(spec);
  JobSpec back;
  EXPECT_TRUE(apply_json(canonical, back).ok());
  EXPECT_EQ(back, spec);
  std::size_t count = 0;
  for (const auto& [group, members] : canonical.items()) count += members.size();
  EXPECT_EQ(count, parameters().size());
}

TEST(SpecIo, IntegerLiteralsForNumbersCanonicaliseAsNumbers) {
  JobSpec a, b;
  EXPECT_TRUE(apply_json(json::parse(R"({"gate": {"speed": 2}})"), a).ok());
  EXPECT_TRUE(apply_json(json::parse(R"({"gate": {"speed": 2.0}})"), b).ok());
  EXPECT_EQ(to_json(a).dump(), to_json(b).dump());
}

}  // namespace
}  // namespace grainflow::api
