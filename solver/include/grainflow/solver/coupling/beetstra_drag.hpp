#pragma once
// Beetstra, van der Hoef & Kuipers (2007) drag on a grain in a monodisperse array, AIChE J. 53(2):489-501,
// eq. for monodisperse systems (the same form as OpenFOAM's dragModels::Beetstra and CFDEM's BeetstraDrag),
// a fit to lattice-Boltzmann simulations of random arrays of spheres, 0.1 <= phi <= 0.6, Re_s up to 1000 (on
// average within 10% of the simulation data, the paper's abstract):
//
//   phi  = 1 - alpha_f                                   solid fraction
//   Re_s = alpha_f rho_f |u_f - v_p| d / mu_f            Reynolds number of the superficial slip
//   F0   = 10 phi / alpha_f^2 + alpha_f^2 (1 + 1.5 sqrt(phi))                      (van der Hoef et al. 2005)
//   F1   = 0.413 Re_s / (24 alpha_f^2) (1/alpha_f + 3 phi alpha_f + 8.4 Re_s^-0.343)
//                                      / (1 + 10^(3 phi) Re_s^(-(1 + 4 phi)/2))
//   F_d  = 3 pi mu_f d alpha_f (F0 + F1) (u_f - v_p)  =  beta (u_f - v_p)
//
// F = F0 + F1 is the drag normalised with the Stokes drag of the superficial slip, 3 pi mu d alpha_f |du|. It
// is the force on a grain less its share of the mean pressure gradient (in a fixed bed the total fluid force
// is F_d / alpha_f), so it pairs with model A's -V_p grad P as Di Felice's law does (di_felice_drag.hpp).
//
// Limits: phi -> 0, Re_s -> 0 gives F -> 1, Stokes' 3 pi mu d du for a single grain (Di Felice: 0.96 of it).
// phi -> 0 at finite Re_s is outside the fitted range: F(0, Re) lies 6% below Schiller & Naumann's
// 1 + 0.15 Re^0.687 at Re = 1, 7% at 4, and 16% above at Re = 100. At low Re the dense limit is the
// Carman-Kozeny bed (180 instead of Ergun's 150, i.e. 20% above Ergun's viscous term), which is what the
// lattice-Boltzmann data show ("markedly different from the Ergun equation", the paper's abstract).
//
// F1 is evaluated with numerator and denominator multiplied by Re_s^((1 + 4 phi)/2), which is finite at zero
// slip (F1 -> 0 as Re_s^(0.657 + (1 + 4 phi)/2)) and needs no residual Reynolds number.
#include <algorithm>
#include <cmath>
#include <string_view>

#include "grainflow/solver/coupling/drag_coefficient.hpp"

namespace grainflow::coupling {

// slip_speed = |u_f - v_p| [m/s]; d [m]; rho_f [kg/m^3]; mu_f [Pa s] > 0; alpha_f in (0, 1].
inline DragCoefficient beetstra_drag(double d, double rho_f, double mu_f, double alpha_f, double slip_speed) {
  constexpr double pi = 3.14159265358979323846;
  DragCoefficient c;
  c.chi = 0.0;
  const double a = alpha_f;
  const double phi = std::max(0.0, 1.0 - a);
  const double re = a * rho_f * d / mu_f * slip_speed;
  c.reynolds = re;
  const double f0 = 10.0 * phi / (a * a) + a * a * (1.0 + 1.5 * std::sqrt(phi));
  const double e = 0.5 * (1.0 + 4.0 * phi);  // >= 0.5 > 0.343
  const double re_e = std::pow(re, e);
  const double f1 = 0.413 * re / (24.0 * a * a) *
                    ((1.0 / a + 3.0 * phi * a) * re_e + 8.4 * std::pow(re, e - 0.343)) /
                    (re_e + std::pow(10.0, 3.0 * phi));
  c.beta = 3.0 * pi * mu_f * d * a * (f0 + f1);
  return c;
}

// The registered law (drag_models.hpp).
struct BeetstraDrag {
  static constexpr std::string_view kName = "beetstra";
  static constexpr std::string_view kDescription = "Beetstra, van der Hoef & Kuipers (2007) drag";
  static DragCoefficient coefficient(double d, double rho_f, double mu_f, double alpha_f, double slip_speed) {
    return beetstra_drag(d, rho_f, mu_f, alpha_f, slip_speed);
  }
};

}  // namespace grainflow::coupling
