#include "pair_scatter.hpp"

#include <algorithm>
#include <array>

namespace grainflow::dem::force_loop {

namespace {

// One part's updated history back into its array (each entry once: any order). The first part of the record
// (always kept) also folds the block's largest overlap into max_ratio (max: exact in any order), in the same
// loop: a loop of its own cost about 1 % of a 1-thread step on the reference case.
template <class Part>
void write_back_part_history(PairBatch& b, typename Part::History* const h, double& max_ratio) {
  constexpr std::size_t kSize = Part::History::kSize;
  constexpr bool kFoldRatio = history_offset<Part>() == 0;
  const std::uint32_t* const bk = b.entry();
  const double* const bratio = b.field(PairBatch::kRatio);
  const std::array<double*, kSize> src = b.history_fields<Part>();
  double ratio = max_ratio;
  for (std::size_t m = 0, np = b.size(); m < np; ++m) {
    double* e = h[bk[m]].values();
    for (std::size_t c = 0; c < kSize; ++c) e[c] = src[c][m];
    if constexpr (kFoldRatio) ratio = std::max(ratio, bratio[m]);
  }
  max_ratio = ratio;
}

// The histories back (a part without an array is skipped: the rolling one without kRolling).
template <bool kRolling>
void write_back_histories(PairBatch& b, HistoryArrays histories, double& max_ratio) {
  if constexpr (!kRolling) histories.roll = nullptr;
#define GRAINFLOW_WRITE_BACK_PART_HISTORY(Part, member) \
  if (histories.member != nullptr) write_back_part_history<Part>(b, histories.member, max_ratio);
  GRAINFLOW_FOR_EACH_HISTORY_PART(GRAINFLOW_WRITE_BACK_PART_HISTORY)
#undef GRAINFLOW_WRITE_BACK_PART_HISTORY
}

// The partners, flat over the block's pairs in list order: -F, and the torque -crj (en x Ft) + M_r (seen
// from j, en and Ft change sign). A partner j lies in a later row than its pair's row, so all of a grain's
// partner terms are in before its own row is finished (add_row_sums), in the order of a row-by-row loop.
template <bool kRolling>
void add_partner_reactions(PairBatch& b, const GrainSums& sums) {
  const std::uint32_t* const bj = b.partner();
  const double* const bfx = b.field(PairBatch::kFx);
  const double* const bfy = b.field(PairBatch::kFy);
  const double* const bfz = b.field(PairBatch::kFz);
  const double* const bex = b.field(PairBatch::kEx);
  const double* const bey = b.field(PairBatch::kEy);
  const double* const bez = b.field(PairBatch::kEz);
  const double* const bcrj = b.field(PairBatch::kCrj);
  const std::array<double*, RollHistory::kSize> bm = b.history_fields<Epsd2Rolling>();
  const double* const bm0 = bm[0];
  const double* const bm1 = bm[1];
  const double* const bm2 = bm[2];
  double* const ffx = sums.fx;
  double* const ffy = sums.fy;
  double* const ffz = sums.fz;
  double* const ttx = sums.tx;
  double* const tty = sums.ty;
  double* const ttz = sums.tz;
  for (std::size_t m = 0, np = b.size(); m < np; ++m) {
    const std::uint32_t j = bj[m];
    ffx[j] -= bfx[m];
    ffy[j] -= bfy[m];
    ffz[j] -= bfz[m];
    const double crj = bcrj[m];
    if constexpr (kRolling) {
      ttx[j] += -crj * bex[m] + bm0[m];
      tty[j] += -crj * bey[m] + bm1[m];
      ttz[j] += -crj * bez[m] + bm2[m];
    } else {
      ttx[j] -= crj * bex[m];
      tty[j] -= crj * bey[m];
      ttz[j] -= crj * bez[m];
    }
  }
}

// Each row's own pairs summed from zero in list order (flat: no per-row loop whose trip count of 0 to ~6 is
// mispredicted at every row), then added to what the grain holds, as the row loop did.
void add_row_sums(PairBatch& b, const GrainSums& sums, std::size_t i0, std::size_t i1) {
  const std::uint32_t* const bi = b.row();
  const double* const bf[6] = {b.field(PairBatch::kFx), b.field(PairBatch::kFy), b.field(PairBatch::kFz),
                               b.field(PairBatch::kTx), b.field(PairBatch::kTy), b.field(PairBatch::kTz)};
  const std::size_t nrows = i1 - i0;
  double* const rfx = b.row_sum(0);
  double* const rfy = b.row_sum(1);
  double* const rfz = b.row_sum(2);
  double* const rtx = b.row_sum(3);
  double* const rty = b.row_sum(4);
  double* const rtz = b.row_sum(5);
  for (std::size_t c = 0; c < 6; ++c) std::fill_n(b.row_sum(c), nrows, 0.0);
  for (std::size_t m = 0, np = b.size(); m < np; ++m) {
    const std::size_t r = bi[m] - i0;
    rfx[r] += bf[0][m];
    rfy[r] += bf[1][m];
    rfz[r] += bf[2][m];
    rtx[r] += bf[3][m];
    rty[r] += bf[4][m];
    rtz[r] += bf[5][m];
  }
  double* const ffx = sums.fx;
  double* const ffy = sums.fy;
  double* const ffz = sums.fz;
  double* const ttx = sums.tx;
  double* const tty = sums.ty;
  double* const ttz = sums.tz;
  for (std::size_t r = 0; r < nrows; ++r) {
    const std::size_t i = i0 + r;
    ffx[i] += rfx[r];
    ffy[i] += rfy[r];
    ffz[i] += rfz[r];
    ttx[i] += rtx[r];
    tty[i] += rty[r];
    ttz[i] += rtz[r];
  }
}

}  // namespace

template <bool kRolling>
void scatter_pair_forces(PairBatch& b, ShearHistory* shear, RollHistory* roll, const GrainSums& sums,
                         std::size_t i0, std::size_t i1, double& max_ratio) {
  write_back_histories<kRolling>(b, HistoryArrays{shear, roll}, max_ratio);
  add_partner_reactions<kRolling>(b, sums);
  add_row_sums(b, sums, i0, i1);
}

template void scatter_pair_forces<true>(PairBatch&, ShearHistory*, RollHistory*, const GrainSums&,
                                        std::size_t, std::size_t, double&);
template void scatter_pair_forces<false>(PairBatch&, ShearHistory*, RollHistory*, const GrainSums&,
                                         std::size_t, std::size_t, double&);

}  // namespace grainflow::dem::force_loop
