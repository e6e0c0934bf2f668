#pragma once
// The registry of drag laws: a job spec names one (fluid.drag_model), the coupling's per-grain loop is
// compiled for each (through with_drag_model, no call through a pointer per grain) and picks one per run.
// A law is a struct with kName, kDescription and a static coefficient(d, rho_f, mu_f, alpha_f, |du|) that
// returns a DragCoefficient (drag_coefficient.hpp). A new law is its own header (see beetstra_drag.hpp) plus
// one line here, its name in the allowed list of fluid.drag_model (api/include/grainflow/api/
// job_parameters.def) and the regenerated api/job.schema.json.
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

#include "grainflow/solver/coupling/beetstra_drag.hpp"
#include "grainflow/solver/coupling/di_felice_drag.hpp"
#include "grainflow/solver/model_registry.hpp"

namespace grainflow::coupling {

// X(enumerator, law)
#define GRAINFLOW_FOR_EACH_DRAG_MODEL(X) \
  X(di_felice, DiFeliceDrag)             \
  X(beetstra, BeetstraDrag)

enum class DragModel : std::uint8_t {
#define GRAINFLOW_DRAG_ENUMERATOR(e, law) e,
  GRAINFLOW_FOR_EACH_DRAG_MODEL(GRAINFLOW_DRAG_ENUMERATOR)
#undef GRAINFLOW_DRAG_ENUMERATOR
};

#define GRAINFLOW_DRAG_LAW(e, law) , law
using DragModels = ModelRegistry<DragModel GRAINFLOW_FOR_EACH_DRAG_MODEL(GRAINFLOW_DRAG_LAW)>;
#undef GRAINFLOW_DRAG_LAW

inline std::string_view drag_model_name(DragModel m) {
  return DragModels::name(m);
}
inline std::optional<DragModel> parse_drag_model(std::string_view name) {
  return DragModels::parse(name);
}

// One line for result metadata, e.g. "Beetstra, van der Hoef & Kuipers (2007) drag".
inline std::string_view drag_model_description(DragModel m) {
  return DragModels::visit(m, [](auto law) { return std::string_view(decltype(law)::kDescription); });
}

// parse_drag_model, throwing std::invalid_argument for an unknown name.
inline DragModel drag_model_from_name(std::string_view name) {
  if (const auto m = parse_drag_model(name)) return *m;
  throw std::invalid_argument("fluid.drag_model: unknown model \"" + std::string(name) + "\"");
}

// Calls f(Law{}) with the law of model m: the choice made once, outside the loop over the grains.
template <class F>
decltype(auto) with_drag_model(DragModel m, F&& f) {
  return DragModels::visit(m, std::forward<F>(f));
}

// One coefficient with the law of model m (a switch per call: for references and reports, not per grain).
inline DragCoefficient drag_coefficient(DragModel m, double d, double rho_f, double mu_f, double alpha_f,
                                        double slip_speed) {
  return with_drag_model(m, [&](auto law) { return law.coefficient(d, rho_f, mu_f, alpha_f, slip_speed); });
}

}  // namespace grainflow::coupling
