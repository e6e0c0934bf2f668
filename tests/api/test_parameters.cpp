// Every parameter's declaration and range check, driven by the table itself.
#include <cmath>
#include <limits>
#include <set>

#include <gtest/gtest.h>

#include "grainflow/api/parameter.hpp"

namespace grainflow::api {
namespace {

using nlohmann::json;

TEST(Parameters, EveryParameterIsDeclaredOnceWithDocAndDefaultInRange) {
  std::set<std::string> paths;
  for (const auto& p : parameters()) {
    EXPECT_TRUE(paths.insert(p.path).second) << p.path << " declared twice";
    EXPECT_FALSE(p.doc.empty()) << p.path;
    EXPECT_EQ(p.check(p.default_value), "") << p.path << " default " << p.default_value.dump();
    EXPECT_EQ(p.get(JobSpec{}), p.default_value) << p.path << ": struct default differs from table default";
    EXPECT_EQ(find_parameter(p.path), &p);
  }
  EXPECT_GE(paths.size(), 50u);
  EXPECT_EQ(find_parameter("grains.nonexistent"), nullptr);
}

TEST(Parameters, NumericRangesRejectValuesJustOutsideAndAcceptBounds) {
  for (const auto& p : parameters()) {
    if (p.kind != ParameterKind::Number && p.kind != ParameterKind::OptionalNumber &&
        p.kind != ParameterKind::Integer)
      continue;
    SCOPED_TRACE(p.path);
    const bool open_min = p.bounds == Bounds::OpenMin || p.bounds == Bounds::Open;
    const bool open_max = p.bounds == Bounds::OpenMax || p.bounds == Bounds::Open;
    const double below = p.kind == ParameterKind::Integer ? p.min - 1 : std::nextafter(p.min, -1e300);
    const double above = p.kind == ParameterKind::Integer ? p.max + 1 : std::nextafter(p.max, 1e300);
    auto as_json = [&](double v) {
      return p.kind == ParameterKind::Integer ? json(static_cast<std::int64_t>(v)) : json(v);
    };
    EXPECT_NE(p.check(as_json(below)), "");
    EXPECT_NE(p.check(as_json(above)), "");
    EXPECT_EQ(p.check(as_json(p.min)) == "", !open_min);
    EXPECT_EQ(p.check(as_json(p.max)) == "", !open_max);
    const std::string message = p.check(as_json(above));
    EXPECT_NE(message.find("allowed range"), std::string::npos) << message;
    if (p.kind != ParameterKind::Integer) {
      EXPECT_NE(p.check(json(std::numeric_limits<double>::quiet_NaN())), "");
      EXPECT_NE(p.check(json(std::numeric_limits<double>::infinity())), "");
    }
    EXPECT_NE(p.check(json("1")), "") << "a string must not pass as a number";
    EXPECT_NE(p.check(json(true)), "") << "a boolean must not pass as a number";
    EXPECT_EQ(p.check(json(nullptr)) == "", p.kind == ParameterKind::OptionalNumber);
  }
}

TEST(Parameters, IntegersRejectFractions) {
  const Parameter* seed = find_parameter("numerics.seed");
  ASSERT_NE(seed, nullptr);
  EXPECT_EQ(seed->check(json(3.0)), "");
  EXPECT_NE(seed->check(json(3.5)), "");
}

TEST(Parameters, EnumsAndBooleansRejectOtherValues) {
  for (const auto& p : parameters()) {
    SCOPED_TRACE(p.path);
    if (p.kind == ParameterKind::Enum) {
      for (const auto& a : p.allowed) EXPECT_EQ(p.check(json(a)), "");
      const std::string message = p.check(json("no-such-choice"));
      EXPECT_NE(message.find("one of"), std::string::npos) << message;
      EXPECT_NE(p.check(json(1)), "");
    } else if (p.kind == ParameterKind::Boolean) {
      EXPECT_EQ(p.check(json(false)), "");
      EXPECT_NE(p.check(json(0)), "");
      EXPECT_NE(p.check(json("true")), "");
    }
  }
}

TEST(Parameters, ParseTextFollowsTheKind) {
  json v;
  std::string reason;
  EXPECT_TRUE(find_parameter("grains.diameter")->parse_text("1e-3", v, reason));
  EXPECT_DOUBLE_EQ(v.get<double>(), 1e-3);
  EXPECT_FALSE(find_parameter("grains.diameter")->parse_text("1mm", v, reason));
  EXPECT_NE(reason.find("not a number"), std::string::npos);
  EXPECT_TRUE(find_parameter("numerics.dem_dt")->parse_text("null", v, reason));
  EXPECT_TRUE(v.is_null());
  EXPECT_FALSE(find_parameter("grains.diameter")->parse_text("null", v, reason));
  EXPECT_TRUE(find_parameter("numerics.seed")->parse_text("42", v, reason));
  EXPECT_EQ(v.get<std::int64_t>(), 42);
  EXPECT_FALSE(find_parameter("numerics.seed")->parse_text("4.2", v, reason));
  EXPECT_TRUE(find_parameter("numerics.stop_at_rest")->parse_text("false", v, reason));
  EXPECT_EQ(v, json(false));
  EXPECT_FALSE(find_parameter("numerics.stop_at_rest")->parse_text("yes", v, reason));
  EXPECT_FALSE(find_parameter("grains.diameter")->parse_text("", v, reason));
}

TEST(Parameters, AllowedTextShowsBracketsAndUnits) {
  EXPECT_EQ(find_parameter("tank.length")->allowed_text(), "(0, 10] m");
  EXPECT_EQ(find_parameter("grains.poisson_ratio")->allowed_text(), "[0, 0.5)");
  EXPECT_EQ(find_parameter("tank.sides")->allowed_text(), "one of periodic, walls");
  EXPECT_EQ(find_parameter("numerics.dem_dt")->allowed_text(), "(0, 0.001] s or null");
}

TEST(Parameters, OnlyExecutionAndOutputSettingsAreNonPhysics) {
  for (const auto& p : parameters()) {
    const bool execution = p.group == "output" || p.path == "numerics.threads" ||
                           p.path == "numerics.ranks" || p.path == "numerics.ranks_x" ||
                           p.path == "numerics.ranks_y" || p.path == "scenario.preset" ||
                           p.path == "scenario.resolution";
    EXPECT_EQ(p.physics, !execution) << p.path;
  }
}

}  // namespace
}  // namespace grainflow::api
