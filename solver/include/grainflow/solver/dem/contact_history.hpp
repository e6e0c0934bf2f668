#pragma once
// Per-contact memory of the Hertz-Mindlin law: the tangential spring (LIGGGHTS history values
// shearx/y/z) and the rolling spring torque (epsd2 history r_torque_old x/y/z). Zero means "no contact".
namespace grainflow::dem {

struct ContactHistory {
  double shear[3] = {0.0, 0.0, 0.0};  // accumulated tangential displacement (m)
  double roll[3] = {0.0, 0.0, 0.0};   // rolling spring torque (N m)

  bool empty() const {
    return shear[0] == 0.0 && shear[1] == 0.0 && shear[2] == 0.0 && roll[0] == 0.0 && roll[1] == 0.0 &&
           roll[2] == 0.0;
  }
  void clear() { *this = ContactHistory{}; }
};

}  // namespace grainflow::dem
