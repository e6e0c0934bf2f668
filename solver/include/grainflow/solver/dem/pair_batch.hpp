#pragma once
// A block of touching grain pairs in structure-of-arrays form, and the contact law applied to all of them in
// one loop that the compiler turns into SIMD lanes (AVX-512: eight pairs per instruction).
//
// The engine's force loop (solver/dem/force_schedule.cpp, the passes in solver/dem/force_loop/) works per
// block of neighbour-list rows:
//   1a. the distance test on every list entry, row by row; a touching pair's indices are appended without a
//       branch (force_loop/pair_collect.cpp);
//   1b. load_pair_constants() and gather_pair_fields(): the pair's constants, separation, radii, masses,
//       velocities, spins and history;
//   2.  evaluate_pair_batch(): the law (contact/contact_law.hpp, branch-free) on every pair of the block;
//   3.  scatter, in flat loops over the pairs (no per-row loop, whose short and varying trip count is
//       mispredicted at every row): the histories written back, the reactions added to the partners, each
//       row's own pairs summed from zero and added to its grain (force_loop/pair_scatter.cpp);
//   4.  the walls, the gate and the held force (force_loop/wall_contacts.cpp).
// Pass 3 makes the same additions in the same order as a loop that evaluates each pair where it finds it,
// and the SIMD lanes make the same IEEE operations as the scalar law (no fused multiply-adds: the build uses
// -ffp-contract=off), so the results are bit for bit those of the one-pass loop. (Pass 1a flat over the
// entries, with each entry's row from a running sum, measured 3 % slower than row by row.)
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "grainflow/solver/dem/contact_history.hpp"
#include "grainflow/solver/dem/material.hpp"

namespace grainflow::dem {

// One per thread, side by side in a vector: aligned to a cache line so that one thread's writes to its
// batch's counters (set_size() every block) do not share a line with the next thread's batch, whose
// uniform-constants flag load_pair_constants() reads every block (that false sharing cost 5 % of a
// 2-thread step on the reference case, docs/performance.md).
class alignas(64) PairBatch {
 public:
  // Per-pair fields. Inputs: the separation d = x_i - x_j (minimum image), |d|^2, radii, masses,
  // v_i - v_j, both spins, the pair constants, the history. Outputs: force and torque on i, en x Ft and the
  // partner's lever arm crj (the partner's torque), the rolling torque, overlap / (r_i + r_j), the history.
  enum Field : std::size_t {
    kDx,
    kDy,
    kDz,
    kRsq,
    kRi,
    kRj,
    kMi,
    kMj,
    kVrx,
    kVry,
    kVrz,
    kWix,
    kWiy,
    kWiz,
    kWjx,
    kWjy,
    kWjz,
    kLaw0,  // kMaxLawConstants fields: the pair's law constants (PairConstants::law, in the law's order)
    kLaw1,
    kLaw2,
    kLaw3,
    kLaw4,
    kLaw5,
    kHistory0,  // kContactHistoryValues fields: the contact history in record order, updated in place
    kFx = kHistory0 + kContactHistoryValues,
    kFy,
    kFz,
    kTx,
    kTy,
    kTz,
    kEx,
    kEy,
    kEz,
    kCrj,
    kRatio,
    kFieldCount
  };

  static_assert(kHistory0 - kLaw0 == kMaxLawConstants, "one batch field per law constant");

  // The batch field of value c of `Part`'s history (contact_history.hpp: the parts' record order).
  template <class Part>
  static constexpr Field history_field(std::size_t c) {
    return static_cast<Field>(kHistory0 + history_offset<Part>() + c);
  }

  explicit PairBatch(std::size_t capacity = 128) { reserve(capacity); }

  std::size_t size() const { return size_; }
  std::size_t capacity() const { return capacity_; }
  void clear() { size_ = 0; }
  // Grows the block (keeping nothing: call on an empty block) so that it holds at least n pairs.
  void reserve(std::size_t n) {
    if (n <= capacity_) return;
    capacity_ = n;
    data_.assign(kFieldCount * capacity_, 0.0);
    entry_.assign(capacity_, 0);
    partner_.assign(capacity_, 0);
    row_.assign(capacity_, 0);
    broken_.assign(capacity_ + 1, 0);
    row_sums_.assign(6 * capacity_, 0.0);
    uniform_valid_ = false;
  }
  // One grain type: the pair-constant fields hold the same values for every pair. They are written over the
  // whole capacity once (again only when the constants or the capacity change), not per pair.
  void fill_uniform_constants(const PairConstants& pc) {
    if (uniform_valid_ && uniform_ == pc.law) return;
    for (std::size_t f = 0; f < kMaxLawConstants; ++f) {
      double* dst = field(static_cast<Field>(kLaw0 + f));
      for (std::size_t m = 0; m < capacity_; ++m) dst[m] = pc.law[f];
    }
    uniform_ = pc.law;
    uniform_valid_ = true;
  }

