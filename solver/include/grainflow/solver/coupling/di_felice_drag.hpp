#pragma once
// Di Felice (1994) drag on a grain in a suspension, in the "model A" form of CFDEM (Zhou et al. 2010):
//
//   Re_p = alpha_f rho_f |u_f - v_p| d / mu_f
//   C_d  = (0.63 + 4.8 / sqrt(Re_p))^2                         (Dallavalle 1948)
//   chi  = 3.7 - 0.65 exp(-(1.5 - log10 Re_p)^2 / 2)           (Di Felice 1994)
//   F_d  = (1/8) C_d rho_f pi d^2 alpha_f^(2 - chi) |u_f - v_p| (u_f - v_p)  =  beta (u_f - v_p)
//
// u_f is the interstitial (phase) velocity. Model A pairs this drag with the pressure-gradient force
// -V_p grad P on the grain and -alpha_f grad P in the fluid momentum equation (paper eq. 2). The paper's
// eq. 9 writes alpha_f^(1 - chi), the model-B exponent (drag defined with the superficial slip and the
// buoyancy taken out of the pressure gradient); with model A's pressure-gradient force the consistent
// exponent is 2 - chi, and that is what grainflow uses (docs/coupling.md).
//
// In the Stokes limit (Re_p -> 0) C_d -> 23.04/Re_p, chi -> 3.7 and F_d -> 2.88 pi mu d alpha_f^(1 - chi) du,
// 0.96 x the Stokes drag 3 pi mu d du for a single grain (alpha_f = 1): beta stays finite at zero slip.
#include <cmath>
#include <string_view>

#include "grainflow/solver/coupling/drag_coefficient.hpp"

namespace grainflow::coupling {

// slip_speed = |u_f - v_p| [m/s]; d [m]; rho_f [kg/m^3]; mu_f [Pa s] > 0; alpha_f in (0, 1].
inline DragCoefficient di_felice_drag(double d, double rho_f, double mu_f, double alpha_f,
                                      double slip_speed) {
  constexpr double pi = 3.14159265358979323846;
  DragCoefficient c;
  const double re_per_speed = alpha_f * rho_f * d / mu_f;  // Re_p / |du| [s/m]
  c.reynolds = re_per_speed * slip_speed;
  if (c.reynolds > 0.0) {
    const double l = 1.5 - std::log10(c.reynolds);
    c.chi = 3.7 - 0.65 * std::exp(-0.5 * l * l);
  }
  // C_d |du| = (0.63 sqrt|du| + 4.8 / sqrt(Re_p/|du|))^2: finite as |du| -> 0.
  const double root = 0.63 * std::sqrt(slip_speed) + 4.8 / std::sqrt(re_per_speed);
  c.beta = 0.125 * root * root * rho_f * pi * d * d * std::pow(alpha_f, 2.0 - c.chi);
  return c;
}

// The registered law (drag_models.hpp).
struct DiFeliceDrag {
  static constexpr std::string_view kName = "di_felice";
  static constexpr std::string_view kDescription = "Di Felice (1994) drag alpha_f^(2-chi)";
  static DragCoefficient coefficient(double d, double rho_f, double mu_f, double alpha_f, double slip_speed) {
    return di_felice_drag(d, rho_f, mu_f, alpha_f, slip_speed);
  }
};

}  // namespace grainflow::coupling
