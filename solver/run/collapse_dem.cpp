#include "grainflow/solver/run/collapse_dem.hpp"

#include "dem_case.hpp"
#include "run_loop.hpp"

namespace grainflow::run {
namespace {

class OneProcessDem final : public CollapseDem {
 public:
  OneProcessDem(const dem::EngineConfig& cfg, const dem::MaterialSet& mats, dem::ParticleStore grains)
      : engine_(cfg, mats, std::move(grains)) {}
  double time() const override { return engine_.time(); }
  double dt() const override { return engine_.config().dt; }
  std::uint64_t steps() const override { return engine_.stats().steps; }
  void run(std::uint64_t steps) override { engine_.run(steps); }
  const dem::ParticleStore& particles() override { return engine_.particles(); }
  dem::EngineState capture_state() override { return engine_.capture_state(); }
  double max_overlap_ratio() override { return engine_.stats().max_overlap_ratio; }
  std::vector<std::string> warnings() const override { return engine_.warnings(); }
  dem::Engine* engine() override { return &engine_; }
  Layout layout() const override { return {}; }

 private:
  dem::Engine engine_;
};

}  // namespace

collapse::GrainState grain_state(const dem::ParticleStore& p) {
  return {p.x, p.y, p.z, p.radius, p.vx, p.vy, p.vz, p.mass, p.wx, p.wy, p.wz};
}

collapse::GrainSeries CollapseDem::measure_grains(const collapse::ProfileSettings& settings) {
  return collapse::measure_grains(grain_state(particles()), settings);
}

std::unique_ptr<CollapseDem> one_process_dem(const dem::EngineConfig& cfg, const dem::MaterialSet& mats,
                                             dem::ParticleStore grains, const dem::EngineState* resumed) {
  // A resumed engine is built over the checkpoint's grains and then given their state, so that a fresh and a
  // resumed run share the constructor's set-up.
  auto d = std::make_unique<OneProcessDem>(cfg, mats, resumed ? resumed->particles : std::move(grains));
  if (resumed)
    restore_or_mismatch([&] { d->engine()->restore_state(*resumed); });
  else
    d->engine()->set_time(0.0);
  return d;
}

CollapseDemSetup collapse_dem_setup(const api::JobSpec& spec, int threads) {
  const dem::PackingConfig packing = packing_config(spec, threads);
  return {collapse_config(spec, packing, threads), dem::packing_materials(packing, false)};
}

}  // namespace grainflow::run
