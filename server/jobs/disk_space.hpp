#pragma once
// Free space on the data directory's filesystem: the --min-free-mb check of new jobs and of the workers,
// and the recognition of a job that failed because its writes found no space.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace grainflow::server {

// Bytes an unprivileged process may still write on the filesystem of `path` (statvfs: f_bavail x
// f_frsize), or nullopt when it cannot be read.
std::optional<std::uint64_t> free_bytes(const std::filesystem::path& path);

// min_free_mb in bytes (1 MiB = 2^20 bytes); 0 = no check.
std::uint64_t min_free_bytes(std::int64_t min_free_mb);

// "" while `free` is at least min_free_mb MiB (or the check is off, min_free_mb <= 0), else the message
// of the 507 answer: the free bytes, the threshold and the flag.
std::string low_space_message(std::uint64_t free, std::int64_t min_free_mb);

// True for an error text of a write that found no space: ENOSPC ("No space left on device"), SQLite's
// SQLITE_FULL ("database or disk is full"), EDQUOT ("Disk quota exceeded").
bool is_no_space_error(const std::string& message);

// The error a job ends with when its writes found no space.
std::string no_space_error(const std::string& cause, std::optional<std::uint64_t> free);

}  // namespace grainflow::server
