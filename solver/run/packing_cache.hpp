#pragma once
// Packings cached by the hash of what determines them (grains, column, slab, gate, time step, seed), so a
// sweep or a rerun does not pack again. Safe against concurrent jobs: each writer writes a unique temporary
// file and renames it into place (atomic on POSIX); a reader sees a whole packing or none.
#include <filesystem>
#include <optional>
#include <string>

#include "grainflow/api/job_spec.hpp"
#include "grainflow/solver/dem/packing.hpp"

namespace grainflow::run {

struct CachedPacking {
  dem::ParticleStore particles;
  double phi = 0.0;
  double phi_spread = 0.0, phi_min = 0.0, phi_max = 0.0;  // dem::PackingResult's
};

// SHA-256 of the packing-determining part of the spec; with `ranks` > 1, of a packing made on that many MPI
// ranks (a packing of the same column that differs grain by grain from the one-process one).
std::string packing_key(const api::JobSpec& spec, int ranks = 1);

std::optional<CachedPacking> load_cached_packing(const std::filesystem::path& dir, const std::string& key);
void store_cached_packing(const std::filesystem::path& dir, const std::string& key,
                          const dem::PackingResult& result, double density);

// The checkpoint of a packing still under way (dem::PackingCheckpoint), <key>.packing-checkpoint beside the
// packing it will become; written as the packing is (a unique temporary file renamed into place), so a reader
// sees the old checkpoint or the new one, never a part. A run with the same key continues from it.
std::filesystem::path packing_checkpoint_path(const std::filesystem::path& dir, const std::string& key);
void store_packing_checkpoint(const std::filesystem::path& dir, const std::string& key,
                              const dem::PackingCheckpoint& checkpoint);
// None there: nullopt. An unreadable, truncated or corrupt one: nullopt and `why` says what is wrong.
std::optional<dem::PackingCheckpoint> load_packing_checkpoint(const std::filesystem::path& dir,
                                                              const std::string& key, std::string& why);

}  // namespace grainflow::run
