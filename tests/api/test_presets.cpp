// Presets: the paper's Table 1 values, round trip through JSON, and the resolution scaling.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "grainflow/api/estimate.hpp"
#include "grainflow/api/presets.hpp"
#include "grainflow/api/spec_io.hpp"

namespace grainflow::api {
namespace {

TEST(Presets, TableOneGeometry) {
  // Paper Table 1: l0, h0, a, hf.
  struct Row {
    const char* name;
    double l0, h0, a, hf;
  };
  for (const Row& r : {Row{"D1", 0.0975, 0.049, 0.50, 0.0}, Row{"D2", 0.0575, 0.084, 1.46, 0.0},
                       Row{"S1", 0.0975, 0.049, 0.50, 0.07}, Row{"S2", 0.0575, 0.084, 1.46, 0.10}}) {
    JobSpec s;
    ASSERT_TRUE(make_preset(r.name, s));
    EXPECT_DOUBLE_EQ(s.column.l0, r.l0);
    EXPECT_DOUBLE_EQ(s.column.h0, r.h0);
    EXPECT_NEAR(estimate(s).aspect_ratio, r.a, 0.01) << r.name;  // Table 1 rounds a to 2 decimals
    EXPECT_DOUBLE_EQ(s.fluid.depth, r.hf);
    EXPECT_DOUBLE_EQ(s.grains.diameter, 0.0008);
    EXPECT_DOUBLE_EQ(s.column.phi0, 0.61);
    EXPECT_DOUBLE_EQ(s.grains.youngs_modulus, 5e7);  // softened from 60 GPa, see presets.cpp
    EXPECT_EQ(enum_name(s.scenario.preset), r.name);
  }
  JobSpec unknown;
  EXPECT_FALSE(make_preset("D3", unknown));
}

TEST(Presets, LooseAndDenseVariantsDifferFromTheirBaseOnlyInPhi0) {
  // Rondon et al. (2011): loose ~0.55 (0.56 here, the loosest the fill reaches at rest), dense ~0.60; every
  // resolution keeps the base preset's grains.
  struct Row {
    const char *name, *base;
    double phi0;
  };
  for (const Row& r :
       {Row{"S1-loose", "S1", 0.56}, Row{"S1-dense", "S1", 0.60}, Row{"D1-loose", "D1", 0.56}}) {
    for (const char* resolution : {"paper", "coarse", "tiny"}) {
      JobSpec variant, base;
      ASSERT_TRUE(build_spec({r.name, resolution, nullptr, {}, nullptr}, variant).ok()) << r.name;
      ASSERT_TRUE(build_spec({r.base, resolution, nullptr, {}, nullptr}, base).ok()) << r.base;
      EXPECT_DOUBLE_EQ(variant.column.phi0, r.phi0) << r.name << " " << resolution;
      EXPECT_DOUBLE_EQ(variant.grains.diameter, base.grains.diameter) << r.name << " " << resolution;
      std::string label(r.name);
      std::replace(label.begin(), label.end(), '-', '_');
      EXPECT_EQ(enum_name(variant.scenario.preset), label);
      variant.column.phi0 = base.column.phi0;
      variant.scenario.preset = base.scenario.preset;
      EXPECT_EQ(variant, base) << r.name << " " << resolution;
    }
  }
}

TEST(Presets, PaperSlabHoldsAbout43kGrains) {
  // The DEM reference case: the D1 column in a 4 mm slab of 0.8 mm grains at phi0 = 0.61, ~43k grains.
  JobSpec s;
  make_preset("D1", s);
  EXPECT_NEAR(static_cast<double>(estimate(s).grains), 43500.0, 500.0);
}

TEST(Presets, EveryPresetAndResolutionRoundTripsThroughJson) {
  for (const auto& p : preset_list()) {
    for (const char* resolution : {"paper", "coarse", "tiny"}) {
      SpecRequest request;
      request.preset = std::string(p.name);
      request.resolution = resolution;
      JobSpec spec;
      const auto report = build_spec(request, spec);
      EXPECT_TRUE(report.ok()) << p.name << " " << resolution << report.to_json().dump(2);
      const auto text = to_json(spec).dump();
      JobSpec back;
      EXPECT_TRUE(apply_json(nlohmann::json::parse(text), back).ok());
      EXPECT_EQ(back, spec) << p.name << " " << resolution;
      EXPECT_EQ(spec_hash(back), spec_hash(spec));
      EXPECT_EQ(enum_name(spec.scenario.resolution), resolution);
    }
  }
}

TEST(Presets, TinyCollapsesHoldAtMost2000Grains) {
  for (const char* name : {"D1", "D2", "S1", "S2"}) {
    SpecRequest request{name, "tiny", nullptr, {}, nullptr};
    JobSpec spec;
    ASSERT_TRUE(build_spec(request, spec).ok());
    const auto e = estimate(spec);
    EXPECT_LE(e.grains, 2000) << name;
    EXPECT_GE(e.grains, 1000) << name << ": tiny should not be needlessly coarse";
    EXPECT_LE(spec.numerics.end_T, 4.0);
    EXPECT_NEAR(spec.tank.width / spec.grains.diameter, 5.0, 1e-9) << "slab stays 5 d wide";
    EXPECT_NEAR(spec.numerics.cell_size / spec.grains.diameter, 3.125, 1e-9) << "cells stay 3.125 d";
  }
}

TEST(Presets, CoarseTriplesTheGrainSize) {
  SpecRequest request{"S1", "coarse", nullptr, {}, nullptr};
  JobSpec spec;
  ASSERT_TRUE(build_spec(request, spec).ok());
  EXPECT_DOUBLE_EQ(spec.grains.diameter, 0.0024);
  EXPECT_DOUBLE_EQ(spec.tank.width, 0.012);
  EXPECT_DOUBLE_EQ(spec.numerics.cell_size, 0.0075);
  EXPECT_DOUBLE_EQ(spec.column.l0, 0.0975) << "the geometry of the column is kept";
}

TEST(Presets, DamBreakResolutionsScaleTheGrid) {
  for (auto [resolution, cells_over_height] :
       {std::pair{"paper", 40.0}, std::pair{"coarse", 20.0}, std::pair{"tiny", 10.0}}) {
    SpecRequest request{"dam_break", resolution, nullptr, {}, nullptr};
    JobSpec spec;
    ASSERT_TRUE(build_spec(request, spec).ok());
    // 210 x 105 cells in the 0.6 x 0.3 m tank put 40.005 cells over the 2a = 0.1143 m column (the dam-break
    // criterion: >= 40 cells over the column).
    const double cells = spec.dam_break.height / spec.numerics.cell_size;
    EXPECT_GE(cells, cells_over_height) << resolution;
    EXPECT_LT(cells, 1.001 * cells_over_height) << resolution;
    EXPECT_NEAR(spec.tank.width, spec.numerics.cell_size, 1e-12) << "one cell across: 2-D";
  }
}

TEST(Presets, OverridesApplyAfterTheResolution) {
  SpecRequest request{"D1", "tiny", nullptr, {"grains.diameter=0.005", "numerics.seed=7"}, nullptr};
  JobSpec spec;
  ASSERT_TRUE(build_spec(request, spec).ok());
  EXPECT_DOUBLE_EQ(spec.grains.diameter, 0.005);
  EXPECT_EQ(spec.numerics.seed, 7);
}

TEST(Presets, BuildSpecReportsEveryProblem) {
  SpecRequest request{"D1",
                      "tiny",
                      nlohmann::json::parse(R"({"grains": {"densty": 1}})"),
                      {"column.phi0=0.9", "fluid.depth=0.01"},
                      nullptr};
  JobSpec spec;
  const auto report = build_spec(request, spec);
  EXPECT_EQ(report.errors.size(), 3u) << report.to_json().dump(2);  // unknown field, range, cross-field rule
  SpecRequest bad_preset{"D9", "paper", nullptr, {}, nullptr};
  EXPECT_FALSE(build_spec(bad_preset, spec).ok());
  SpecRequest bad_resolution{"D1", "fine", nullptr, {}, nullptr};
  EXPECT_FALSE(build_spec(bad_resolution, spec).ok());
}

TEST(Presets, RequestFormAndPlainSpecBodies) {
  SpecRequest request;
  EXPECT_TRUE(request_from_json(nlohmann::json::parse(R"({"preset": "S2", "resolution": "tiny",
                                                          "set": {"numerics.seed": 3}})"),
                                request)
                  .ok());
  EXPECT_EQ(request.preset, "S2");
  JobSpec spec;
  ASSERT_TRUE(build_spec(request, spec).ok());
  EXPECT_EQ(spec.numerics.seed, 3);
  EXPECT_DOUBLE_EQ(spec.fluid.depth, 0.10);

  EXPECT_TRUE(request_from_json(nlohmann::json::parse(R"({"grains": {"diameter": 0.001}})"), request).ok());
  EXPECT_TRUE(request.preset.empty());
  EXPECT_FALSE(request_from_json(nlohmann::json::parse(R"({"preset": "D1", "extra": 1})"), request).ok());
  EXPECT_FALSE(request_from_json(nlohmann::json::parse(R"({"preset": 1})"), request).ok());
  EXPECT_FALSE(request_from_json(nlohmann::json::parse("[]"), request).ok());
}

}  // namespace
}  // namespace grainflow::api
