#include "grainflow/solver/collapse/grain_reduction.hpp"

namespace grainflow::collapse {
namespace {

class WholeGrains final : public GrainReduction {
 public:
  void max(std::span<double>) const override {}
  void sum(std::span<ExactSum>) const override {}
};

}  // namespace

const GrainReduction& whole_grains() {
  static const WholeGrains whole;
  return whole;
}

}  // namespace grainflow::collapse
