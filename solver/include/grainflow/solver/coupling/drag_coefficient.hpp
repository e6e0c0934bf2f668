#pragma once
// What a drag law (drag_models.hpp) gives for one grain: the linear coefficient of the drag at the current
// slip, F_d = beta (u_f - v_p), with u_f the interstitial fluid velocity at the grain. The coupling holds
// beta and u_f over the DEM sub-steps of a CFD step (cfd_dem_coupling.hpp).

namespace grainflow::coupling {

struct DragCoefficient {
  double reynolds = 0.0;  // Re_p = alpha_f rho_f |u_f - v_p| d / mu_f [-] (the superficial slip's)
  double chi = 3.7;       // voidage exponent of a law of the Di Felice form [-]; 0 for laws without one
  double beta = 0.0;      // F_d = beta (u_f - v_p) [N s/m], >= 0
};

}  // namespace grainflow::coupling
