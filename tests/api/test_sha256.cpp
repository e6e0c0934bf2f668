// SHA-256 against the FIPS 180-4 example vectors (NIST CSRC "Examples with Intermediate Values").
#include <set>

#include <gtest/gtest.h>

#include "grainflow/api/sha256.hpp"

namespace grainflow::api {
namespace {

TEST(Sha256, FipsVectors) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(sha256_hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, PaddingBoundaries) {
  // Lengths around the 55/56/64-byte padding boundaries must all give distinct 64-hex-digit digests.
  std::set<std::string> seen;
  for (std::size_t n = 50; n <= 130; ++n) {
    const std::string h = sha256_hex(std::string(n, 'x'));
    EXPECT_EQ(h.size(), 64u);
    EXPECT_TRUE(seen.insert(h).second) << n;
  }
}

}  // namespace
}  // namespace grainflow::api
