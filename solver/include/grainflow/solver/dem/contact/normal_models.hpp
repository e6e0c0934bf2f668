#pragma once
// The registry of normal parts: a job spec names one (grains.contact_model), the engine is compiled for each
// (force loop, pair batch and wall pass are instantiated through GRAINFLOW_FOR_EACH_NORMAL_MODEL) and picks
// one per run, outside the loops. A new normal model is its own header (see hooke_normal.hpp) plus one line
// here and its enumerator.
#include <cstdint>
#include <optional>
#include <string_view>
#include <utility>

#include "grainflow/solver/dem/contact/hertz_normal.hpp"
#include "grainflow/solver/dem/contact/hooke_normal.hpp"
#include "grainflow/solver/model_registry.hpp"

namespace grainflow::dem {

// X(enumerator, part)
#define GRAINFLOW_FOR_EACH_NORMAL_MODEL(X) \
  X(hertz, HertzNormal)                    \
  X(hooke, HookeNormal)

enum class NormalModel : std::uint8_t {
#define GRAINFLOW_NORMAL_ENUMERATOR(e, part) e,
  GRAINFLOW_FOR_EACH_NORMAL_MODEL(GRAINFLOW_NORMAL_ENUMERATOR)
#undef GRAINFLOW_NORMAL_ENUMERATOR
};

#define GRAINFLOW_NORMAL_PART(e, part) , part
using NormalModels = ModelRegistry<NormalModel GRAINFLOW_FOR_EACH_NORMAL_MODEL(GRAINFLOW_NORMAL_PART)>;
#undef GRAINFLOW_NORMAL_PART

inline std::string_view normal_model_name(NormalModel m) {
  return NormalModels::name(m);
}
inline std::optional<NormalModel> parse_normal_model(std::string_view name) {
  return NormalModels::parse(name);
}

// Calls f(Part{}) with the part of model m.
template <class F>
decltype(auto) with_normal_model(NormalModel m, F&& f) {
  return NormalModels::visit(m, std::forward<F>(f));
}

}  // namespace grainflow::dem
