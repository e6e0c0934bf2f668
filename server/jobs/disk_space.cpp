#include "jobs/disk_space.hpp"

#include <sys/statvfs.h>

#include <algorithm>
#include <cctype>
#include <limits>

namespace grainflow::server {

std::optional<std::uint64_t> free_bytes(const std::filesystem::path& path) {
  struct statvfs fs {};
  if (::statvfs(path.c_str(), &fs) != 0) return std::nullopt;
  const auto blocks = static_cast<std::uint64_t>(fs.f_bavail);
  const auto block_size = static_cast<std::uint64_t>(fs.f_frsize ? fs.f_frsize : fs.f_bsize);
  if (block_size != 0 && blocks > std::numeric_limits<std::uint64_t>::max() / block_size)
    return std::numeric_limits<std::uint64_t>::max();
  return blocks * block_size;
}

std::uint64_t min_free_bytes(std::int64_t min_free_mb) {
  if (min_free_mb <= 0) return 0;
  constexpr std::uint64_t mib = std::uint64_t{1} << 20;
  const auto mb = static_cast<std::uint64_t>(min_free_mb);
  return mb > std::numeric_limits<std::uint64_t>::max() / mib ? std::numeric_limits<std::uint64_t>::max()
                                                              : mb * mib;
}

std::string low_space_message(std::uint64_t free, std::int64_t min_free_mb) {
  const std::uint64_t needed = min_free_bytes(min_free_mb);
  if (needed == 0 || free >= needed) return {};
  return "the data directory's filesystem has " + std::to_string(free) +
         " bytes free, less than --min-free-mb " + std::to_string(min_free_mb) + " (" +
         std::to_string(needed) + " bytes): no new jobs until space is freed";
}

bool is_no_space_error(const std::string& message) {
  std::string lower(message.size(), ' ');
  std::transform(message.begin(), message.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (const char* pattern : {"no space left", "disk is full", "enospc", "disk quota exceeded", "edquot",
                              "errno = 28", "error message = 'no space"})
    if (lower.find(pattern) != std::string::npos) return true;
  return false;
}

std::string no_space_error(const std::string& cause, std::optional<std::uint64_t> free) {
  std::string out = "no space left on the data directory's device: " + cause;
  if (free) out += " (" + std::to_string(*free) + " bytes free when the job ended)";
  return out;
}

}  // namespace grainflow::server
