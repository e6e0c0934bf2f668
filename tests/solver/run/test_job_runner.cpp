// The job runner on `tiny` dry collapses (<= 2000 grains): result layout, determinism, cancellation,
// and clear refusals of what this build cannot run.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>

#include "grainflow/api/presets.hpp"
#include "grainflow/api/spec_io.hpp"
#include "grainflow/solver/io/result_file.hpp"
#include "grainflow/solver/run/job_runner.hpp"
#include "packing_cache.hpp"

namespace grainflow::run {
namespace {

std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("grainflow-run-" + std::to_string(::getpid()) + "-" + name);
}

api::JobSpec tiny(const char* preset, double end_T) {
  api::SpecRequest request{preset, "tiny", nullptr, {"numerics.end_T=" + std::to_string(end_T)}, nullptr};
  api::JobSpec spec;
  EXPECT_TRUE(api::build_spec(request, spec).ok());
  return spec;
}

RunOptions options_for(const std::filesystem::path& out) {
  RunOptions o;
  o.output = out;
  o.threads = 2;
  o.packing_cache_dir = GRAINFLOW_TEST_CACHE;  // shared by the tests: the packing is made once
  return o;
}

TEST(JobRunner, TinyDryCollapseWritesACompleteResult) {
  const auto spec = tiny("D1", 1.5);
  const auto out = temp_file("d1.h5");
  std::vector<Progress> progress;
  auto options = options_for(out);
  options.progress_interval_s = 0.0;
  options.on_progress = [&](const Progress& p) { progress.push_back(p); };
  const RunSummary summary = run_job(spec, options);
  EXPECT_EQ(summary.status, "succeeded");
  EXPECT_GT(summary.grains, 1000);
  EXPECT_LE(summary.grains, 2000);
  // The packing reaches phi0 within +-0.01 (paper: 0.61 +- 0.005).
  EXPECT_NEAR(summary.phi0_achieved, spec.column.phi0, 0.01);
  EXPECT_NEAR(summary.final_T, 1.5, 1e-3);
  ASSERT_FALSE(progress.empty());
  EXPECT_EQ(progress.front().phase, "packing");
  EXPECT_EQ(progress.back().phase, "writing");

  ASSERT_TRUE(std::filesystem::exists(out));
  io::ResultReader r(out);
  EXPECT_EQ(api::spec_hash(spec), r.string_attribute("spec_hash"));
  EXPECT_EQ(r.string_attribute("status"), "succeeded");
  EXPECT_EQ(nlohmann::json::parse(r.string_attribute("spec")), api::to_json(spec));
  const auto names = r.series_names();
  const auto T = r.series("T");
  ASSERT_GE(T.size(), 15u);  // every 0.1 T to 1.5
  for (const auto& name : names) {
    EXPECT_EQ(r.series(name).size(), T.size()) << name;
    EXPECT_FALSE(r.series_units(name).empty()) << name;
  }
  for (std::size_t i = 1; i < T.size(); ++i) EXPECT_GT(T[i], T[i - 1]);
  // At T = 0 the column is intact: runout 0 within the front's resolution of one bin (2 d = 8 mm = 0.08 l0),
  // height h0 within one slice (d/2), mean volume fraction ~ phi0 (wall layers are looser: within 5%).
  const auto runout = r.series("runout_over_l0");
  EXPECT_NEAR(runout.front(), 0.0, 0.08);
  EXPECT_NEAR(r.series("max_height").front(), spec.column.h0, 0.5 * spec.grains.diameter);
  EXPECT_NEAR(r.series("phi_mean_over_phi0").front(), 1.0, 0.05);
  // By T = 1.5 the front has moved (a = 0.5 collapses at once when the gate opens).
  EXPECT_GT(runout.back(), 0.1);
  EXPECT_GT(r.snapshot_count(), 1u);

  // The local solid fraction over phi0 (paper Fig. 14) on the CFD grid, dry runs too: it is solid_fraction
  // over the packing's phi0, and inside the intact column at T = 0 it is 1 on average. Cells touching the
  // floor, the end wall, the gate or the surface are left out (wall layers are looser); the 5% tolerance is
  // the one of the mean volume fraction above.
  std::vector<std::size_t> dims;
  const auto local = r.dataset("snapshots/0/fields/solid_fraction_over_phi0", &dims);
  const auto solid = r.dataset("snapshots/0/fields/solid_fraction");
  ASSERT_EQ(dims.size(), 3u);
  ASSERT_EQ(local.size(), solid.size());
  for (std::size_t c = 0; c < local.size(); ++c)
    ASSERT_DOUBLE_EQ(local[c], solid[c] / summary.phi0_achieved) << "cell " << c;
  const std::size_t nz = dims[0], ny = dims[1], nx = dims[2];
  const double dx = spec.tank.length / static_cast<double>(nx),
               dz = spec.tank.height / static_cast<double>(nz);
  double inside = 0.0, outside_max = 0.0;
  std::size_t inside_cells = 0;
  for (std::size_t k = 0; k < nz; ++k)
    for (std::size_t j = 0; j < ny; ++j)
      for (std::size_t i = 0; i < nx; ++i) {
        const double x0 = static_cast<double>(i) * dx, z0 = static_cast<double>(k) * dz;
        const double v = local[(k * ny + j) * nx + i];
        if (x0 >= dx && x0 + dx <= spec.column.l0 - dx && z0 >= dz && z0 + dz <= spec.column.h0 - 0.5 * dz) {
          inside += v;
          ++inside_cells;
        }
        if (x0 >= spec.column.l0 + 2.0 * spec.grains.diameter) outside_max = std::max(outside_max, v);
      }
  ASSERT_GT(inside_cells, 0u);
  std::printf("T = 0: solid fraction over phi0 in %zu column cells %.4f\n", inside_cells,
              inside / static_cast<double>(inside_cells));
  EXPECT_NEAR(inside / static_cast<double>(inside_cells), 1.0, 0.05);
  EXPECT_EQ(outside_max, 0.0) << "grains ahead of the gate at T = 0";
  std::filesystem::remove(out);
}

TEST(JobRunner, SameSpecAndThreadsGiveBitwiseIdenticalSeries) {
  auto spec = tiny("D2", 0.6);
  spec.output.snapshot_interval_T = 0.25;
  const auto a = temp_file("a.h5"), b = temp_file("b.h5");
  run_job(spec, options_for(a));
  run_job(spec, options_for(b));
  io::ResultReader ra(a), rb(b);
  for (const auto& name : ra.series_names()) EXPECT_EQ(ra.series(name), rb.series(name)) << name;
  ASSERT_EQ(ra.snapshot_count(), rb.snapshot_count());
  const std::string last = "snapshots/" + std::to_string(ra.snapshot_count() - 1) + "/particles/position";
  EXPECT_EQ(ra.dataset(last), rb.dataset(last));
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

TEST(JobRunner, CancellationStopsWithinASecondAndKeepsThePartialResult) {
  const auto spec = tiny("D1", 4.0);
  const auto out = temp_file("cancel.h5");
  std::atomic<bool> cancel{false};
  auto options = options_for(out);
  options.cancel = &cancel;
  options.progress_interval_s = 0.2;
  std::chrono::steady_clock::time_point requested;
  options.on_progress = [&](const Progress& p) {
    if (p.phase == "collapse" && p.T > 0.3 && !cancel) {
      requested = std::chrono::steady_clock::now();
      cancel = true;
    }
  };
  const auto summary = run_job(spec, options);
  const double latency = std::chrono::duration<double>(std::chrono::steady_clock::now() - requested).count();
  EXPECT_EQ(summary.status, "cancelled");
  EXPECT_LT(latency, 1.0) << "the runner must honour cancellation within one second";
  EXPECT_LT(summary.final_T, 4.0);
  io::ResultReader r(out);
  EXPECT_EQ(r.string_attribute("status"), "cancelled");
  EXPECT_GE(r.series("T").size(), 1u);
  std::filesystem::remove(out);
}

// A packing cut by a cancel in its restore leaves its checkpoint in the packing cache; the next run of the
// same spec continues from it, says so, removes it once the packing is stored, and stores bitwise the packing
// of a run that was never cut (the same bytes in the cache file).
TEST(JobRunner, APackingCutByACancelContinuesFromItsCheckpoint) {
  const auto spec = tiny("D1", 0.05);
  const auto cut_cache = temp_file("cut-cache"), uncut_cache = temp_file("uncut-cache");
  const auto out = temp_file("cut.h5");
  std::filesystem::remove_all(cut_cache);
  std::filesystem::remove_all(uncut_cache);
  std::atomic<bool> cancel{false};
  auto options = options_for(out);
  options.packing_cache_dir = cut_cache;
  options.packing_checkpoint_interval_s = 0.0;  // at every check
  options.progress_interval_s = 0.0;
  options.cancel = &cancel;
  options.on_progress = [&](const Progress& p) {
    if (p.packing.is_object() && p.packing.value("stage", "") == "restore") cancel = true;
  };
  const auto cut = run_job(spec, options);
  EXPECT_EQ(cut.status, "cancelled");
  const std::string key = packing_key(spec);
  const auto checkpoint = cut_cache / (key + ".packing-checkpoint");
  ASSERT_TRUE(std::filesystem::exists(checkpoint));
  EXPECT_FALSE(std::filesystem::exists(cut_cache / (key + ".packing")));

  std::vector<std::string> notices;
  options.cancel = nullptr;
  options.on_progress = nullptr;
  options.on_notice = [&](const std::string& m) { notices.push_back(m); };
  const auto resumed = run_job(spec, options);
  EXPECT_EQ(resumed.status, "succeeded");
  ASSERT_EQ(notices.size(), 1u);
  EXPECT_NE(notices[0].find("continues from its checkpoint at step"), std::string::npos) << notices[0];
  EXPECT_FALSE(std::filesystem::exists(checkpoint));

  auto uncut_options = options_for(out);
  uncut_options.packing_cache_dir = uncut_cache;
  const auto uncut = run_job(spec, uncut_options);
  EXPECT_EQ(uncut.status, "succeeded");
  EXPECT_EQ(resumed.phi0_achieved, uncut.phi0_achieved);
  auto bytes = [](const std::filesystem::path& f) {
    std::ifstream in(f, std::ios::binary);
    return std::string{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  };
  const std::string a = bytes(cut_cache / (key + ".packing")), b = bytes(uncut_cache / (key + ".packing"));
  EXPECT_GT(a.size(), 1000u);
  EXPECT_TRUE(a == b) << "the continued packing differs from the uncut one";
  // A damaged checkpoint is not used: the packing starts again, with a notice saying why.
  std::filesystem::remove(cut_cache / (key + ".packing"));
  std::filesystem::remove(cut_cache / (key + ".json"));
  { std::ofstream(checkpoint, std::ios::binary) << "GFPACKCK and nothing else"; }
  notices.clear();
  options.packing_checkpoint_interval_s = 600.0;
  const auto again = run_job(spec, options);
  EXPECT_EQ(again.status, "succeeded");
  ASSERT_EQ(notices.size(), 1u);
  EXPECT_NE(notices[0].find("was not used"), std::string::npos) << notices[0];
  EXPECT_EQ(again.phi0_achieved, uncut.phi0_achieved);
  std::filesystem::remove_all(cut_cache);
  std::filesystem::remove_all(uncut_cache);
  std::filesystem::remove(out);
}

TEST(JobRunner, WalledSlabKeepsTheGrainsBetweenTheWalls) {
  auto walled = tiny("D1", 1.5);
  walled.tank.sides = api::tank_sides::walls;
  const auto periodic = tiny("D1", 1.5);
  const auto out_walls = temp_file("walls.h5"), out_periodic = temp_file("periodic.h5");
  const RunSummary w = run_job(walled, options_for(out_walls));
  const RunSummary p = run_job(periodic, options_for(out_periodic));
  ASSERT_EQ(w.status, "succeeded");
  // Reported, not asserted: at this resolution the two fronts differ by less than one profile bin (2 d).
  std::printf("walled slab: %lld grains, phi0 %.4f; T = 1.5 runout/l0 walls %.3f, periodic %.3f\n",
              static_cast<long long>(w.grains), w.phi0_achieved, w.final_runout_over_l0,
              p.final_runout_over_l0);
  // The same column volume and phi0 target: the same number of grains.
  EXPECT_EQ(w.grains, p.grains);
  // A 5 d slab between walls is all wall layers: phi0 over its width falls short of the target, and the
  // summary says so (the +-0.01 criterion is for the interior, which needs a slab >= 12 d wide).
  if (std::abs(w.phi0_achieved - walled.column.phi0) > 0.01) {
    bool warned = false;
    for (const auto& text : w.warnings) warned = warned || text.find("the packing reached phi0") == 0;
    EXPECT_TRUE(warned) << "phi0 " << w.phi0_achieved << " without a warning";
  }
  // Every grain stays between the walls, overlapping one by at most the 1 % of d the DEM acceptance criterion
  // allows.
  io::ResultReader r(out_walls);
  const double d = walled.grains.diameter, radius = 0.5 * d;
  for (std::size_t k : {std::size_t{0}, r.snapshot_count() - 1}) {
    const auto xyz = r.dataset("snapshots/" + std::to_string(k) + "/particles/position");
    ASSERT_EQ(xyz.size(), 3u * static_cast<std::size_t>(w.grains));
    double lowest = 1.0, highest = -1.0;
    for (std::size_t i = 1; i < xyz.size(); i += 3)
      lowest = std::min(lowest, xyz[i]), highest = std::max(highest, xyz[i]);
    EXPECT_GE(lowest - radius, -0.01 * d) << "snapshot " << k;
    EXPECT_LE(highest + radius, walled.tank.width + 0.01 * d) << "snapshot " << k;
  }
  std::filesystem::remove(out_walls);
  std::filesystem::remove(out_periodic);
}

TEST(JobRunner, AirOverADryCollapseBarelyChangesItsRunout) {
  // The paper neglects the air in its dry runs (DEM only). With fluid.air_in_dry_runs the air is solved and
  // coupled like water (drag, pressure gradient): the grain/air density ratio is 2500, so the runout at T
  // = 1.5 should stay within the front's resolution of one profile bin (2 d) of the DEM-only run.
  const auto dry_spec = tiny("D1", 1.5);
  auto air_spec = dry_spec;
  air_spec.fluid.air_in_dry_runs = true;
  EXPECT_TRUE(preflight(air_spec)["runnable"].get<bool>());
  const auto out_dry = temp_file("dry.h5"), out_air = temp_file("air.h5");
  const RunSummary dry = run_job(dry_spec, options_for(out_dry));
  const RunSummary air = run_job(air_spec, options_for(out_air));
  ASSERT_EQ(air.status, "succeeded");
  std::printf("T = 1.5: runout (L - L0)/L0 DEM only %.4f, with air %.4f\n", dry.final_runout_over_l0,
              air.final_runout_over_l0);
  EXPECT_NEAR(air.final_runout_over_l0, dry.final_runout_over_l0,
              2.0 * dry_spec.grains.diameter / dry_spec.column.l0);
  io::ResultReader r(out_air);
  EXPECT_NE(r.string_attribute("coupling"), "");  // the CFD-DEM force model is recorded
  const auto names = r.series_names();
  EXPECT_EQ(std::count(names.begin(), names.end(), "water_surface_max"), 0) << "no water, no water series";
  std::vector<std::size_t> dims;
  const auto water = r.dataset("snapshots/1/fields/alpha_water", &dims);
  EXPECT_EQ(*std::max_element(water.begin(), water.end()), 0.0) << "only air in the tank";
  const auto speed = r.dataset("snapshots/" + std::to_string(r.snapshot_count() - 1) + "/fields/velocity");
  double air_max = 0.0;
  for (double v : speed) air_max = std::max(air_max, std::abs(v));
  EXPECT_GT(air_max, 0.0) << "the collapsing grains set the air in motion";
  for (const auto& out : {out_dry, out_air}) {
    std::filesystem::remove(out);
    auto xmf = out;
    std::filesystem::remove(xmf.replace_extension(".xmf"));
  }
}

// The pre-flight names a packing target the calibrated fill cannot reach, with the reachable range, before
// any packing runs; a target inside it, or an explicit fill friction, gets no such warning.
TEST(JobRunner, PreflightWarnsOfAPackingTargetTheFillCannotReach) {
  auto spec = tiny("D1", 1.0);
  auto warnings_on_phi0 = [](const nlohmann::json& p) {
    std::string all;
    for (const auto& w : p["warnings"])
      if (w["field"] == "column.phi0") all += w["message"].get<std::string>();
    return all;
  };
  EXPECT_EQ(warnings_on_phi0(preflight(spec)), "");  // the presets' 0.61
  spec.column.phi0 = 0.52;
  const std::string loose = warnings_on_phi0(preflight(spec));
  EXPECT_NE(loose.find("outside what the calibrated fill reaches"), std::string::npos) << loose;
  EXPECT_NE(loose.find("0.561"), std::string::npos) << loose;  // names the range (dem::reachable_phi_range)
  spec.column.fill_friction = 0.5;
  EXPECT_EQ(warnings_on_phi0(preflight(spec)), "");
  spec.column.fill_friction.reset();
  spec.column.phi0 = 0.56;  // within 0.01 of the range's end
  EXPECT_EQ(warnings_on_phi0(preflight(spec)), "");
}

}  // namespace
}  // namespace grainflow::run
