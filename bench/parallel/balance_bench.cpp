// grainflow-bench-parallel-balance: the work imbalance a run on R ranks would have, measured through a whole
// collapse run in one process, without R ranks. The run is the job spec's own (preset, resolution, --set
// overrides; packed or loaded from the packing cache, run to its end time or rest by solver/run's run loop).
// After every list rebuild of its engine (the one-process counterpart of a migration: the same
// half-skin displacement test) and for each rank grid asked for, it does what a run on ranks does at each
// migration (parallel::DistributedDem):
// - the imbalance (max / mean over the boxes of the grains' work, dem::grain_work: 1 + list entries) under
//   the cuts placed at the previous rebuild: the worst moment of a period, since the grains have moved while
//   the boxes kept their planes;
// - new cuts at the quantiles of the work, from histograms of bin width G / 16 with every box at least G
//   wide (G = 2 r_max + skin, the ghost width): dem::histogram_cuts, as the run on ranks places them.
//   A grid written PXxPYs is cut per slab (dem::per_slab_cuts), as a dry run on ranks is; PXxPY is the brick
//   (shared y planes), as a run with water or air is on the fluid's boxes.
// Prints CSV on stdout, one row per grid:
//   grid,boxes,grains,grains_per_box,recuts,mean_imbalance,p90_imbalance,worst_imbalance,worst_T
// mean_imbalance is the step-weighted mean over the run (what the run's wall time goes with), worst_T the
// worst's T = t / sqrt(h0 / g). With --series FILE, the rows T,grid,imbalance of every rebuild.
// Usage: grainflow-bench-parallel-balance [--preset D1] [--resolution coarse] [--set path=value ...]
//        [--grids 4x4,8x8,16x16,8x8s] [--threads T] [--packing-cache DIR] [--series FILE]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "grainflow/api/presets.hpp"
#include "grainflow/solver/dem/domain_cuts.hpp"
#include "grainflow/solver/run/collapse_dem.hpp"
#include "grainflow/solver/run/job_runner.hpp"

namespace {

using namespace grainflow;

struct Grid {
  int px = 1, py = 1;
  bool per_slab = false;  // "PXxPYs": each x slab's own y planes (DistributedDemOptions::cuts_per_slab)
  dem::DomainCuts cuts;
  bool placed = false;
  std::vector<double> imbalance;  // at each rebuild after the first
  std::vector<double> weight;     // the steps of the period each imbalance closes
  std::vector<double> time;       // [s]
};

struct Measures {
  std::vector<Grid> grids;
  double ghost_width = 0.0;
  std::uint64_t last_rebuilds = 0, last_step = 0;
  std::size_t grains = 0;
};

// The cuts a run on ranks places from this work (DistributedDem::balanced_cuts_over_ranks on one rank): the
// brick of dem::histogram_cuts, or per slab dem::per_slab_cuts on each x slab's work along y.
void place_cuts(Grid& g, const dem::ParticleStore& p, const std::vector<double>& work,
                const dem::TankConfig& tank, double ghost_width) {
  dem::WorkHistograms h = dem::work_histograms(tank, ghost_width / 16.0);
  for (std::size_t i = 0; i < p.size(); ++i) dem::add_work(h, p.x[i], p.y[i], work[i]);
  const dem::DomainCutOptions opt{g.px, g.py, ghost_width, 0.0};
  g.cuts = dem::histogram_cuts(h, tank, opt);
  if (!g.per_slab) return;
  std::vector<std::vector<double>> slabs(static_cast<std::size_t>(g.px),
                                         std::vector<double>(h.y.size(), 0.0));
  for (std::size_t i = 0; i < p.size(); ++i) dem::add_slab_work(slabs, g.cuts, h, p.x[i], p.y[i], work[i]);
  g.cuts = dem::per_slab_cuts(std::move(g.cuts), slabs, h.bin_y, tank, opt);
}

// The one-process engine, stepped one step at a time so that every rebuild is seen at once.
class MeasuredDem final : public run::CollapseDem {
 public:
  MeasuredDem(std::unique_ptr<run::CollapseDem> inner, Measures& m) : inner_(std::move(inner)), m_(m) {
    const dem::ParticleStore& p = inner_->particles();
    double r_max = 0.0;
    for (double r : p.radius) r_max = std::max(r_max, r);
    m_.ghost_width = 2.0 * r_max + inner_->engine()->config().skin;
    m_.grains = p.size();
    observe(true);
  }
  double time() const override { return inner_->time(); }
  double dt() const override { return inner_->dt(); }
  std::uint64_t steps() const override { return inner_->steps(); }
  void run(std::uint64_t steps) override {
    for (std::uint64_t s = 0; s < steps; ++s) {
      inner_->run(1);
      observe(false);
    }
  }
  const dem::ParticleStore& particles() override { return inner_->particles(); }
  dem::EngineState capture_state() override { return inner_->capture_state(); }
  double max_overlap_ratio() override { return inner_->max_overlap_ratio(); }
  std::vector<std::string> warnings() const override { return inner_->warnings(); }
  dem::Engine* engine() override { return inner_->engine(); }
  Layout layout() const override { return inner_->layout(); }

