#pragma once
// Per-contact memory of the Hertz-Mindlin law: the tangential spring (LIGGGHTS history values
// shearx/y/z) and the rolling spring torque (epsd2 history r_torque_old x/y/z). Zero means "no contact".
//
// The engine stores the two parts in separate arrays (ShearHistory, RollHistory: 24 B each), and the
// rolling one only once some interaction has rolling friction: without it the kernel never reads or writes
// it, so an absent rolling array is the same as one full of zeros. ContactHistory (both parts, 48 B) is the
// combined record of the restart format (engine_state.hpp) and of the diagnostic accessors.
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

// Tangential spring of one contact (ContactHistory::shear).
struct ShearHistory {
  double shear[3] = {0.0, 0.0, 0.0};  // accumulated tangential displacement (m)

  bool empty() const { return shear[0] == 0.0 && shear[1] == 0.0 && shear[2] == 0.0; }
  void clear() { *this = ShearHistory{}; }
};

// Rolling spring torque of one contact (ContactHistory::roll).
struct RollHistory {
  double roll[3] = {0.0, 0.0, 0.0};  // rolling spring torque (N m)

  bool empty() const { return roll[0] == 0.0 && roll[1] == 0.0 && roll[2] == 0.0; }
  void clear() { *this = RollHistory{}; }
};

// The combined record of one contact (roll = 0 when no rolling array is kept).
inline ContactHistory combine_history(const ShearHistory& s, const RollHistory* r) {
  ContactHistory h;
  for (int c = 0; c < 3; ++c) {
    h.shear[c] = s.shear[c];
    h.roll[c] = r ? r->roll[c] : 0.0;
  }
  return h;
}

}  // namespace grainflow::dem
