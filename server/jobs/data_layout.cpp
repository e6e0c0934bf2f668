#include "jobs/data_layout.hpp"

#include <stdexcept>

#include "store/job_store.hpp"

namespace grainflow::server {

DataLayout::DataLayout(std::filesystem::path root, std::filesystem::path packing_cache)
    : root_(std::move(root)),
      packing_cache_(packing_cache.empty() ? root_ / "cache" / "packings" : packing_cache) {
  std::filesystem::create_directories(root_ / "jobs");
  std::filesystem::create_directories(packing_cache_);
}

std::filesystem::path DataLayout::job_dir(const std::string& id) const {
  if (!is_valid_job_id(id)) throw std::invalid_argument("not a job id: " + id);
  return root_ / "jobs" / id;
}

std::string DataLayout::relative_result(const std::string& id) const {
  return (std::filesystem::path("jobs") / id / "result.h5").string();
}

}  // namespace grainflow::server
