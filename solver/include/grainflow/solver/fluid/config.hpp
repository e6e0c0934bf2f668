#pragma once
// Parameters of the fluid solver, each declared once: name, unit, default, allowed range, one line of doc.
// The solver depends on nothing outside solver/; the job layer maps its spec onto this struct.
#include <stdexcept>
#include <string>

#include "grainflow/api/physical_constants.hpp"
#include "grainflow/solver/fluid/grid.hpp"

namespace grainflow::fluid {

struct Phase {
  double rho = 1000.0;  // density [kg/m^3], > 0
  double mu = 1.0e-3;   // dynamic viscosity [Pa s], >= 0
};

struct TimeStepControl {
  double max_courant = 0.5;        // max |u| dt / h summed over directions [-], (0, 1]
  double max_alpha_courant = 0.5;  // max outgoing volumetric flux dt / (alpha_f V) per cell [-], (0, 1]
  double viscous_factor = 0.3;     // dt <= factor / (2 nu_max sum 1/h^2) [-], (0, 0.45] (explicit viscous)
  double capillary_factor = 0.5;   // dt <= factor sqrt(rho_mean h^3 / (2 pi sigma)) (Brackbill 1992) [-], > 0
  double max_dt = 1.0e-2;          // upper bound [s], > 0
  double initial_dt = 1.0e-4;      // first step when the fluid is at rest [s], > 0
  double max_growth = 1.2;         // dt_new <= growth dt_old [-], >= 1
};

struct FluidConfig {
  Grid grid;
  Boundaries bc = Boundaries::open_tank();
  Phase water{998.2, 1.0e-3};                            // phase 1 (alpha_1 = 1), water at 20 C
  Phase air{1.2, 1.8e-5};                                // phase 2 (alpha_1 = 0), air at 20 C
  Vec3 gravity{0.0, 0.0, -physical_constants::gravity};  // [m/s^2]
  double sigma = 0.0;            // surface tension [N/m], >= 0 (0 switches CSF off); water/air 0.07
  double c_alpha = 1.0;          // interface compression factor in u_r = c_alpha |u| n (eq 4) [-], [0, 4]
  int n_correctors = 2;          // PISO pressure correctors [-], [1, 10]; the paper uses PISO (>= 2)
  double pressure_tol = 1.0e-8;  // relative residual |b - A p| / |b| of each pressure solve [-], (0, 1e-3]
  int pressure_max_iter = 400;   // MG-PCG iteration cap [-], >= 1
  int alpha_subcycles_max = 8;   // VOF sub-steps allowed when the flux Courant exceeds the bound [-], >= 1
  TimeStepControl dt;

  void validate() const {
    auto req = [](bool ok, const char* what) {
      if (!ok) throw std::invalid_argument(std::string("FluidConfig: ") + what);
    };
    bc.validate();
    for (int d = 0; d < 3; ++d) req(grid.n[static_cast<std::size_t>(d)] >= 1, "grid.n >= 1");
    req(water.rho > 0 && air.rho > 0, "densities > 0");
    req(water.mu >= 0 && air.mu >= 0, "viscosities >= 0");
    req(sigma >= 0, "sigma >= 0");
    req(c_alpha >= 0 && c_alpha <= 4, "c_alpha in [0, 4]");
    req(n_correctors >= 1 && n_correctors <= 10, "n_correctors in [1, 10]");
    req(pressure_tol > 0 && pressure_tol <= 1e-3, "pressure_tol in (0, 1e-3]");
    req(pressure_max_iter >= 1, "pressure_max_iter >= 1");
    req(alpha_subcycles_max >= 1, "alpha_subcycles_max >= 1");
    req(dt.max_courant > 0 && dt.max_courant <= 1, "dt.max_courant in (0, 1]");
    req(dt.max_alpha_courant > 0 && dt.max_alpha_courant <= 1, "dt.max_alpha_courant in (0, 1]");
    req(dt.viscous_factor > 0 && dt.viscous_factor <= 0.45, "dt.viscous_factor in (0, 0.45]");
    req(dt.capillary_factor > 0, "dt.capillary_factor > 0");
    req(dt.max_dt > 0 && dt.initial_dt > 0 && dt.max_growth >= 1, "dt bounds");
  }
};

}  // namespace grainflow::fluid
