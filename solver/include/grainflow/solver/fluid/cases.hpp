#pragma once
// Standard fluid set-ups shared by the verification tests and the benchmark.
#include <cmath>

#include "grainflow/api/physical_constants.hpp"
#include "grainflow/solver/fluid/config.hpp"
#include "grainflow/solver/fluid/fluid_solver.hpp"

namespace grainflow::fluid::cases {

// Martin & Moyce (1952) dam break, n² = 2: water column of width a = 0.05715 m and height 2a against the
// left wall of a 0.6 × 0.3 m tank (walls at x and the floor, open top, one periodic cell in y).
struct DamBreak {
  static constexpr double a = 0.05715;     // column width [m] (2.25 in)
  static constexpr double height = 2 * a;  // column height [m], n² = 2
  static constexpr double tank_x = 0.6, tank_z = 0.3;

  static FluidConfig config(int nx, int nz) {
    FluidConfig c;
    c.grid = Grid::box({nx, 1, nz}, {tank_x, tank_x / nx, tank_z});
    c.bc = Boundaries::open_tank();
    return c;
  }
  static void initialise(FluidSolver& s) {
    s.set_alpha1_indicator([](double x, double, double z) { return x < a && z < height; });
    s.set_hydrostatic_pressure();
  }
  // Residual column height H = η/(2a), η = Σ_k α_1 Δz over cell column i (0: the one at the left wall,
  // where Martin & Moyce read the height; 1: the second, free of wall-cell artefacts).
  static double residual_height(const FluidSolver& s, int i = 0) {
    const Grid& g = s.grid();
    double eta = 0.0;
    for (int k = 0; k < g.n[2]; ++k) eta += s.alpha1()(i, 0, k) * g.h[2];
    return eta / height;
  }
  // Surge front: x where α_1 along the bottom cell row last crosses 0.5 (linear between centres), over a.
  static double front(const FluidSolver& s) {
    const Grid& g = s.grid();
    const Array3& al = s.alpha1();
    int last = -1;
    for (int i = 0; i < g.n[0]; ++i)
      if (al(i, 0, 0) >= 0.5) last = i;
    if (last < 0) return 0.0;
    if (last == g.n[0] - 1) return g.face(0, g.n[0]) / a;
    const double a0 = al(last, 0, 0), a1 = al(last + 1, 0, 0);
    const double t = (a0 - 0.5) / std::max(a0 - a1, 1e-12);
    return (g.center(0, last) + t * g.h[0]) / a;
  }
  static double tau(double t) { return t * std::sqrt(physical_constants::gravity / a); }  // height time scale
  static double T(double t) {
    return t * std::sqrt(2.0 * physical_constants::gravity / a);
  }  // front time scale, n sqrt(g/a) t
};

}  // namespace grainflow::fluid::cases
