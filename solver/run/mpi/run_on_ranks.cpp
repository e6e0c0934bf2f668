#include "grainflow/solver/run/run_on_ranks.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>

#include "../coupled_case.hpp"
#include "../dem_case.hpp"
#include "grainflow/api/physical_constants.hpp"
#include "grainflow/solver/coupling/grain_cell_map.hpp"
#include "grainflow/solver/parallel/cartesian_decomposition.hpp"
#include "grainflow/solver/parallel/distributed_coupling.hpp"
#include "grainflow/solver/parallel/distributed_dem.hpp"
#include "grainflow/solver/parallel/fluid_transfer.hpp"
#include "grainflow/solver/parallel/mpi_fluid_decomposition.hpp"
#include "grainflow/solver/parallel/owned_grains.hpp"
#include "grainflow/solver/parallel/rank_grain_reduction.hpp"
#include "grainflow/solver/run/collapse_dem.hpp"
#include "grainflow/solver/run/fluid_on_ranks.hpp"

namespace grainflow::run {
namespace {

// What rank 0 asks of the other ranks, broadcast on a communicator of its own before each collective step of
// the DEM on ranks. The others do the same collective call, so every rank takes part in the same sequence.
enum Op : std::int64_t {
  kCreate = 1,   // arg 1: from a checkpointed state; 0: from the packed grains
  kRun = 2,      // arg: steps
  kGrains = 3,   // gather_grains()
  kState = 4,    // gather_state() and the largest overlap
  kOverlap = 5,  // the largest overlap
  kDestroy = 6,  // the DEM goes (its communicator freed on every rank at the same point)
  kStop = 7,     // the run is over
  // The fluid's boxes (a dam break):
  kFluidCreate = 11,   // the boxes of the spec's tank fluid
  kFluidScatter = 12,  // rank 0's whole-grid state to the boxes
  kFluidGather = 13,   // the boxes' state to rank 0's whole-grid solver
  kFluidStep = 14,     // arg: dt, the bits of the double
  kFluidDt = 15,       // the boxes' time-step choice
  kFluidDestroy = 16,
  // The packing's DEM (the grains settled on ranks; kRun, kGrains and kDestroy act on it too):
  kPackCreate = 21,     // from the insertion lattice on rank 0
  kPackEnergy = 22,     // the kinetic energy
  kPackSpeed = 23,      // the largest speed
  kPackMaterials = 24,  // arg: 1 the fill's materials, 0 the true ones
  kPackStop = 25,       // every grain at rest
  kPackFast = 26,       // arg: a speed, the bits of the double; how many grains move that fast or faster
  kPackState = 27,      // gather_state() on rank 0, for a checkpoint
  kPackResume = 28,     // from a checkpoint's state on rank 0; arg: 1 the fill's materials, 0 the true ones
  kPackQuench = 29,     // each grain moving against its force stopped (the packing's quench)
  // The coupling of a collapse with water or air (kCreate's arg bit 1: the DEM on the fluid's boxes):
  kCoupledStart = 31,    // arg 1: resuming; rank 0's whole-grid fluid scattered, then the coupling made
  kCoupledAdvance = 32,  // then a broadcast of {t, max_dt}
  kCoupledGather = 33,   // the boxes' fluid state and void fraction to rank 0
  kCoupledLedger = 34,   // the momentum ledger over all ranks
  // The series measures of the grains, each rank's measured where they are (then a broadcast of the
  // profile settings):
  kMeasure = 41,
};
constexpr std::int64_t kFromState = 1, kCoupledRun = 2;  // kCreate's arg bits
using Command = std::array<std::int64_t, 2>;

// A nonblocking broadcast on both sides: MPI matches a nonblocking collective only with nonblocking ones.
void send(MPI_Comm control, Op op, std::int64_t arg = 0) {
  Command c{op, arg};
  MPI_Request request;
  MPI_Ibcast(c.data(), 2, MPI_INT64_T, 0, control, &request);
  MPI_Wait(&request, MPI_STATUS_IGNORE);
}

// Waits for rank 0's next command without spinning a core: rank 0 may pack the column or write the result for
// minutes, on cores this rank shares. Answers within a millisecond (a few per engine chunk of ~0.1 s or
// more).
Command receive(MPI_Comm control) {
  Command c{0, 0};
  MPI_Request request;
  MPI_Ibcast(c.data(), 2, MPI_INT64_T, 0, control, &request);
  int done = 0;
  const auto start = std::chrono::steady_clock::now();
  for (;;) {
    MPI_Test(&request, &done, MPI_STATUS_IGNORE);
    if (done) return c;
    if (std::chrono::steady_clock::now() - start > std::chrono::milliseconds(2))
      std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
}

double largest_overlap(MPI_Comm control, const parallel::DistributedDem& dem, double resumed) {
  double mine = std::max(resumed, dem.local_engine() ? dem.local_engine()->stats().max_overlap_ratio : 0.0);
  double all = 0.0;
  MPI_Allreduce(&mine, &all, 1, MPI_DOUBLE, MPI_MAX, control);
  return all;
}

// Every rank's side of kMeasure: rank 0's profile settings broadcast, then the measures of all grains from
// each rank's owned grains (every rank gets them; rank 0 writes them).
collapse::GrainSeries measure_on_ranks(MPI_Comm control, const parallel::DistributedDem& dem,
                                       collapse::ProfileSettings settings, parallel::OwnedGrains& owned) {
  double s[6] = {settings.tank_length, settings.slab_width,     settings.grain_diameter,
                 settings.phi0,        settings.bin_width_in_d, settings.slice_height_in_d};
  MPI_Bcast(s, 6, MPI_DOUBLE, 0, control);
  settings = {s[0], s[1], s[2], s[3], s[4], s[5]};
  parallel::copy_owned_grains(dem, owned);
  const parallel::RankGrainReduction reduction(control);
  return collapse::measure_grains(owned.state(), settings, reduction);
}

// The rank grid the spec asks for (numerics.ranks_x x ranks_y), or {0, 0}: chosen by the run. Validation
// holds the product to numerics.ranks; the DEM and the fluid's boxes check that it fits their grids.
parallel::RankGrid asked_rank_grid(const api::JobSpec& spec) {
  return {static_cast<int>(spec.numerics.ranks_x), static_cast<int>(spec.numerics.ranks_y)};
}

// The options of a dry collapse's DEM on ranks: the asked rank grid, the rest the defaults.
parallel::DistributedDemOptions dry_dem_options(parallel::RankGrid asked) {
  parallel::DistributedDemOptions opt;
  opt.px = asked.px;
  opt.py = asked.py;
  return opt;
}

[[noreturn]] void abort_run(MPI_Comm comm, const char* who, const char* what) {
  std::fprintf(stderr, "grainflow: %s failed inside a collective call of the DEM on ranks: %s\n", who, what);
  MPI_Abort(comm, 2);
  std::abort();  // MPI_Abort does not return
}

// A call of rank 0 into the DEM's collectives. A failure there that the other ranks do not share leaves them
// waiting inside the call: the run cannot go on, so it ends on every rank (MPI_Abort). A lost grain in a run
// and the DEM's refusals of its set-up (broadcast from rank 0) are thrown on every rank at once: they go to
// the caller, and rank 0 reports them.
template <class F>
auto collective(MPI_Comm comm, F&& call) {
  try {
    return call();
  } catch (const dem::ParticleLostError&) {
    throw;
  } catch (const std::invalid_argument&) {
    throw;
  } catch (const std::exception& e) {
    abort_run(comm, "rank 0", e.what());
  } catch (...) {
    abort_run(comm, "rank 0", "unknown exception");
  }
}

// The fluid grid's boxes on the ranks of `comm`, one per rank: the decomposition (the rank grid asked for,
// else the one of least cut area, with every box at least MpiFluidDecomposition::kMinCutWidth cells wide
// along a cut), the box's solver and the transfer to and from rank 0's whole grid.
struct FluidBoxes {
  FluidBoxes(MPI_Comm comm, const fluid::FluidConfig& cfg, parallel::RankGrid asked)
      : whole(fluid::FluidSolver::normalized_config(cfg)),
        dec(comm, whole.grid.n, {whole.bc.periodic(0), whole.bc.periodic(1), whole.bc.periodic(2)},
            rank_grid(comm, whole.grid.n, asked)),
        boxes(dec, whole.grid, whole.bc),
        solver(cfg, boxes),
        transfer(dec) {}
  // Boxes of the given cell planes along x and y (CartesianDecomposition's splits).
  FluidBoxes(MPI_Comm comm, const fluid::FluidConfig& cfg, const std::array<std::vector<int>, 2>& splits)
      : whole(fluid::FluidSolver::normalized_config(cfg)),
        dec(comm, whole.grid.n, {whole.bc.periodic(0), whole.bc.periodic(1), whole.bc.periodic(2)}, splits),
        boxes(dec, whole.grid, whole.bc),
        solver(cfg, boxes),
        transfer(dec) {}
  static parallel::RankGrid rank_grid(MPI_Comm comm, std::array<int, 3> cells, parallel::RankGrid asked) {
    int size = 1;
    MPI_Comm_size(comm, &size);
    constexpr int min_width = parallel::MpiFluidDecomposition::kMinCutWidth;
    return asked.px > 0 ? parallel::checked_rank_grid(asked, size, cells, min_width)
                        : parallel::choose_rank_grid(size, cells, min_width);
  }
  double suggest_time_step() { return solver.suggest_time_step().chosen; }

  fluid::FluidConfig whole;
  parallel::CartesianDecomposition dec;
  parallel::MpiFluidDecomposition boxes;
  fluid::FluidSolver solver;
  parallel::FluidTransfer transfer;
};

// Every rank's part of a coupled collapse on ranks: the fluid's boxes, then the DEM on the same boxes (its
// cuts fixed on their faces), then the coupling between them (made once the fluid's state is on the boxes).
//
// Load balance: the boxes start as the fluid grid's even split, where the column (x < l0) fills the first
// ones. Before each advance, when the grains' work (1 + list entries per grain) is spread with an imbalance
// above kRebalanceAbove, the boxes move to the work's quantiles: every plane on a cell face, every box at
// least 3 cells and a ghost width wide. The fluid's state is gathered on rank 0 and scattered to the new
// boxes, the grains migrate to them, and the coupling is rebuilt over them, each rank keeping its share of
// the ledger and its cost. The fluid's cells are then spread unevenly; in a collapse the grains are most of
// the work (the coupling's fluid part is 3 % of S1 at paper resolution, estimate.cpp).
struct CoupledBoxes {
  static constexpr double kRebalanceAbove = 1.10;

  CoupledBoxes(MPI_Comm comm, const api::JobSpec& spec, const CollapseDemSetup& setup,
               const dem::ParticleStore& grains, const dem::EngineState* resumed)
      : comm(comm),
        spec(spec),
        fluid(std::make_unique<FluidBoxes>(comm, tank_fluid_config(spec), asked_rank_grid(spec))) {
    const parallel::DistributedDemOptions opt = parallel::coupled_dem_options(fluid->dec, fluid->whole.grid);
    dem = resumed
              ? std::make_unique<parallel::DistributedDem>(comm, setup.config, setup.materials, *resumed, opt)
              : std::make_unique<parallel::DistributedDem>(comm, setup.config, setup.materials, grains, opt);
  }
  // The coupling from the boxes' fluid now: fresh (the grains mapped, their held forces set) or resumed
  // (ledger and cost on rank 0 from the checkpoint, zeros elsewhere).
  void start(const coupling::CouplingState* resumed, bool resuming) {
    coupling = std::make_unique<parallel::DistributedCoupling>(*dem, fluid->solver, fluid->dec,
                                                               coupling_config(spec), !resuming);
    if (!resuming) return;
    coupling::MomentumLedger ledger;
    coupling::CouplingCost cost;
    if (resumed) {
      fluid::Vec3* parts[4] = {&ledger.drag_on_grains, &ledger.drag_source_on_fluid,
                               &ledger.implicit_correction, &ledger.pressure_on_grains};
      for (std::size_t k = 0; k < 4; ++k)
        for (std::size_t d = 0; d < 3; ++d) (*parts[k])[d] = resumed->ledger[k][d];
      cost = {resumed->cost[0], resumed->cost[1], resumed->cost[2], resumed->cost[3]};
    }
    coupling->resume(ledger, cost);
  }
  void advance(double t, double max_dt, const std::function<bool()>& keep_going) {
    rebalance();
    coupling->advance_to(t, max_dt, keep_going);
  }
  void rebalance() {
    if (dem->work_imbalance() <= kRebalanceAbove) return;
    const fluid::Grid g = fluid->whole.grid;  // a copy: the boxes it belongs to are replaced below
    if (fluid->dec.rank_grid().py > 1 && g.h[0] != g.h[1]) return;  // one snap for both directions
    const dem::DomainCuts cuts =
        dem->balanced_cuts_now(parallel::MpiFluidDecomposition::kMinCutWidth * g.h[0], g.h[0]);
    const std::array<std::vector<int>, 2> splits = parallel::cell_splits(cuts, g);
    if (splits[0] == fluid->dec.splits(0) && splits[1] == fluid->dec.splits(1)) return;
    std::unique_ptr<fluid::FluidSolver> whole;  // rank 0's copy of the fluid while the boxes move
    if (fluid->dec.rank() == 0) whole = std::make_unique<fluid::FluidSolver>(tank_fluid_config(spec));
    fluid->transfer.gather(fluid->solver, whole.get());
    const coupling::MomentumLedger ledger = coupling->local_ledger();
    const coupling::CouplingCost cost = coupling->cost();
    coupling.reset();
    fluid = std::make_unique<FluidBoxes>(comm, tank_fluid_config(spec), splits);
    fluid->transfer.scatter(whole.get(), fluid->solver);
    parallel::DistributedDemOptions opt = parallel::coupled_dem_options(fluid->dec, g);
    dem->set_fixed_cuts(std::move(opt.fixed_cuts_x), std::move(opt.fixed_cuts_y));
    coupling = std::make_unique<parallel::DistributedCoupling>(*dem, fluid->solver, fluid->dec,
                                                               coupling_config(spec), false);
    coupling->resume(ledger, cost);
    ++rebalances;
  }
  // The boxes' fluid state and void fraction on rank 0 (`whole` and `af` null elsewhere).
  void gather(fluid::FluidSolver* whole, fluid::Array3* af) {
    fluid->transfer.gather(fluid->solver, whole);
    fluid->transfer.gather(coupling->void_fraction_field(), af);
  }
  ~CoupledBoxes() {
    coupling.reset();
    dem.reset();
  }
  CoupledBoxes(const CoupledBoxes&) = delete;
  CoupledBoxes& operator=(const CoupledBoxes&) = delete;

  MPI_Comm comm;
  const api::JobSpec& spec;
  std::unique_ptr<FluidBoxes> fluid;
  std::unique_ptr<parallel::DistributedDem> dem;
  std::unique_ptr<parallel::DistributedCoupling> coupling;
  std::uint64_t rebalances = 0;
};

std::int64_t bits_of(double x) {
  std::int64_t b = 0;
  std::memcpy(&b, &x, sizeof b);
  return b;
}
double double_of(std::int64_t b) {
  double x = 0.0;
  std::memcpy(&x, &b, sizeof x);
  return x;
}

// Rank 0's side: the collapse's DEM on ranks, each collective call announced to the other ranks first. With
// `coupled_spec` (a collapse with water or air) the DEM runs on the fluid's boxes and the coupling between
// them is this object's CoupledOnRanks side.
class RankDem final : public CollapseDem, public CoupledOnRanks {
 public:
  RankDem(MPI_Comm control, double time_scale, const dem::EngineConfig& cfg, const dem::MaterialSet& mats,
          const dem::ParticleStore& grains, const dem::EngineState* resumed, const api::JobSpec* coupled_spec,
          parallel::RankGrid asked)
      : control_(control), time_scale_(time_scale) {
    send(control_, kCreate, (resumed ? kFromState : 0) | (coupled_spec ? kCoupledRun : 0));
    collective(control_, [&] {
      if (coupled_spec) {
        coupled_ = std::make_unique<CoupledBoxes>(control_, *coupled_spec, CollapseDemSetup{cfg, mats},
                                                  grains, resumed);
        return 0;
      }
      const parallel::DistributedDemOptions opt = dry_dem_options(asked);
      dem_ = resumed ? std::make_unique<parallel::DistributedDem>(control_, cfg, mats, *resumed, opt)
                     : std::make_unique<parallel::DistributedDem>(control_, cfg, mats, grains, opt);
      return 0;
    });
    if (resumed) {
      steps0_ = resumed->stats.steps;
      overlap0_ = resumed->stats.max_overlap_ratio;
    } else {
      warnings_ = dem::preflight(cfg, mats, grains).warnings;
    }
  }
  ~RankDem() override {
    send(control_, kDestroy);
    coupled_.reset();
    dem_.reset();
  }
  RankDem(const RankDem&) = delete;
  RankDem& operator=(const RankDem&) = delete;

  double time() const override { return dem().time(); }
  double dt() const override { return dem().dt(); }
  std::uint64_t steps() const override { return steps0_ + dem().stats().steps; }
  void run(std::uint64_t steps) override {
    send(control_, kRun, static_cast<std::int64_t>(steps));
    gathered_ = false;
    collective(control_, [&] {
      dem().run(steps);
      return 0;
    });
  }
  const dem::ParticleStore& particles() override {
    if (!gathered_) {
      send(control_, kGrains);
      collective(control_, [&] {
        dem().gather_grains(grains_);  // into the last output's store: its memory is reused
        return 0;
      });
      gathered_ = true;
    }
    return grains_;
  }
  collapse::GrainSeries measure_grains(const collapse::ProfileSettings& settings) override {
    send(control_, kMeasure);
    return collective(control_, [&] { return measure_on_ranks(control_, dem(), settings, owned_); });
  }
  dem::EngineState capture_state() override {
    send(control_, kState);
    return collective(control_, [&] {
      dem::EngineState s = dem().gather_state();
      s.stats.steps = steps();
      s.stats.max_overlap_ratio = largest_overlap(control_, dem(), overlap0_);
      return s;
    });
  }
  double max_overlap_ratio() override {
    send(control_, kOverlap);
    return collective(control_, [&] { return largest_overlap(control_, dem(), overlap0_); });
  }
  std::vector<std::string> warnings() const override { return warnings_; }
  dem::Engine* engine() override { return nullptr; }
  CoupledOnRanks* coupled() override { return coupled_ ? this : nullptr; }
  Layout layout() const override {
    const parallel::DistributedDemStats& s = dem().stats();
    return {dem().ranks(), dem().px(),        dem().py(),
            s.migrations,  s.worst_imbalance, s.worst_imbalance_time / time_scale_,
            s.imbalance};
  }

  // ---- CoupledOnRanks
  void start(const fluid::FluidSolver& whole, const coupling::CouplingState* resumed) override {
    send(control_, kCoupledStart, resumed ? 1 : 0);
    collective(control_, [&] {
      coupled_->fluid->transfer.scatter(&whole, coupled_->fluid->solver);
      coupled_->start(resumed, resumed != nullptr);
      return 0;
    });
  }
  void advance_to(double t, double max_dt, const std::function<bool()>& keep_going) override {
    send(control_, kCoupledAdvance);
    gathered_ = false;
    collective(control_, [&] {
      double args[2] = {t, max_dt};
      MPI_Bcast(args, 2, MPI_DOUBLE, 0, control_);
      coupled_->advance(
          t, max_dt, keep_going ? keep_going : [] { return true; });
      return 0;
    });
  }
  void gather(fluid::FluidSolver& whole, std::vector<double>& void_fraction) override {
    send(control_, kCoupledGather);
    collective(control_, [&] {
      fluid::Array3 af = whole.void_fraction();
      coupled_->gather(&whole, &af);
      const fluid::Grid& g = whole.grid();
      void_fraction.resize(static_cast<std::size_t>(g.cells()));
      std::size_t c = 0;
      for (int k = 0; k < g.n[2]; ++k)
        for (int j = 0; j < g.n[1]; ++j)
          for (int i = 0; i < g.n[0]; ++i) void_fraction[c++] = af(i, j, k);
      return 0;
    });
  }
  coupling::CouplingState capture_state(const fluid::FluidSolver& whole,
                                        const std::vector<double>& void_fraction) override {
    coupling::CouplingState s;
    const dem::ParticleStore& grains = particles();  // in id order
    s.map = coupling::map_grains_to_cells(whole.grid(), whole.config().bc, grains);
    s.alpha_f = void_fraction;
    fluid::Array3 field = whole.void_fraction();
    const fluid::Grid& g = whole.grid();
    std::size_t c = 0;
    for (int k = 0; k < g.n[2]; ++k)
      for (int j = 0; j < g.n[1]; ++j)
        for (int i = 0; i < g.n[0]; ++i) field(i, j, k) = void_fraction[c++];
    s.alpha_f_field = field.raw();
    s.vf_stats = coupled_->coupling->void_fraction_stats();
    const coupling::CouplingCost cost = this->cost();
    s.cost[0] = cost.dem_s;
    s.cost[1] = cost.void_fraction_s;
    s.cost[2] = cost.forces_s;
    s.cost[3] = cost.fluid_s;
    send(control_, kCoupledLedger);
    const coupling::MomentumLedger ledger =
        collective(control_, [&] { return coupled_->coupling->ledger(); });
    const fluid::Vec3* parts[4] = {&ledger.drag_on_grains, &ledger.drag_source_on_fluid,
                                   &ledger.implicit_correction, &ledger.pressure_on_grains};
    for (std::size_t k = 0; k < 4; ++k)
      for (std::size_t d = 0; d < 3; ++d) s.ledger[k][d] = (*parts[k])[d];
    return s;
  }
  coupling::CouplingCost cost() const override { return coupled_->coupling->cost(); }

 private:
  parallel::DistributedDem& dem() const { return coupled_ ? *coupled_->dem : *dem_; }

  MPI_Comm control_;
  double time_scale_;
  std::unique_ptr<parallel::DistributedDem> dem_;
  std::unique_ptr<CoupledBoxes> coupled_;
  std::uint64_t steps0_ = 0;
  double overlap0_ = 0.0;
  std::vector<std::string> warnings_;
  dem::ParticleStore grains_;
  bool gathered_ = false;
  parallel::OwnedGrains owned_;  // of this rank, for the measures
};

// Rank 0's side of a packing on ranks: dem::pack_column's DEM over a DistributedDem, each collective call
// announced to the other ranks first. The others build the same packing configuration from the spec.
class RankPackingDem final : public dem::PackingDem {
 public:
  RankPackingDem(MPI_Comm control, const dem::PackingConfig& cfg, dem::ParticleStore lattice)
      : control_(control), cfg_(cfg) {
    for (double m : lattice.mass) mass_ += m;
    send(control_, kPackCreate);
    dem_ = collective(control_, [&] {
      return std::make_unique<parallel::DistributedDem>(control_, dem::packing_engine_config(cfg),
                                                        dem::packing_materials(cfg, true), lattice);
    });
  }
  ~RankPackingDem() override {
    send(control_, kDestroy);
    dem_.reset();
  }
  RankPackingDem(const RankPackingDem&) = delete;
  RankPackingDem& operator=(const RankPackingDem&) = delete;

  void run(std::uint64_t steps) override {
    send(control_, kRun, static_cast<std::int64_t>(steps));
    collective(control_, [&] {
      dem_->run(steps);
      return 0;
    });
  }
  double time() const override { return dem_->time(); }
  double kinetic_energy() override {
    send(control_, kPackEnergy);
    return collective(control_, [&] { return dem_->kinetic_energy(); });
  }
  double max_speed() override {
    send(control_, kPackSpeed);
    return collective(control_, [&] { return dem_->max_speed(); });
  }
  std::uint64_t grains_faster_than(double speed) override {
    send(control_, kPackFast, bits_of(speed));
    return collective(control_, [&] { return dem_->grains_faster_than(speed); });
  }
  double total_mass() const override { return mass_; }
  void set_materials(bool filling) override {
    send(control_, kPackMaterials, filling ? 1 : 0);
    dem_->set_materials(dem::packing_materials(cfg_, filling));
  }
  void stop_grains() override {
    send(control_, kPackStop);
    dem_->stop_grains();
  }
  void quench_grains() override {
    send(control_, kPackQuench);
    dem_->quench_grains();
  }
  dem::ParticleStore grains() override {
    send(control_, kGrains);
    dem::ParticleStore all;
    collective(control_, [&] {
      dem_->gather_grains(all);
      return 0;
    });
    return all;
  }
  dem::EngineState state() override {
    send(control_, kPackState);
    return collective(control_, [&] { return dem_->gather_state(); });
  }
  void resume(const dem::EngineState& state, bool filling) override {
    send(control_, kPackResume, filling ? 1 : 0);
    dem_.reset();
    dem_ = collective(control_, [&] {
      return std::make_unique<parallel::DistributedDem>(control_, dem::packing_engine_config(cfg_),
                                                        dem::packing_materials(cfg_, filling), state);
    });
  }

 private:
  MPI_Comm control_;
  const dem::PackingConfig& cfg_;
  double mass_ = 0.0;  // of the lattice's grains, summed on rank 0
  std::unique_ptr<parallel::DistributedDem> dem_;
};

// Rank 0's side of the fluid on ranks, each collective call announced to the other ranks first.
class RankFluid final : public FluidOnRanks {
 public:
  RankFluid(MPI_Comm control, const fluid::FluidConfig& cfg, parallel::RankGrid asked) : control_(control) {
    send(control_, kFluidCreate);
    boxes_ = collective(control_, [&] { return std::make_unique<FluidBoxes>(control_, cfg, asked); });
  }
  ~RankFluid() override {
    send(control_, kFluidDestroy);
    boxes_.reset();
  }
  RankFluid(const RankFluid&) = delete;
  RankFluid& operator=(const RankFluid&) = delete;

  void scatter(const fluid::FluidSolver& whole) override {
    send(control_, kFluidScatter);
    collective(control_, [&] {
      boxes_->transfer.scatter(&whole, boxes_->solver);
      return 0;
    });
  }
  void gather(fluid::FluidSolver& whole) override {
    send(control_, kFluidGather);
    collective(control_, [&] {
      boxes_->transfer.gather(boxes_->solver, &whole);
      return 0;
    });
  }
  fluid::StepReport step(double dt) override {
    send(control_, kFluidStep, bits_of(dt));
    return collective(control_, [&] { return boxes_->solver.step(dt); });
  }
  double suggest_time_step() override {
    send(control_, kFluidDt);
    return collective(control_, [&] { return boxes_->suggest_time_step(); });
  }
  double time() const override { return boxes_->solver.time(); }
  Layout layout() const override {
    const parallel::RankGrid g = boxes_->dec.rank_grid();
    return {g.ranks(), g.px, g.py};
  }

 private:
  MPI_Comm control_;
  std::unique_ptr<FluidBoxes> boxes_;
};

// The other ranks: rank 0's commands, until it stops. What every rank sees at once (a lost grain in a run;
// a rank grid, settings or state the DEM's set-up refuses, broadcast from rank 0) is rank 0's to report; any
// other failure ends the whole run.
void serve(MPI_Comm control, const api::JobSpec& spec, int threads) {
  std::unique_ptr<parallel::DistributedDem> dem;
  std::unique_ptr<CoupledBoxes> coupled;  // a collapse with water or air: the DEM is coupled->dem
  dem::ParticleStore grains;              // stays empty here: only rank 0 receives the grains
  std::unique_ptr<FluidBoxes> fluid;
  auto the_dem = [&]() -> parallel::DistributedDem& { return coupled ? *coupled->dem : *dem; };
  dem::PackingConfig packing;    // of a packing on ranks
  parallel::OwnedGrains owned;   // for the measures
  omp_set_num_threads(threads);  // the fluid's loops (the DEM sets its own)
  for (;;) {
    const Command c = receive(control);
    try {
      switch (c[0]) {
        case kCreate: {
          coupled.reset();
          dem.reset();
          const CollapseDemSetup setup = collapse_dem_setup(spec, threads);
          const dem::EngineState none;
          if (c[1] & kCoupledRun)
            coupled = std::make_unique<CoupledBoxes>(control, spec, setup, dem::ParticleStore{},
                                                     (c[1] & kFromState) ? &none : nullptr);
          else if (c[1] & kFromState)
            dem = std::make_unique<parallel::DistributedDem>(control, setup.config, setup.materials, none,
                                                             dry_dem_options(asked_rank_grid(spec)));
          else
            dem = std::make_unique<parallel::DistributedDem>(control, setup.config, setup.materials,
                                                             dem::ParticleStore{},
                                                             dry_dem_options(asked_rank_grid(spec)));
          break;
        }
        case kRun:
          the_dem().run(static_cast<std::uint64_t>(c[1]));
          break;
        case kGrains:
          the_dem().gather_grains(grains);
          break;
        case kState:
          the_dem().gather_state();
          largest_overlap(control, the_dem(), 0.0);
          break;
        case kOverlap:
          largest_overlap(control, the_dem(), 0.0);
          break;
        case kMeasure:
          measure_on_ranks(control, the_dem(), {}, owned);
          break;
        case kDestroy:
          coupled.reset();
          dem.reset();
          break;
        case kCoupledStart:
          coupled->fluid->transfer.scatter(nullptr, coupled->fluid->solver);
          coupled->start(nullptr, c[1] != 0);
          break;
        case kCoupledAdvance: {
          double args[2] = {0.0, 0.0};
          MPI_Bcast(args, 2, MPI_DOUBLE, 0, control);
          coupled->advance(args[0], args[1], [] { return true; });
          break;
        }
        case kCoupledGather:
          coupled->gather(nullptr, nullptr);
          break;
        case kCoupledLedger:
          coupled->coupling->ledger();
          break;
        case kPackCreate: {
          dem.reset();
          packing = packing_config(spec, threads);
          dem = std::make_unique<parallel::DistributedDem>(control, dem::packing_engine_config(packing),
                                                           dem::packing_materials(packing, true),
                                                           dem::ParticleStore{});
          break;
        }
        case kPackEnergy:
          dem->kinetic_energy();
          break;
        case kPackSpeed:
          dem->max_speed();
          break;
        case kPackFast:
          dem->grains_faster_than(double_of(c[1]));
          break;
        case kPackMaterials:
          dem->set_materials(dem::packing_materials(packing, c[1] != 0));
          break;
        case kPackStop:
          dem->stop_grains();
          break;
        case kPackQuench:
          dem->quench_grains();
          break;
        case kPackState:
          dem->gather_state();
          break;
        case kPackResume:
          dem.reset();
          dem = std::make_unique<parallel::DistributedDem>(control, dem::packing_engine_config(packing),
                                                           dem::packing_materials(packing, c[1] != 0),
                                                           dem::EngineState{});
          break;
        case kFluidCreate:
          fluid.reset();
          fluid = std::make_unique<FluidBoxes>(control, tank_fluid_config(spec), asked_rank_grid(spec));
          break;
        case kFluidScatter:
          fluid->transfer.scatter(nullptr, fluid->solver);
          break;
        case kFluidGather:
          fluid->transfer.gather(fluid->solver, nullptr);
          break;
        case kFluidStep:
          fluid->solver.step(double_of(c[1]));
          break;
        case kFluidDt:
          fluid->suggest_time_step();
          break;
        case kFluidDestroy:
          fluid.reset();
          break;
        case kStop:
          return;
        default:
          throw std::logic_error("unknown command " + std::to_string(c[0]) + " from rank 0");
      }
    } catch (const dem::ParticleLostError& e) {
      if (c[0] != kRun && c[0] != kCoupledAdvance) abort_run(control, "a rank", e.what());
    } catch (const std::invalid_argument& e) {
      if (c[0] != kCreate && c[0] != kFluidCreate && c[0] != kPackCreate && c[0] != kPackResume)
        abort_run(control, "a rank", e.what());
    } catch (const std::exception& e) {
      abort_run(control, "a rank", e.what());
    }
  }
}

// The scenarios that run on several ranks: the collapse (its DEM on ranks; with water or air, the fluid and
// the coupling on the same ranks' boxes) and the dam break (its fluid on ranks). The settling grain runs on
// one process.
void check_runs_on_ranks(const api::JobSpec& spec, int ranks) {
  std::string why;
  if (spec.scenario.kind == api::scenario_kind::dam_break) return;
  if (spec.scenario.kind != api::scenario_kind::collapse)
    why = "scenario.kind = " + std::string(api::enum_name(spec.scenario.kind)) + " runs on one process";
  if (!why.empty())
    throw std::invalid_argument(
        "cannot run on " + std::to_string(ranks) +
        " MPI ranks: only the collapse and the dam break run on several ranks in this "
        "build (" +
        why + "); start it as one process");
}

// Threads per rank: the options', the spec's, or the node's cores shared by the ranks on it.
int threads_per_rank(MPI_Comm comm, const api::JobSpec& spec, const RunOptions& options) {
  if (options.threads > 0) return options.threads;
  if (spec.numerics.threads > 0) return static_cast<int>(spec.numerics.threads);
  MPI_Comm node;
  MPI_Comm_split_type(comm, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
  int on_node = 1;
  MPI_Comm_size(node, &on_node);
  MPI_Comm_free(&node);
  return std::max(1, omp_get_num_procs() / std::max(1, on_node));
}

}  // namespace

bool launched_by_mpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (const char* v = std::getenv(name); v && *v) return true;
  return false;
}

std::optional<RunSummary> run_job_on_ranks(MPI_Comm comm, const api::JobSpec& spec,
                                           const RunOptions& options) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  if (size == 1) return run_job(spec, options);
  check_runs_on_ranks(spec, size);
  RunOptions ranked = options;
  ranked.threads = threads_per_rank(comm, spec, options);
  MPI_Comm control;
  MPI_Comm_dup(comm, &control);
  if (rank != 0) {
    serve(control, spec, ranked.threads);
    MPI_Comm_free(&control);
    return std::nullopt;
  }
  const double time_scale = std::sqrt(spec.column.h0 / physical_constants::gravity);
  const api::JobSpec* coupled = spec.fluid.depth > 0.0 || spec.fluid.air_in_dry_runs ? &spec : nullptr;
  const parallel::RankGrid asked = asked_rank_grid(spec);
  ranked.collapse_dem = [control, time_scale, coupled, asked](
                            const dem::EngineConfig& cfg, const dem::MaterialSet& mats,
                            dem::ParticleStore grains, const dem::EngineState* resumed) {
    return std::make_unique<RankDem>(control, time_scale, cfg, mats, grains, resumed, coupled, asked);
  };
  ranked.fluid_on_ranks = [control, asked](const fluid::FluidConfig& cfg) {
    return std::make_unique<RankFluid>(control, cfg, asked);
  };
  ranked.packing_dem = [control](const dem::PackingConfig& cfg, dem::ParticleStore lattice) {
    return std::make_unique<RankPackingDem>(control, cfg, std::move(lattice));
  };
  ranked.packing_ranks = size;
  std::optional<RunSummary> summary;
  try {
    summary = run_job(spec, ranked);
  } catch (...) {
    send(control, kStop);
    MPI_Comm_free(&control);
    throw;
  }
  send(control, kStop);
  MPI_Comm_free(&control);
  return summary;
}

}  // namespace grainflow::run
