// The DEM force loop as a schedule over its passes (solver/dem/force_loop/), in the order of one force
// evaluation; the determinism rules that make it bitwise thread-count independent are in docs/dem.md,
// "Force loop".
#include <algorithm>

#include <omp.h>

#include "force_loop/force_arrays.hpp"
#include "force_loop/kick_drift.hpp"
#include "force_loop/pair_collect.hpp"
#include "force_loop/pair_scatter.hpp"
#include "force_loop/wall_contacts.hpp"
#include "grainflow/solver/dem/engine.hpp"
#include "grainflow/solver/dem/pair_batch.hpp"

namespace grainflow::dem {

force_loop::KickDrift Engine::kick_drift_pass() {
  return force_loop::KickDrift{&p_, x0_.data(), y0_.data(), z0_.data(), cfg_.tank, cfg_.gravity, cfg_.dt};
}

force_loop::WallPass Engine::wall_pass() {
  force_loop::WallPass w;
  w.planes = planes_.data();
  w.nplanes = planes_.size();
  w.gate = &gate_;
  w.gate_on = gate_.present(time_);
  w.gate_velocity = gate_.velocity(time_);
  w.gate_x0 = cfg_.gate.face_x;
  w.gate_x1 = cfg_.gate.face_x + cfg_.gate.thickness;
  w.table = &table_;
  w.shear = wall_shear_.data();
  w.roll = wall_roll_.empty() ? nullptr : wall_roll_.data();
  w.slots = wall_slots_;
  if (wall_near_.size() != p_.size()) wall_near_.assign(p_.size(), 0);
  w.held = wall_held_.data();
  w.near = wall_near_.data();
  w.dt = cfg_.dt;
  w.time = time_;
  w.limit_force = cfg_.limit_normal_force;
  w.shear_update = !compute_forces_setup_;
  w.held_force = p_.held_force_enabled() && !compute_forces_setup_ ? &p_ : nullptr;
  return w;
}

void Engine::compute_forces() {
  double max_d2 = 0.0;
  unsigned lost = 0;
  compute_forces(false, max_d2, lost);
}

// The contact law's normal part, rolling friction and the periodic slab are chosen here, once per
// evaluation: the loops below are compiled for each combination (no branch or virtual call per contact).
void Engine::compute_forces(bool drift_next, double& max_d2, unsigned& lost) {
  with_normal_model(table_.normal_model(), [&](auto normal) {
    using Normal = decltype(normal);
    if (rolling_) {
      if (cfg_.tank.periodic_y)
        compute_forces_impl<Normal, true, true>(drift_next, max_d2, lost);
      else
        compute_forces_impl<Normal, true, false>(drift_next, max_d2, lost);
    } else {
      if (cfg_.tank.periodic_y)
        compute_forces_impl<Normal, false, true>(drift_next, max_d2, lost);
      else
        compute_forces_impl<Normal, false, false>(drift_next, max_d2, lost);
    }
  });
}

// The list's chunks (NeighborList::chunks(): runs of chunk_rows() rows, or the cell grid's x slices); chunk c
// writes only into chunks c and c + 1, so the even chunks run in parallel, then the odd ones. Per chunk: body
// forces (even pass, for chunks c and c + 1, unless the fused drift of the step before set them), the wall
// marks, then per block of rows: distance test, constants, gather, law, scatter, walls and held force. After
// odd chunk c, chunks c and c + 1 are complete: their closing kick and the next step's kick and drift run
// there (drift_next). Each thread takes a fixed run of a pass's chunks, cut at equal rows (chunks on slices
// differ in size), so its arrays stay in its core's cache from step to step; which thread runs a chunk never
// changes a result.
template <class Normal, bool kRolling, bool kPeriodic>
void Engine::compute_forces_impl(bool drift_next, double& max_d2, unsigned& lost) {
  const std::size_t n = p_.size();
  const force_loop::ForceLoopArrays arrays = force_loop::force_loop_arrays(p_);
  const force_loop::WallPass walls = wall_pass();
  const force_loop::KickDrift integrate = kick_drift_pass();
  const double dt = cfg_.dt, period = cfg_.tank.width;
  const bool limit = cfg_.limit_normal_force, update = !compute_forces_setup_, body_set = body_forces_set_;
  const std::size_t nchunks = n == 0 ? 0 : nl_.chunks();
  auto begin = [this, nchunks, n](std::size_t c) {
    return c >= nchunks ? n : std::size_t{nl_.chunk_begin(c)};
  };
  const bool prefetch = nl_.chunk_rows() >= force_loop::kPrefetchWindow;
  ShearHistory* const shear = nl_.shear_data();
  RollHistory* const roll = kRolling ? nl_.roll_data() : nullptr;
  const int nt = threads();
  if (batches_.size() < static_cast<std::size_t>(nt)) batches_.resize(static_cast<std::size_t>(nt));
  double max_ratio = stats_.max_overlap_ratio;
  std::vector<std::size_t>& first = chunk_split_;  // thread t runs pass chunks [first[t], first[t + 1])
  for (std::size_t parity = 0; parity < 2; ++parity) {
    // The pass's chunks are parity, parity + 2, ...: cut them among the threads at equal rows.
    const std::size_t m = nchunks > parity ? (nchunks - parity + 1) / 2 : 0;
    std::size_t rows = 0;
    for (std::size_t k = 0; k < m; ++k) rows += begin(parity + 2 * k + 1) - begin(parity + 2 * k);
    first.assign(static_cast<std::size_t>(nt) + 1, m);
    first[0] = 0;
    for (std::size_t k = 0, t = 1, seen = 0; k < m && t < static_cast<std::size_t>(nt); ++k) {
      while (t < static_cast<std::size_t>(nt) && seen >= rows * t / static_cast<std::size_t>(nt))
        first[t++] = k;
      seen += begin(parity + 2 * k + 1) - begin(parity + 2 * k);
    }
#pragma omp parallel num_threads(nt) reduction(max : max_ratio, max_d2) reduction(| : lost)
    {
      // A team smaller than nt (nested or limited) takes the runs of the missing threads in turn.
      const auto t = static_cast<std::size_t>(omp_get_thread_num());
      const auto tn = static_cast<std::size_t>(omp_get_num_threads());
      PairBatch& b = batches_[t];
      for (std::size_t run = t; run < static_cast<std::size_t>(nt); run += tn)
        for (std::size_t k = first[run]; k < first[run + 1]; ++k) {
          const std::size_t c = parity + 2 * k;
          const std::size_t r0 = begin(c), row_end = begin(c + 1);
          if (parity == 0 && !body_set) force_loop::set_body_forces(arrays, cfg_.gravity, r0, begin(c + 2));
          force_loop::mark_wall_candidates(walls, arrays.grains, r0, row_end);
          for (std::size_t i0 = r0, i1 = r0; i0 < row_end; i0 = i1) {
            i1 = force_loop::collect_touching_pairs<kPeriodic>(b, arrays, nl_, period, i0, row_end, prefetch);
            load_pair_constants(b, table_, arrays.type);
            gather_pair_fields<kPeriodic>(b, arrays.grains, period, shear, roll);
            evaluate_pair_batch<Normal>(b, dt, kRolling, limit, update);
            force_loop::scatter_pair_forces<kRolling>(b, shear, roll, arrays.sums, i0, i1, max_ratio);
            force_loop::add_wall_and_held_forces<Normal, kRolling>(walls, arrays, i0, i1, max_ratio);
          }
          // Chunk 0 is complete after the even pass; odd chunk 1 takes it.
          if (drift_next && parity == 1)
            integrate.range<true, kPeriodic, true>(c == 1 ? 0 : r0, begin(c + 2), max_d2, lost);
        }
    }
  }
  if (drift_next && nchunks == 1) integrate.range<true, kPeriodic, true>(0, n, max_d2, lost);
  body_forces_set_ = drift_next;
  stats_.max_overlap_ratio = max_ratio;
}

}  // namespace grainflow::dem
