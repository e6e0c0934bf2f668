// Cross-field rules: each rule has a case that triggers it and names the field; presets pass clean.
#include <gtest/gtest.h>

#include "grainflow/api/presets.hpp"
#include "grainflow/api/spec_io.hpp"
#include "grainflow/api/validation.hpp"

namespace grainflow::api {
namespace {

JobSpec preset(const char* name) {
  JobSpec s;
  EXPECT_TRUE(make_preset(name, s));
  return s;
}

const FieldIssue* find(const std::vector<FieldIssue>& list, const std::string& field) {
  for (const auto& i : list)
    if (i.field == field) return &i;
  return nullptr;
}

void expect_error(const JobSpec& s, const std::string& field, const std::string& fragment,
                  const ValidationLimits& limits = {}) {
  const auto report = validate(s, limits);
  const FieldIssue* e = find(report.errors, field);
  ASSERT_NE(e, nullptr) << "expected an error on '" << field << "', got " << report.to_json().dump(2);
  EXPECT_NE(e->message.find(fragment), std::string::npos) << e->message;
  EXPECT_EQ(e->message.rfind(field.empty() ? "" : field + ":", 0), 0u) << "message must start with the field";
}

void expect_warning(const JobSpec& s, const std::string& field) {
  const auto report = validate(s);
  EXPECT_TRUE(report.ok()) << report.to_json().dump(2);
  EXPECT_NE(find(report.warnings, field), nullptr) << report.to_json().dump(2);
}

TEST(Validation, PaperPresetsAreValidWithoutWarnings) {
  for (const char* name : {"D1", "D2", "S1", "S2", "dam_break"}) {
    const auto report = validate(preset(name));
    EXPECT_TRUE(report.ok()) << name << report.to_json().dump(2);
    EXPECT_TRUE(report.warnings.empty()) << name << report.to_json().dump(2);
  }
}

TEST(Validation, SettlingPresetWarnsAboutItsSmallCellsLikeThePaper) {
  // Paper 4.2 uses cells of 2.5 d: legal but below the ~3 d of unresolved CFD-DEM, hence a warning.
  expect_warning(preset("settling"), "numerics.cell_size");
}

TEST(Validation, ColumnMustFitInTheTank) {
  auto s = preset("D1");
  s.column.l0 = 0.2995;
  expect_error(s, "column.l0", "does not fit in tank.length");
  s = preset("D1");
  s.column.h0 = 0.15;
  expect_error(s, "column.h0", "tank.height");
}

TEST(Validation, ColumnMustHoldSeveralGrains) {
  auto s = preset("D1");
  s.column.l0 = 0.002;
  expect_error(s, "column.l0", "fewer than 4 grains");
  s = preset("D1");
  s.column.h0 = 0.002;
  expect_error(s, "column.h0", "fewer than 4 grains");
}

TEST(Validation, GrainsMustFitTheSlabOrTheWalls) {
  auto s = preset("D1");
  s.tank.width = 0.0015;  // < 2 d
  expect_error(s, "tank.width", "periodic image");
  s = preset("D1");
  s.tank.width = 0.0030;  // between 2 d and 5 d
  expect_warning(s, "tank.width");
  s = preset("D1");
  s.tank.sides = api::tank_sides::walls;
  s.tank.width = 0.0005;
  expect_error(s, "grains.diameter", "larger than tank.width");
}

TEST(Validation, WaterMustCoverASubmergedColumnAndLeaveAir) {
  auto s = preset("S1");
  s.fluid.depth = 0.03;
  expect_error(s, "fluid.depth", "cover the column");
  s = preset("S1");
  s.fluid.depth = 0.15;
  expect_error(s, "fluid.depth", "air above");
}

TEST(Validation, FillFrictionAboveFrictionWarns) {
  auto s = preset("D1");
  s.column.fill_friction = 0.8;
  expect_warning(s, "column.fill_friction");
}

TEST(Validation, SettlingRules) {
  auto s = preset("settling");
  s.fluid.depth = 0.0;
  expect_error(s, "fluid.depth", "needs water");
  s = preset("settling");
  s.settling.release_height = 0.0039;
  expect_error(s, "settling.release_height", "not inside tank.height");
  s = preset("settling");
  s.grains.diameter = 0.0045;
  s.numerics.cell_size = 0.001;
  expect_error(s, "grains.diameter", "cross-section");
}

TEST(Validation, DamBreakRules) {
  auto s = preset("dam_break");
  s.dam_break.width = 0.6;
  expect_error(s, "dam_break.width", "tank.length");
  s = preset("dam_break");
  s.dam_break.height = 0.3;
  expect_error(s, "dam_break.height", "tank.height");
  s = preset("dam_break");
  s.fluid.depth = 0.3;
  expect_error(s, "fluid.depth", "tank.height");
}

TEST(Validation, DemStepAgainstRayleighTime) {
  auto s = preset("D1");
  s.numerics.dem_dt_rayleigh_fraction = 0.3;
  expect_warning(s, "numerics.dem_dt_rayleigh_fraction");
  s.numerics.dem_dt_rayleigh_fraction = 0.7;
  expect_error(s, "numerics.dem_dt_rayleigh_fraction", "Rayleigh time");
  s = preset("D1");
  s.numerics.dem_dt = 1e-5;  // T_R = 1.59e-5 s for d = 0.8 mm: 63%
  expect_error(s, "numerics.dem_dt", "at most 60%");
  s.numerics.dem_dt = 2e-6;  // the benchmark's step: 12.5%
  EXPECT_TRUE(validate(s).ok());
}

TEST(Validation, CellSizeAgainstGrainsAndTank) {
  auto s = preset("S1");
  s.numerics.cell_size = 0.0006;
  expect_error(s, "numerics.cell_size", "smaller than the largest grain");
  s.numerics.cell_size = 0.0016;
  expect_warning(s, "numerics.cell_size");
  s.numerics.cell_size = 0.05;
  expect_error(s, "numerics.cell_size", "fewer than 4 cells");
}

TEST(Validation, DryRunsDoNotCheckTheGrid) {
  auto s = preset("D1");
  s.numerics.cell_size = 0.0006;  // irrelevant: no fluid is solved
  EXPECT_TRUE(validate(s).ok());
  s.fluid.air_in_dry_runs = true;
  expect_error(s, "numerics.cell_size", "smaller than the largest grain");
}

TEST(Validation, CouplingIntervalNotShorterThanTheDemStep) {
  auto s = preset("S1");
  s.numerics.coupling_interval = 1e-7;
  expect_error(s, "numerics.coupling_interval", "shorter than the DEM step");
}

// numerics.ranks: the server's limit, the scenarios that run on ranks, a rank grid whose boxes are each at
// least one ghost width (d_max + skin = 1 mm for the paper's 0.8 mm beads and 0.25 d skin) wide.
TEST(Validation, RanksWithinTheLimitForADryCollapseThatTheTankCanCut) {
  auto s = preset("D1");  // the paper's slab: 0.3 m long (300 ghost widths), 4 mm wide (4)
  s.numerics.ranks = 64;
  EXPECT_TRUE(validate(s).ok()) << validate(s).to_json().dump(2);
  ValidationLimits one;
  one.max_ranks = 1;
  expect_error(s, "numerics.ranks", "above this server's limit of 1 rank per job", one);
  s.numerics.ranks = 1201;  // prime, above the 300 boxes that fit along x
  expect_error(s, "numerics.ranks", "at most 300 along x and 4 along y");
  s.numerics.ranks = 1200;  // 300 x 4
  EXPECT_TRUE(validate(s).ok());
  // A collapse in water or air: its grains run on the fluid's boxes (at least 3 cells along a cut).
  auto submerged = preset("S1");
  submerged.numerics.ranks = 2;
  EXPECT_TRUE(validate(submerged).ok()) << validate(submerged).to_json().dump(2);
  auto air = preset("D1");
  air.fluid.air_in_dry_runs = true;
  air.numerics.ranks = 2;
  EXPECT_TRUE(validate(air).ok()) << validate(air).to_json().dump(2);
  air.numerics.ranks = 1201;
  expect_error(air, "numerics.ranks", "cell fluid grid into boxes of at least 3 cells");
  auto settling = preset("settling");
  settling.numerics.ranks = 2;
  expect_error(settling, "numerics.ranks", "only the collapse and the dam break run on several ranks");
  // The dam break: its fluid grid (tiny: 53 x 1 x 26 cells, the quasi-2-D slab) cut into boxes of at least
  // 3 cells along x, so at most 17 ranks.
  JobSpec dam;
  ASSERT_TRUE(
      build_spec(SpecRequest{"dam_break", "tiny", nullptr, {"numerics.ranks=17"}, nullptr}, dam).ok());
  EXPECT_TRUE(validate(dam).ok()) << validate(dam).to_json().dump(2);
  dam.numerics.ranks = 18;
  expect_error(dam, "numerics.ranks",
               "cannot cut the 53 x 1 cell fluid grid into boxes of at least 3 cells: at most 17 along x and "
               "1 along y");
  // Fewer than 1000 grains a rank: allowed, with a warning.
  JobSpec tiny;
  ASSERT_TRUE(build_spec(SpecRequest{"D1", "tiny", nullptr, {"numerics.ranks=2"}, nullptr}, tiny).ok());
  expect_warning(tiny, "numerics.ranks");
}

// numerics.ranks_x x ranks_y: a rank grid asked for, both or neither, its product the rank count, and each of
// its boxes at least a ghost width (the dry slab: 300 along x, 4 across its 4 mm) or 3 fluid cells wide.
TEST(Validation, ARankGridAskedForIsBothFactorsOfTheRanksAndFitsTheTank) {
  auto s = preset("D1");
  s.numerics.ranks = 8;
  s.numerics.ranks_x = 2;
  s.numerics.ranks_y = 4;
  EXPECT_TRUE(validate(s).ok()) << validate(s).to_json().dump(2);
  s.numerics.ranks_y = 0;
  expect_error(s, "numerics.ranks_y", "0 (chosen by the run) while numerics.ranks_x is 2; set both");
  s.numerics.ranks_y = 3;
  expect_error(s, "numerics.ranks_x", "2 x 3 (ranks_x x ranks_y) = 6 boxes, not the numerics.ranks of 8");
  s.numerics.ranks_x = 1;
  s.numerics.ranks_y = 8;  // 8 boxes across 4 ghost widths
  expect_error(s, "numerics.ranks_x",
               "numerics.ranks_x: the rank grid 1 x 8 cannot cut the tank into boxes of at least the ghost "
               "width");
  s.numerics.ranks = 1;  // a grid on one process: only 1 x 1
  expect_error(s, "numerics.ranks_x", "not the numerics.ranks of 1");
  s.numerics.ranks_y = 1;
  EXPECT_TRUE(validate(s).ok());
  // A collapse in water: the fluid's 120 x 1 x 60 cells of the slab, boxes of at least 3 cells.
  auto submerged = preset("S1");
  submerged.numerics.ranks = 2;
  submerged.numerics.ranks_x = 2;
  submerged.numerics.ranks_y = 1;
  EXPECT_TRUE(validate(submerged).ok()) << validate(submerged).to_json().dump(2);
  submerged.numerics.ranks_x = 1;
  submerged.numerics.ranks_y = 2;
  expect_error(submerged, "numerics.ranks_x", "cell fluid grid into boxes of at least 3 cells");
}

TEST(Validation, LimitsOnGrainsCellsTimeAndMemory) {
  ValidationLimits limits;
  limits.max_grains = 10000;
  expect_error(preset("D1"), "grains.diameter", "more than the limit of 10000", limits);
  limits = {};
  limits.max_cells = 1000;
  expect_error(preset("S1"), "numerics.cell_size", "more than the limit of 1000", limits);
  limits = {};
  limits.max_simulated_time_s = 0.5;
  expect_error(preset("D1"), "numerics.end_T", "more than the limit", limits);
  auto s = preset("D1");
  s.numerics.end_time = 1.0;
  expect_error(s, "numerics.end_time", "more than the limit", limits);
  limits = {};
  limits.max_memory_bytes = 1e6;
  expect_error(preset("D1"), "", "GiB", limits);
}

TEST(Validation, SeriesLongerThanSnapshotsWarns) {
  auto s = preset("D1");
  s.output.series_interval_T = 2.0;
  expect_warning(s, "output.series_interval_T");
}

TEST(Validation, OutOfRangeValuesSetInCodeAreCaught) {
  auto s = preset("D1");
  s.grains.restitution = 1.5;
  const auto report = validate(s);
  EXPECT_NE(find(report.errors, "grains.restitution"), nullptr);
}

// An enumerated parameter is a C++ enum (job_enums.hpp): a value outside its list cannot be set in code, and
// the JSON and --set paths refuse it with the field and the allowed names.
TEST(Validation, EnumNamesOutsideTheListAreRefused) {
  auto s = preset("D1");
  const auto from_json = apply_json({{"tank", {{"sides", "open"}}}}, s);
  ASSERT_FALSE(from_json.ok());
  EXPECT_NE(from_json.to_json().dump().find("periodic, walls"), std::string::npos) << from_json.to_json();
  const auto from_set = apply_set("gate.release=slow", s);
  ASSERT_FALSE(from_set.ok());
  EXPECT_NE(from_set.to_json().dump().find("lift, instantaneous"), std::string::npos) << from_set.to_json();
  EXPECT_EQ(s.tank.sides, tank_sides::periodic);
  EXPECT_EQ(s.gate.release, gate_release::lift);
}

// fluid.drag_model takes the registered laws (solver/include/grainflow/solver/coupling/drag_models.hpp) only.
TEST(Validation, DragModelIsOneOfTheLaws) {
  auto s = preset("S1");
  ASSERT_TRUE(apply_set("fluid.drag_model=beetstra", s).ok());
  EXPECT_EQ(s.fluid.drag_model, fluid_drag_model::beetstra);
  EXPECT_TRUE(validate(s).ok()) << validate(s).to_json().dump(2);
  const auto unknown = apply_set("fluid.drag_model=wen_yu", s);
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.to_json().dump().find("di_felice, beetstra"), std::string::npos) << unknown.to_json();
}

}  // namespace
}  // namespace grainflow::api
