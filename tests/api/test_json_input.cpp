// The reader of untrusted JSON: the grammar, the nesting bound and the double range.
#include <gtest/gtest.h>

#include "grainflow/api/json_input.hpp"

namespace {

using grainflow::api::JsonInputError;
using grainflow::api::JsonInputLimits;
using grainflow::api::parse_json_input;

std::string nested(int levels) {
  return std::string(static_cast<std::size_t>(levels), '[') +
         std::string(static_cast<std::size_t>(levels), ']');
}

std::string error_of(const std::string& text, const JsonInputLimits& limits = {}) {
  try {
    (void)parse_json_input(text, limits);
  } catch (const JsonInputError& e) {
    return e.what();
  }
  return "";
}

TEST(JsonInput, ReadsOrdinaryDocuments) {
  const auto doc = parse_json_input(R"({"preset":"D1","set":{"column.l0":0.05,"numerics.seed":3}})");
  EXPECT_EQ(doc["preset"], "D1");
  EXPECT_DOUBLE_EQ(doc["set"]["column.l0"].get<double>(), 0.05);
  EXPECT_EQ(doc["set"]["numerics.seed"], 3);
}

TEST(JsonInput, TheDepthLimitIsExact) {
  EXPECT_EQ(error_of(nested(64)), "");
  EXPECT_NE(error_of(nested(65)).find("deeper than the limit of 64 levels"), std::string::npos);
  EXPECT_NE(error_of("{\"a\":" + nested(64) + "}").find("64 levels"), std::string::npos);  // objects count
  EXPECT_EQ(error_of(nested(3), JsonInputLimits{3}), "");
  EXPECT_NE(error_of(nested(4), JsonInputLimits{3}), "");
}

TEST(JsonInput, HundredThousandLevelsAreRefusedQuickly) {
  const std::string deep = "{\"preset\":" + nested(100000) + "}";
  EXPECT_NE(error_of(deep).find("64 levels"), std::string::npos);
}

TEST(JsonInput, NumbersBeyondTheDoubleRangeAreRefused) {
  for (const char* text : {"1e400", "-1e400", "[1, 2e308]", R"({"x": 1.8e308})"})
    EXPECT_NE(error_of(text).find("range of a double"), std::string::npos) << text;
  EXPECT_EQ(error_of("1.7e308"), "");
  EXPECT_EQ(error_of("1e-400"), "");                // underflows to 0: representable, not refused
  EXPECT_EQ(error_of("18446744073709551616"), "");  // past uint64: read as a double
}

TEST(JsonInput, GrammarErrorsSayWhere) {
  EXPECT_NE(error_of("{\"a\":").find("parse error"), std::string::npos);
  EXPECT_NE(error_of("{\"a\":\"\xff\"}").find("parse error"), std::string::npos);  // invalid UTF-8
  EXPECT_NE(error_of("").find("parse error"), std::string::npos);
}

}  // namespace
