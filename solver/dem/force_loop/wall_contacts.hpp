#pragma once
// Pass 4 of the force loop: the tank's planes, the gate and the held per-grain force, for the grains near
// a wall only (a few per cent of them).
#include <cstddef>
#include <cstdint>

#include "force_arrays.hpp"
#include "grainflow/solver/dem/contact_history.hpp"
#include "grainflow/solver/dem/gate.hpp"
#include "grainflow/solver/dem/material.hpp"
#include "grainflow/solver/dem/walls.hpp"

namespace grainflow::dem::force_loop {

// What the wall pass reads and writes, for one force evaluation.
struct WallPass {
  const PlaneWall* planes = nullptr;
  std::size_t nplanes = 0;
  const Gate* gate = nullptr;
  bool gate_on = false;  // the gate exists at this time
  Vec3 gate_velocity;
  double gate_x0 = 0.0, gate_x1 = 0.0;  // the plate's faces in x
  const PairTable* table = nullptr;
  // wall_slots histories per grain (planes..., gate); roll null without a rolling history
  ShearHistory* shear = nullptr;
  RollHistory* roll = nullptr;
  std::size_t slots = 0;
  // One byte per grain: bit s set where wall slot s may hold a non-zero history (clear: it holds zero).
  std::uint8_t* held = nullptr;
  // The pass's scratch: non-zero for the grains that need the wall law this evaluation.
  std::uint8_t* near = nullptr;
  double dt = 0.0, time = 0.0;
  bool limit_force = false, shear_update = true;
  // The held per-grain force (ParticleStore::held_beta ...; a coupled run's drag): null when off.
  ParticleStore* held_force = nullptr;
};

// near[i] for grains [i0, i1): a held wall history, a plane closer than r_i, or the gate's x range
// overlapped while the gate exists. One SIMD loop per plane, with the distance the wall law computes (the
// same value, so the same test).
void mark_wall_candidates(const WallPass& w, const GrainArrays& g, std::size_t i0, std::size_t i1);

// The wall law (the pair law composed with `Normal`, with R* = r_i, m* = m_i) for every marked grain of [i0,
// i1) against each plane it touches and the gate, histories cleared where a contact ended; then the held
// force. Added to the grain's sums after its pairs (the order of a one-pass loop); the largest overlap folded
// into max_ratio.
template <class Normal, bool kRolling>
void add_wall_and_held_forces(const WallPass& w, const ForceLoopArrays& a, std::size_t i0, std::size_t i1,
                              double& max_ratio);

}  // namespace grainflow::dem::force_loop
