// api/job.schema.json is generated from the parameter table; this test fails when it is stale.
#include <fstream>

#include <gtest/gtest.h>

#include "grainflow/api/parameter.hpp"
#include "grainflow/api/schema.hpp"

namespace grainflow::api {
namespace {

TEST(Schema, CheckedInSchemaIsFresh) {
  const std::string path = std::string(GRAINFLOW_SOURCE_DIR) + "/api/job.schema.json";
  std::ifstream in(path);
  ASSERT_TRUE(in) << "missing " << path;
  const auto stored = nlohmann::json::parse(in);
  EXPECT_EQ(stored, job_schema()) << "api/job.schema.json is stale: regenerate it with\n"
                                     "  build/release/client/grainflow schema > api/job.schema.json";
}

TEST(Schema, DescribesEveryParameterWithUnitDefaultAndRange) {
  const auto schema = job_schema();
  EXPECT_FALSE(schema["additionalProperties"].get<bool>());
  for (const auto& p : parameters()) {
    const auto& group = schema["properties"][std::string(p.group)];
    EXPECT_FALSE(group["additionalProperties"].get<bool>());
    const auto& s = group["properties"][std::string(p.name)];
    ASSERT_TRUE(s.is_object()) << p.path;
    EXPECT_EQ(s["default"], p.default_value) << p.path;
    EXPECT_EQ(s["description"], std::string(p.doc)) << p.path;
    if (p.kind == ParameterKind::Number) {
      EXPECT_TRUE(s.contains("minimum") || s.contains("exclusiveMinimum")) << p.path;
      EXPECT_TRUE(s.contains("maximum") || s.contains("exclusiveMaximum")) << p.path;
      EXPECT_EQ(s["x-unit"], std::string(p.unit)) << p.path;
    }
    if (p.kind == ParameterKind::Enum) {
      EXPECT_EQ(s["enum"].size(), p.allowed.size()) << p.path;
    }
  }
}

}  // namespace
}  // namespace grainflow::api