 private:
  void observe(bool first) {
    const dem::Engine& e = *inner_->engine();
    if (!first && e.stats().rebuilds == m_.last_rebuilds) return;
    m_.last_rebuilds = e.stats().rebuilds;
    const dem::ParticleStore& p = e.particles();
    const std::vector<double> work = dem::grain_work(e.neighbors(), p.size());
    const double period = static_cast<double>(e.stats().steps - m_.last_step);
    m_.last_step = e.stats().steps;
    for (Grid& g : m_.grids) {
      if (g.placed && period > 0.0) {
        g.imbalance.push_back(dem::imbalance(dem::box_work(g.cuts, p, work)));
        g.weight.push_back(period);
        g.time.push_back(e.time());
      }
      place_cuts(g, p, work, e.config().tank, m_.ghost_width);
      g.placed = true;
    }
  }

  std::unique_ptr<run::CollapseDem> inner_;
  Measures& m_;
};

std::vector<Grid> parse_grids(const std::string& text) {
  std::vector<Grid> out;
  std::stringstream s(text);
  std::string item;
  while (std::getline(s, item, ',')) {
    Grid g;
    char x = 0;
    std::stringstream t(item);
    if (!(t >> g.px >> x >> g.py) || x != 'x' || g.px < 1 || g.py < 1)
      throw std::invalid_argument("--grids: '" + item + "' is not PXxPY[s] with PX, PY >= 1");
    std::string rest;
    t >> rest;
    if (rest == "s")
      g.per_slab = true;
    else if (!rest.empty())
      throw std::invalid_argument("--grids: '" + item + "': only an 's' (cuts per slab) may follow PXxPY");
    out.push_back(std::move(g));
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    api::SpecRequest request;
    request.preset = "D1";
    request.resolution = "coarse";
    std::string grids = "4x4,8x8,16x16", series, cache;
    int threads = 0;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
        return argv[++i];
      };
      if (a == "--preset")
        request.preset = value();
      else if (a == "--resolution")
        request.resolution = value();
      else if (a == "--set")
        request.assignments.push_back(value());
      else if (a == "--grids")
        grids = value();
      else if (a == "--threads")
        threads = std::stoi(value());
      else if (a == "--packing-cache")
        cache = value();
      else if (a == "--series")
        series = value();
      else
        throw std::invalid_argument("unknown argument " + a);
    }
    api::JobSpec spec;
    const api::SpecReport report = api::build_spec(request, spec);
    if (!report.ok()) {
      for (const auto& issue : report.errors)
        std::fprintf(stderr, "%s: %s\n", issue.field.c_str(), issue.message.c_str());
      return 2;
    }
    Measures m;
    m.grids = parse_grids(grids);
    run::RunOptions options;
    options.output = std::filesystem::temp_directory_path() / "grainflow-balance-bench.h5";
    options.packing_cache_dir = cache;
    options.threads = threads;
    options.collapse_dem = [&m](const dem::EngineConfig& cfg, const dem::MaterialSet& mats,
                                dem::ParticleStore grains, const dem::EngineState* resumed) {
      return std::make_unique<MeasuredDem>(run::one_process_dem(cfg, mats, std::move(grains), resumed), m);
    };
    run::run_job(spec, options);
    std::filesystem::remove(options.output);
    const double time_unit = std::sqrt(spec.column.h0 / 9.81);
    std::printf(
        "grid,boxes,grains,grains_per_box,recuts,mean_imbalance,p90_imbalance,worst_imbalance,worst_T\n");
    std::ofstream rows;
    if (!series.empty()) {
      rows.open(series);
      rows << "T,grid,imbalance\n";
    }
    for (const Grid& g : m.grids) {
      double sum = 0.0, weights = 0.0, worst = 1.0, worst_t = 0.0;
      for (std::size_t k = 0; k < g.imbalance.size(); ++k) {
        sum += g.weight[k] * g.imbalance[k];
        weights += g.weight[k];
        if (g.imbalance[k] > worst) worst = g.imbalance[k], worst_t = g.time[k];
        if (rows)
          rows << g.time[k] / time_unit << ',' << g.px << 'x' << g.py << (g.per_slab ? "s" : "") << ','
               << g.imbalance[k] << '\n';
      }
      std::vector<double> sorted = g.imbalance;
      std::sort(sorted.begin(), sorted.end());
      const double p90 = sorted.empty() ? 1.0 : sorted[(sorted.size() * 9) / 10];
      const int boxes = g.px * g.py;
      std::printf("%dx%d%s,%d,%zu,%.0f,%zu,%.4f,%.4f,%.4f,%.2f\n", g.px, g.py, g.per_slab ? "s" : "", boxes,
                  m.grains, static_cast<double>(m.grains) / boxes, g.imbalance.size(),
                  weights > 0 ? sum / weights : 1.0, p90, worst, worst_t / time_unit);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "grainflow-bench-parallel-balance: %s\n", e.what());
    return 1;
  }
}
