#pragma once
// Linked cells + Verlet list with a skin. The list is a *half* list: each pair appears once, in the row of
// its lower slot (partner slot j > row i), so the force law is evaluated once per pair and its reaction is
// written to the partner (Newton's third law, as LIGGGHTS with `newton on`). The force loop is race-free
// without atomics and gives the same sums for any thread count through a fixed cut of the rows into chunks
// (chunk_rows()). Each entry carries its contact history (tangential spring, seen from the row's grain;
// rolling torque only when enabled); on a rebuild the history of every surviving pair is carried over by
// permanent id, across spatial reordering too (negated when the pair changes rows).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "grainflow/solver/dem/contact_history.hpp"
#include "grainflow/solver/dem/particles.hpp"
#include "grainflow/solver/dem/walls.hpp"

namespace grainflow::dem {

// Uniform cell grid over the tank, cell edge >= cutoff; periodic in y when the tank is.
class CellGrid {
 public:
  CellGrid() = default;
  CellGrid(const TankConfig& tank, double cutoff);
  std::uint32_t cell_of(double x, double y, double z) const;
  // The x slice (cell column index ix) of a point: cell_of(x, y, z) / (ny nz).
  int slice_of(double x) const { return std::clamp(static_cast<int>(std::floor(x / hx_)), 0, nx_ - 1); }
  int nx() const { return nx_; }
  int ny() const { return ny_; }
  int nz() const { return nz_; }
  std::size_t cells() const { return static_cast<std::size_t>(nx_) * ny_ * nz_; }
  // Stable counting sort of slots by cell index (the order used for spatial reordering). The cell index is
  // x-major ((ix nz + iz) ny + iy): an x slice of cells is consecutive. `ids_within_cells`: the slots of one
  // cell by permanent id instead of in their current order, so that the order depends on the grains' cells
  // and ids only, not on the order before (EngineConfig::reorder_ids_within_cells).
  std::vector<std::uint32_t> sorted_order(const ParticleStore& p, bool ids_within_cells = false) const;

 private:
  friend class NeighborList;
  int nx_ = 1, ny_ = 1, nz_ = 1;
  double hx_ = 1, hy_ = 1, hz_ = 1;
  bool periodic_y_ = false;
  double period_y_ = 0.0;
};

class NeighborList {
 public:
  // Rebuilds the list for the current positions: pairs with |xi - xj| < ri + rj + skin.
  // `old_slot_of_new[k]` is the slot particle k had when the previous list was built (identity if empty);
  // histories of pairs present before are carried over. Where `ghost` is given (one flag per particle), the
  // pairs of two flagged particles are left out.
  void build(const ParticleStore& p, const TankConfig& tank, const CellGrid& grid, double skin, int threads,
             const std::vector<std::uint32_t>& old_slot_of_new = {}, const std::uint8_t* ghost = nullptr);

  // Keep a rolling history per entry from now on (zero-filled; kept by every later build). Without it only
  // the tangential spring is stored: the kernel without rolling friction never touches the rolling part.
  void enable_rolling_history();
  bool has_rolling_history() const { return rolling_; }

