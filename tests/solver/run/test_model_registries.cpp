// The spec's enumerations (api/include/grainflow/api/job_parameters.def, as the enums of job_enums.hpp) and
// the solver's model registries (dem/contact/normal_models.hpp, coupling/drag_models.hpp) name the same
// models: every name a spec accepts runs, and every registered model can be asked for.
#include <gtest/gtest.h>

#include "dem_case.hpp"
#include "grainflow/api/job_enums.hpp"
#include "grainflow/api/presets.hpp"
#include "grainflow/solver/coupling/drag_models.hpp"
#include "grainflow/solver/dem/contact/normal_models.hpp"

namespace grainflow {
namespace {

TEST(ModelRegistries, EveryContactModelOfTheSpecIsRegistered) {
  const auto& names = api::EnumTraits<api::grains_contact_model>::names;
  for (const auto name : names) {
    const auto model = dem::parse_normal_model(name);
    ASSERT_TRUE(model.has_value()) << name;
    EXPECT_EQ(dem::normal_model_name(*model), name);
    api::JobSpec spec;
    ASSERT_TRUE(api::make_preset("D1", spec));
    spec.grains.contact_model = *api::parse_enum<api::grains_contact_model>(name);
    EXPECT_EQ(run::normal_model(spec), *model);
  }
  std::size_t registered = 0;
#define GRAINFLOW_COUNT_MODEL(...) ++registered;
  GRAINFLOW_FOR_EACH_NORMAL_MODEL(GRAINFLOW_COUNT_MODEL)
#undef GRAINFLOW_COUNT_MODEL
  EXPECT_EQ(registered, names.size()) << "a registered normal model missing from grains.contact_model";
}

TEST(ModelRegistries, EveryDragModelOfTheSpecIsRegistered) {
  const auto& names = api::EnumTraits<api::fluid_drag_model>::names;
  for (const auto name : names) {
    const auto model = coupling::parse_drag_model(name);
    ASSERT_TRUE(model.has_value()) << name;
    EXPECT_EQ(coupling::drag_model_name(*model), name);
  }
  std::size_t registered = 0;
#define GRAINFLOW_COUNT_MODEL(...) ++registered;
  GRAINFLOW_FOR_EACH_DRAG_MODEL(GRAINFLOW_COUNT_MODEL)
#undef GRAINFLOW_COUNT_MODEL
  EXPECT_EQ(registered, names.size()) << "a registered drag law missing from fluid.drag_model";
}

TEST(ModelRegistries, EnumNamesRoundTrip) {
  for (const auto name : api::EnumTraits<api::tank_sides>::names)
    EXPECT_EQ(api::enum_name(api::enum_from_name<api::tank_sides>(name)), name);
  EXPECT_FALSE(api::parse_enum<api::gate_release>("slow").has_value());
  EXPECT_THROW(api::enum_from_name<api::scenario_kind>("avalanche"), std::invalid_argument);
  EXPECT_EQ(api::EnumTraits<api::scenario_kind>::names.size(), 3u);
  EXPECT_EQ(api::enum_name(api::scenario_kind::dam_break), "dam_break");
}

}  // namespace
}  // namespace grainflow
