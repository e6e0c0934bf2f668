#pragma once
// The registry of normal parts: a job spec names one (grains.contact_model), the engine is compiled for each
// (force loop, pair batch and wall pass are instantiated through GRAINFLOW_FOR_EACH_NORMAL_MODEL) and picks
// one per run, outside the loops. A new normal model is its own header (see hooke_normal.hpp) plus one line
// here and its enumerator.
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

#include "grainflow/solver/dem/contact/hertz_normal.hpp"
#include "grainflow/solver/dem/contact/hooke_normal.hpp"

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

inline std::string_view normal_model_name(NormalModel m) {
  switch (m) {
#define GRAINFLOW_NORMAL_NAME(e, part) \
  case NormalModel::e:                 \
    return part::kName;
    GRAINFLOW_FOR_EACH_NORMAL_MODEL(GRAINFLOW_NORMAL_NAME)
#undef GRAINFLOW_NORMAL_NAME
  }
  return "unknown";
}

inline std::optional<NormalModel> parse_normal_model(std::string_view name) {
#define GRAINFLOW_NORMAL_PARSE(e, part) \
  if (name == part::kName) return NormalModel::e;
  GRAINFLOW_FOR_EACH_NORMAL_MODEL(GRAINFLOW_NORMAL_PARSE)
#undef GRAINFLOW_NORMAL_PARSE
  return std::nullopt;
}

// Calls f(Part{}) with the part of model m.
template <class F>
decltype(auto) with_normal_model(NormalModel m, F&& f) {
  switch (m) {
#define GRAINFLOW_NORMAL_CALL(e, part) \
  case NormalModel::e:                 \
    return std::forward<F>(f)(part{});
    GRAINFLOW_FOR_EACH_NORMAL_MODEL(GRAINFLOW_NORMAL_CALL)
#undef GRAINFLOW_NORMAL_CALL
  }
  throw std::invalid_argument("unknown normal contact model " + std::to_string(static_cast<int>(m)));
}

}  // namespace grainflow::dem