  std::size_t rows() const { return offsets_.empty() ? 0 : offsets_.size() - 1; }
  std::uint32_t begin(std::size_t i) const { return offsets_[i]; }
  std::uint32_t end(std::size_t i) const { return offsets_[i + 1]; }
  std::uint32_t neighbor(std::uint32_t k) const { return j_[k]; }
  ShearHistory& shear(std::uint32_t k) { return shear_[k]; }
  const ShearHistory& shear(std::uint32_t k) const { return shear_[k]; }
  // Only with has_rolling_history().
  RollHistory& roll(std::uint32_t k) { return roll_[k]; }
  // The entry's combined history (roll = 0 without a rolling history).
  ContactHistory history(std::uint32_t k) const { return combine_history(history_view(), k); }
  // The per-part history arrays, one entry per list entry (rolling: null without a rolling history).
  HistoryView history_view() const { return {shear_.data(), rolling_ ? roll_.data() : nullptr}; }
  HistoryArrays history_arrays() { return {shear_.data(), rolling_ ? roll_.data() : nullptr}; }
  // The history of entry k is empty (no contact): the test ContactHistory::empty() makes on the combined
  // record.
  bool history_empty(std::uint32_t k) const { return shear_[k].empty() && (!rolling_ || roll_[k].empty()); }
  void clear_history(std::uint32_t k) {
    shear_[k].clear();
    if (rolling_) roll_[k].clear();
  }
  // 1 while the entry's pair touched at the last force evaluation (lets the force loop skip reading the
  // history of the many non-touching entries).
  std::uint8_t& touching(std::uint32_t k) { return touch_[k]; }
  std::size_t entries() const { return j_.size(); }
  // Raw arrays for the force loop (solver/dem/force_schedule.cpp, force_loop/), whose stores to the touching
  // bytes would otherwise make the compiler reload every vector's data pointer after each entry (a char store
  // may alias anything).
  const std::uint32_t* offsets_data() const { return offsets_.data(); }
  const std::uint32_t* neighbors_data() const { return j_.data(); }
  std::uint8_t* touching_data() { return touch_.data(); }
  ShearHistory* shear_data() { return shear_.data(); }
  RollHistory* roll_data() { return roll_.data(); }  // null without a rolling history
  // The partner window: every partner slot j of row i satisfies i < j < i + chunk_rows() (at least 256).
  // Derived from the list alone; the uniform chunks have this many rows.
  std::uint32_t chunk_rows() const { return chunk_; }
  // The force loop's chunks: chunk c holds rows [chunk_begin(c), chunk_begin(c + 1)), c < chunks(). Every
  // partner of a row lies in the row's chunk or the next one, so chunk c writes only into chunks c and c + 1:
  // the even chunks run in parallel, then the odd ones. A grain's sums follow the chunks' parity and its
  // rows' order, never the thread count. Two cuts:
  // - uniform (the default): chunks of chunk_rows() rows, a cut that follows the engine's own grain count;
  // - on cell slices (set_chunks_on_cell_slices): chunk c holds the rows whose cell lies in the grid's x
  // slice
  //   s0 + c, with s0 the first slice holding a row rounded down to even. A chunk's parity is then its
  //   slice's, the same in every engine over the same cell grid: two engines holding the same grain and its
  //   partners (a run on ranks and the same run on one rank) add its terms in the same order. Needs the rows
  //   in cell order (a build right after a spatial sort); a list whose rows are not falls back to uniform
  //   chunks (chunks_follow_slices() false).
  std::size_t chunks() const { return chunk_begin_.size() - 1; }
  std::uint32_t chunk_begin(std::size_t c) const { return chunk_begin_[c]; }
  void set_chunks_on_cell_slices(bool on) { slice_chunks_ = on; }
  bool chunks_follow_slices() const { return slices_used_; }
  // Recomputes the window and the chunks from the list (after build() and after a restored state). The cut on
  // cell slices reads the rows' x at the list's build (`x_at_build`, one per row) in `grid`.
  void update_chunking(const CellGrid& grid, const std::vector<double>& x_at_build);
  std::size_t bytes() const;

 private:
  friend class Engine;  // capture_state / restore_state (engine_state.cpp)
  std::vector<std::uint32_t> offsets_;
  std::vector<std::uint32_t> j_;
  std::vector<ShearHistory> shear_;
  std::vector<RollHistory> roll_;  // empty unless rolling_
  std::vector<std::uint8_t> touch_;
  std::vector<std::uint32_t> id_;  // permanent id of each row's particle (for the history carry-over)

  // The phases of build() (neighbor_list.cpp).
  void carry_out_histories(std::size_t n, int nt);
  void bin_into_cells(const ParticleStore& p, const CellGrid& grid);
  void append_row_partners(const ParticleStore& p, const TankConfig& tank, const CellGrid& grid, double skin,
                           std::size_t i, const std::uint8_t* ghost, std::vector<std::uint32_t>& out) const;
  void find_row_partners(const ParticleStore& p, const TankConfig& tank, const CellGrid& grid, double skin,
                         int nt, const std::uint8_t* ghost);
  void lay_out_rows(std::size_t n, int nt);
  void carry_in_histories(const ParticleStore& p, int nt, const std::vector<std::uint32_t>& old_slot_of_new);
  bool rolling_ = false;
  std::uint32_t chunk_ = 256;
  std::vector<std::uint32_t> chunk_begin_{0};  // chunks() + 1 row boundaries
  bool slice_chunks_ = false;                  // cut on cell slices where the rows allow it
  bool slices_used_ = false;                   // the current chunks are the cell slices
  // Rebuild scratch, kept between builds: reusing the same buffers (and the list's own arrays) instead of
  // freeing and reallocating them every rebuild keeps the heap from growing with freed, still-resident
  // blocks. carry_*: the compact copy of the carried histories (build(), step 1).
  std::vector<std::uint32_t> carry_offsets_, carry_partner_;
  std::vector<ShearHistory> carry_shear_;
  std::vector<RollHistory> carry_roll_;
  std::vector<std::uint32_t> cell_, cell_start_, cell_items_, fill_, counts_;
  std::vector<std::vector<std::uint32_t>> buf_;  // rows found by threads 1..nt-1 (thread 0 writes j_)
};

}  // namespace grainflow::dem
