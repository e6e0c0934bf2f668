#pragma once
// SHA-256 (FIPS 180-4), used for the spec hash. Small and dependency-free.
#include <string>
#include <string_view>

namespace grainflow::api {

std::string sha256_hex(std::string_view data);

}  // namespace grainflow::api
