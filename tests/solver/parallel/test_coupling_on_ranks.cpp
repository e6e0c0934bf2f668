// The CFD-DEM coupling on ranks (distributed_coupling.hpp) against the one-process coupling
// (coupling::CfdDemCoupling): a cloud of glass grains released in still water settles onto the tank floor,
// some of it above the surface falling through it, the grains crossing the boxes' cuts and overlapping the
// neighbours' cells. Cases: a 3-D tank with side walls cut along x, the same cut 2 × 2 (4 ranks), and the
// quasi-2-D periodic slab of the S1 preset (one cell across y) cut along x. Every rank runs the one-process
// reference (the same on all); the ranks start from the same grains and still water, step by their own
// choice of CFD step, and are gathered on rank 0 for the comparison.
//
// What differs: the cell sums add the same grains' shares in another order, the DEM's forces too
// (distributed_dem.hpp), and on more than one rank the pressure is solved by hypre to the same relative
// residual (1e-8) instead of the in-house multigrid CG. The settling cloud is dilute (lattice spacing 2 d)
// and the flow slow, so those differences stay near the pressure solver's tolerance over the run rather than
// growing as in a dense collapse. Tolerances: see each assertion.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <random>

#include "grainflow/solver/coupling/cfd_dem_coupling.hpp"
#include "grainflow/solver/dem/engine.hpp"
#include "grainflow/solver/fluid/fluid_solver.hpp"
#include "grainflow/solver/parallel/distributed_coupling.hpp"
#include "grainflow/solver/parallel/distributed_dem.hpp"
#include "grainflow/solver/parallel/fluid_transfer.hpp"
#include "grainflow/solver/parallel/mpi_fluid_decomposition.hpp"
#include "parallel_test_util.hpp"

using namespace grainflow;
using grainflow::parallel::CartesianDecomposition;
using grainflow::parallel::DistributedCoupling;
using grainflow::parallel::DistributedDem;
using grainflow::parallel::FluidTransfer;
using grainflow::parallel::MpiFluidDecomposition;
using grainflow::parallel::RankGrid;
using grainflow::parallel::testing::in_id_order;
using grainflow::parallel::testing::world_size;

namespace {

constexpr double kDiameter = 1.5e-3;  // m; radii 0.7-0.8 mm
constexpr double kCell = 5e-3;        // m: 3.3 d
constexpr double kLength = 0.06, kHeight = 0.06, kDepth = 0.04;
constexpr double kEnd = 0.04;  // s: the cloud's lowest layer has reached the floor, its top the water

struct Case {
  double width = 0.03;
  bool slab = false;  // periodic, one cell across
};

fluid::FluidConfig fluid_config(const Case& c) {
  fluid::FluidConfig f;
  const int ny = c.slab ? 1 : static_cast<int>(std::lround(c.width / kCell));
  f.grid = fluid::Grid::box(
      {static_cast<int>(std::lround(kLength / kCell)), ny, static_cast<int>(std::lround(kHeight / kCell))},
      {kLength, c.width, kHeight});
  f.bc = fluid::Boundaries::open_tank();
  if (!c.slab) f.bc.at(1, 0).kind = f.bc.at(1, 1).kind = fluid::BcKind::kWall;
  return f;
}

void still_water(fluid::FluidSolver& s) {
  const double h = s.grid().h[2];
  s.set_alpha1([h](double, double, double z) { return std::clamp((kDepth - (z - 0.5 * h)) / h, 0.0, 1.0); });
  s.set_hydrostatic_pressure();
}

dem::EngineConfig dem_config(const Case& c) {
  dem::EngineConfig e;
  e.dt_rayleigh_fraction = 0.15;
  e.skin = 2e-4;
  e.threads = 1;
  e.tank.length = kLength;
  e.tank.width = c.width;
  e.tank.height = kHeight;
  e.tank.periodic_y = c.slab;
  return e;
}

// Glass softened to Y = 5 MPa; mu = 0.4, e = 0.9.
dem::MaterialSet materials() {
  const dem::Material glass{"glass", 2500.0, 5e6, 0.45};
  return dem::MaterialSet::single(glass, dem::Interaction{0.9, 0.4, 0.0}, glass,
                                  dem::Interaction{0.9, 0.4, 0.0});
}

// A jittered lattice of spacing 2 d over x in [4, 56] mm, the whole width, z from just above the floor to
// 46 mm (the top rows in the air).
dem::ParticleStore cloud(const Case& c) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> jitter(-0.1 * kDiameter, 0.1 * kDiameter);
  std::uniform_real_distribution<double> radius(0.47 * kDiameter, 0.53 * kDiameter);
  const double s = 2.0 * kDiameter;
  const int nx = static_cast<int>(0.052 / s), ny = std::max(1, static_cast<int>(c.width / s)),
            nz = static_cast<int>(0.044 / s);
  dem::ParticleStore p;
  std::uint32_t id = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        p.add(id++,
              {0.004 + (i + 0.5) * s + jitter(rng), (j + 0.5) * (c.width / ny) + jitter(rng),
               0.001 + (k + 0.5) * s + jitter(rng)},
              radius(rng), 2500.0);
  return p;
}