  double* field(Field f) { return data_.data() + static_cast<std::size_t>(f) * capacity_; }
  // The fields of `Part`'s history values, in order.
  template <class Part>
  std::array<double*, Part::History::kSize> history_fields() {
    std::array<double*, Part::History::kSize> out{};
    for (std::size_t c = 0; c < out.size(); ++c) out[c] = field(history_field<Part>(c));
    return out;
  }
  const double* field(Field f) const { return data_.data() + static_cast<std::size_t>(f) * capacity_; }
  std::uint32_t* entry() { return entry_.data(); }      // neighbour-list entry k of each pair
  std::uint32_t* partner() { return partner_.data(); }  // slot j of each pair's partner
  std::uint32_t* row() { return row_.data(); }          // slot i of each pair's row grain
  // Entries of the block's rows whose pair came apart (their history is cleared); written without a branch,
  // so one slot more than the block's entries.
  std::uint32_t* broken() { return broken_.data(); }
  // The scatter's per-row sums of the pairs' force (c = 0, 1, 2) and torque (c = 3, 4, 5) on the row grain:
  // one slot per row of the block (a block has at most capacity() rows).
  double* row_sum(std::size_t c) { return row_sums_.data() + c * capacity_; }
  // Pairs are appended without a branch: the gather writes every candidate's fields at the slot after the
  // last touching pair and advances its own count only when the pair touches, then sets the size.
  void set_size(std::size_t n) { size_ = n; }

 private:
  std::size_t size_ = 0;
  std::size_t capacity_ = 0;
  std::vector<double> data_, row_sums_;
  std::vector<std::uint32_t> entry_, partner_, row_, broken_;
  std::array<double, kMaxLawConstants> uniform_{};
  bool uniform_valid_ = false;
};

// The grains' arrays that pass 1b reads (the particle store's, structure of arrays).
struct GrainArrays {
  const double *x, *y, *z, *vx, *vy, *vz, *wx, *wy, *wz, *radius, *mass;
};

// Pass 1b: for the pairs the gather appended (row(), partner(), entry() set, size() set), the separation
// d = x_i - x_j (minimum image over `period` when kPeriodic: walls.hpp) and |d|^2 with the same operations
// as the distance test, radii, masses, v_i - v_j, both spins and the histories (roll: null without rolling
// friction). The pair constants are not touched (fill_uniform_constants() or the caller). In pair_batch.cpp,
// on __restrict copies of the pointers: the loops become SIMD gathers.
template <bool kPeriodic>
void gather_pair_fields(PairBatch& b, const GrainArrays& g, double period, const ShearHistory* shear,
                        const RollHistory* roll);

// Pass 1b (the constants): each appended pair's constants from the table, by the two grains' types
// (`type`, indexed by slot); with a single grain type, fill_uniform_constants() once.
void load_pair_constants(PairBatch& b, const PairTable& table, const std::uint16_t* type);

// Pass 2: the contact law composed with the normal part `Normal` (contact/contact_law.hpp) on every pair of
// the block, the geometry built as the one-pass
// loop built it: en = d/|d|, dn = r_i + r_j - |d|, R* = r_i r_j/(r_i + r_j), m* = m_i m_j/(m_i + m_j), lever
// arms r - dn/2, surface relative rotation cri w_i + crj w_j, rolling relative rotation w_i - w_j. Updates
// the history fields in place and fills the outputs. Compiled in pair_batch.cpp with the solver's flags,
// where the loop becomes SIMD lanes; test_pair_batch checks it against the scalar law bit for bit.
// Instantiated for every registered normal part (contact/normal_models.hpp).
template <class Normal>
void evaluate_pair_batch(PairBatch& b, double dt, bool rolling, bool limit_force, bool shear_update);

}  // namespace grainflow::dem
