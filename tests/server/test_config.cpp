#include <gtest/gtest.h>

#include "config.hpp"

namespace grainflow::server {
namespace {

TEST(Config, LoopbackDetection) {
  EXPECT_TRUE(is_loopback("127.0.0.1"));
  EXPECT_TRUE(is_loopback("127.3.4.5"));
  EXPECT_TRUE(is_loopback("::1"));
  EXPECT_TRUE(is_loopback("localhost"));
  EXPECT_FALSE(is_loopback("0.0.0.0"));
  EXPECT_FALSE(is_loopback("192.168.1.10"));
  EXPECT_FALSE(is_loopback("not-an-address"));
}

TEST(Config, NonLoopbackBindNeedsAToken) {
  ServerConfig c;
  EXPECT_EQ(check_config(c), "");
  c.bind = "0.0.0.0";
  EXPECT_NE(check_config(c).find("without authentication"), std::string::npos);
  c.token = "0123456789abcdef";
  EXPECT_EQ(check_config(c), "");
  c.bind = "example";
  EXPECT_NE(check_config(c).find("not an IP address"), std::string::npos);
}

TEST(Config, DefaultsBindToLoopback) {
  ServerConfig c;
  char prog[] = "grainflowd";
  char* argv[] = {prog};
  EXPECT_FALSE(parse_config(1, argv, c).has_value());
  EXPECT_EQ(c.bind, "127.0.0.1");
  EXPECT_GE(c.threads_per_job, 1);
}

TEST(Config, BadFlagsStopWithCode2) {
  ServerConfig c;
  char prog[] = "grainflowd", flag[] = "--workers", value[] = "0";
  char* argv[] = {prog, flag, value};
  EXPECT_EQ(parse_config(3, argv, c), 2);
}

}  // namespace
}  // namespace grainflow::server