double max_abs_difference(const fluid::Array3& a, const fluid::Array3& b) {
  double m = 0.0;
  for (int k = 0; k < a.nz(); ++k)
    for (int j = 0; j < a.ny(); ++j)
      for (int i = 0; i < a.nx(); ++i) m = std::max(m, std::abs(a(i, j, k) - b(i, j, k)));
  return m;
}

double norm(const fluid::Vec3& v) {
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}
double distance(const fluid::Vec3& a, const fluid::Vec3& b) {
  return norm({a[0] - b[0], a[1] - b[1], a[2] - b[2]});
}

// `splits`: the boxes' cell planes along x and y (uneven boxes), or null for the even split of rank grid rg.
void check(const Case& c, RankGrid rg, const std::array<std::vector<int>, 2>* splits = nullptr) {
  const fluid::FluidConfig fcfg = fluid_config(c);
  const dem::EngineConfig ecfg = dem_config(c);
  const dem::MaterialSet mats = materials();
  const dem::ParticleStore grains = cloud(c);

  // The reference: one process.
  dem::Engine engine(ecfg, mats, grains);
  fluid::FluidSolver reference(fcfg);
  still_water(reference);
  coupling::CfdDemCoupling one(engine, reference, {});
  const int ref_steps = one.advance_to(kEnd);

  // The ranks.
  const fluid::FluidConfig whole = fluid::FluidSolver::normalized_config(fcfg);
  const std::array<bool, 3> periodic{whole.bc.periodic(0), whole.bc.periodic(1), whole.bc.periodic(2)};
  const CartesianDecomposition dec =
      splits ? CartesianDecomposition(MPI_COMM_WORLD, whole.grid.n, periodic, *splits)
             : CartesianDecomposition(MPI_COMM_WORLD, whole.grid.n, periodic, rg);
  MpiFluidDecomposition md(dec, whole.grid, whole.bc);
  fluid::FluidSolver box(fcfg, md);
  FluidTransfer transfer(dec);
  {
    fluid::FluidSolver start(fcfg);
    still_water(start);
    transfer.scatter(transfer.is_root() ? &start : nullptr, box);
  }
  DistributedDem dem(MPI_COMM_WORLD, ecfg, mats, dec.rank() == 0 ? grains : dem::ParticleStore{},
                     parallel::coupled_dem_options(dec, whole.grid));
  DistributedCoupling ranks(dem, box, dec, {});
  const double grain_volume = ranks.void_fraction_stats().grain_volume;
  const int steps = ranks.advance_to(kEnd);
  const coupling::MomentumLedger ledger = ranks.ledger();
  const coupling::VoidFractionStats vf = ranks.void_fraction_stats();
  const std::uint64_t migrations = dem.stats().migrations;
  const dem::ParticleStore gathered = dem.gather_grains();
  fluid::FluidSolver fluid_gathered(fcfg);
  transfer.gather(box, transfer.is_root() ? &fluid_gathered : nullptr);
  fluid::Array3 af_gathered = reference.void_fraction();
  transfer.gather(ranks.void_fraction_field(), transfer.is_root() ? &af_gathered : nullptr);
  if (!transfer.is_root()) return;

  const dem::ParticleStore ref = in_id_order(engine.particles());
  ASSERT_EQ(gathered.size(), ref.size());
  double dx = 0.0, vmax = 0.0, dv = 0.0;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    ASSERT_EQ(gathered.id[i], ref.id[i]);
    dx = std::max({dx, std::abs(gathered.x[i] - ref.x[i]), std::abs(gathered.y[i] - ref.y[i]),
                   std::abs(gathered.z[i] - ref.z[i])});
    vmax = std::max({vmax, std::abs(ref.vx[i]), std::abs(ref.vy[i]), std::abs(ref.vz[i])});
    dv = std::max({dv, std::abs(gathered.vx[i] - ref.vx[i]), std::abs(gathered.vy[i] - ref.vy[i]),
                   std::abs(gathered.vz[i] - ref.vz[i])});
  }
  const double daf = max_abs_difference(af_gathered, reference.void_fraction());
  double du = 0.0;
  for (std::size_t k = 0; k < 3; ++k)
    du = std::max(
        du, max_abs_difference(fluid_gathered.face_velocity().comp[k], reference.face_velocity().comp[k]));
  const double da1 = max_abs_difference(fluid_gathered.alpha1(), reference.alpha1());
  const coupling::MomentumLedger& rl = one.ledger();
  const double drag_scale = norm(rl.drag_on_grains), pressure_scale = norm(rl.pressure_on_grains);
  const double d_drag = distance(ledger.drag_on_grains, rl.drag_on_grains);
  const double d_source = distance(ledger.drag_source_on_fluid, rl.drag_source_on_fluid);
  const double d_pressure = distance(ledger.pressure_on_grains, rl.pressure_on_grains);
  std::printf(
      "[ coupling on %d ranks (%d x %d) ] %zu grains, CFD steps %d / %d, migrations %llu; max |dx| %.3g d, "
      "|dv| %.3g of %.3g m/s, |d alpha_f| %.3g, |d alpha_1| %.3g, |du| %.3g m/s (max %.3g); ledger: drag "
      "%.3g "
      "(of %.3g), source %.3g, pressure %.3g (of %.3g) N s; mapped - grain volume %.3g (rel)\n",
      dec.ranks(), rg.px, rg.py, ref.size(), steps, ref_steps, static_cast<unsigned long long>(migrations),
      dx / kDiameter, dv, vmax, daf, da1, du, reference.max_speed(), d_drag, drag_scale, d_source, d_pressure,
      pressure_scale, vf.mapped_volume / vf.grain_volume - 1.0);
  // Every grain's volume lands in the cells, those overlapping a neighbour's box included (the reverse halo
  // sum): the kernel's weights of a grain sum to 1 up to rounding (grain_cell_map.hpp), so the mapped volume
  // is the grains' volume to ~1e-15 relative; a lost ghost share would remove ~1e-3 of it here.
  EXPECT_NEAR(vf.grain_volume, grain_volume, 1e-13 * grain_volume);
  EXPECT_NEAR(vf.mapped_volume, vf.grain_volume, 1e-12 * vf.grain_volume);
  EXPECT_GT(migrations, 1U);
  // The CFD steps: each one's length is the same function of the fluid's velocities and the grains' largest
  // speed, which agree to ~1e-8 relative (below).
  EXPECT_NEAR(steps, ref_steps, 1);
  // The grains: the drag and pressure forces follow the pressure solution, which two solvers stopped at a
  // relative residual of 1e-8 give to about that; the dilute cloud keeps it there (measured 1.5e-8 d and
  // 5e-8 m/s on 2-4 ranks, 1e-12 d on one rank, whose only difference is the summation order). Bounds: 1e-6 d
  // and 1e-6 of the largest speed, a hundred times the measured spread and far below anything the coupling
  // resolves (cells of 3.3 d).
  EXPECT_LT(dx, 1e-6 * kDiameter);
  EXPECT_LT(dv, 1e-6 * vmax);
  // The fields: the void fraction moves with the grains (|d alpha_f| ~ (V_p / V_c) |dx| / h per grain, 1e-10
  // here); alpha_1 and u as the fluid on ranks alone (test_fluid_solver_on_ranks.cpp: 1e-5 of each scale).
  EXPECT_LT(daf, 1e-8);
  EXPECT_LT(da1, 1e-5);
  EXPECT_LT(du, 1e-5 * reference.max_speed());
  // The momentum exchange over the run (the ranks' shares summed): the same forces on the same grains, 1e-6
  // of each total (measured ~1e-10).
  EXPECT_LT(d_drag, 1e-6 * drag_scale);
  EXPECT_LT(d_source, 1e-6 * drag_scale);
  EXPECT_LT(d_pressure, 1e-6 * pressure_scale);
}

}  // namespace

TEST(CouplingOnRanks, SettlingCloudWithSideWallsCutAlongX) {
  check(Case{}, RankGrid{world_size(), 1});
}

TEST(CouplingOnRanks, SettlingCloudTwoByTwo) {
  if (world_size() != 4) GTEST_SKIP() << "2 x 2 needs 4 ranks";
  check(Case{}, RankGrid{2, 2});
}

// Uneven boxes (what a coupled run's load balance makes): the first ones 3 cells wide, the last one the
// rest of the 12 cells.
TEST(CouplingOnRanks, SettlingCloudOnUnevenBoxes) {
  const int ranks = world_size();
  if (ranks < 2 || ranks > 4) GTEST_SKIP() << "2-4 ranks: boxes of 3 cells and the rest";
  std::array<std::vector<int>, 2> splits{std::vector<int>{}, std::vector<int>{0, 6}};
  for (int r = 0; r < ranks; ++r) splits[0].push_back(3 * r);
  splits[0].push_back(12);
  check(Case{}, RankGrid{ranks, 1}, &splits);
}

TEST(CouplingOnRanks, SettlingCloudInThePeriodicSlabCutAlongX) {
  check(Case{0.0045, true}, RankGrid{world_size(), 1});
}
