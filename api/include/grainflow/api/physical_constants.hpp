#pragma once
// Physical constants shared by the job specification, the solver and the service: one value each. The
// solver's core libraries include this header (and no other from api/), so that a default gravity vector,
// the time scale sqrt(h0/g) of the estimates and the diagnostics' g are one number.
namespace grainflow::physical_constants {

// Gravitational acceleration [m/s^2], as in the reference paper's simulations and in LIGGGHTS's and
// OpenFOAM's example set-ups (the standard value 9.80665 differs by 0.03 %).
inline constexpr double gravity = 9.81;

}  // namespace grainflow::physical_constants
