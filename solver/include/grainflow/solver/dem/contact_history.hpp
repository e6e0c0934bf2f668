#pragma once
// The per-contact memory of the contact law, generated from the parts that keep one. Each such part declares
// its record (Part::History: kSize doubles, values(), all zero = no contact) and the names of the record's
// values (Part::kHistory), in its own header. GRAINFLOW_FOR_EACH_HISTORY_PART lists those parts once, in
// their order, and from that list come:
//   - ContactHistory, the combined record (one member per part, named as the part's record names it): the
//     restart format's record (engine_state.hpp) and the diagnostic accessors;
//   - contact_history_names(), the values' names in record order, which the restart format writes and checks;
//   - history_offset<Part>(), the part's first value in the record, which places the part's fields in the
//     pair batch (pair_batch.hpp); the batch's copy loops run over each part's kSize.
// The engine keeps each part in an array of its own (per neighbour-list entry and per wall slot): the
// tangential springs always, the rolling torques only once some interaction has rolling friction (an absent
// rolling array reads as zeros).
#include <array>
#include <cstddef>
#include <string_view>
#include <type_traits>

#include "grainflow/solver/dem/contact/epsd2_rolling.hpp"
#include "grainflow/solver/dem/contact/mindlin_tangential.hpp"

// X(Part, member): the parts with a per-contact history, in record order; `member` is the name of the
// part's values in its record (Part::History) and in ContactHistory.
#define GRAINFLOW_FOR_EACH_HISTORY_PART(X) X(MindlinTangential, shear) X(Epsd2Rolling, roll)

namespace grainflow::dem {

#define GRAINFLOW_HISTORY_SIZE(Part, member) +Part::History::kSize
// The number of doubles of one contact's history (all parts).
inline constexpr std::size_t kContactHistoryValues =
    0 GRAINFLOW_FOR_EACH_HISTORY_PART(GRAINFLOW_HISTORY_SIZE);
#undef GRAINFLOW_HISTORY_SIZE

// The first value of `Part`'s history in the combined record.
template <class Part>
constexpr std::size_t history_offset() {
  std::size_t offset = 0, found = kContactHistoryValues;
#define GRAINFLOW_HISTORY_OFFSET(P, member)              \
  if constexpr (std::is_same_v<Part, P>) found = offset; \
  offset += P::History::kSize;
  GRAINFLOW_FOR_EACH_HISTORY_PART(GRAINFLOW_HISTORY_OFFSET)
#undef GRAINFLOW_HISTORY_OFFSET
  return found;
}

// The names of the record's values in order ("shear_x", ..., "roll_z").
constexpr std::array<std::string_view, kContactHistoryValues> contact_history_names() {
  std::array<std::string_view, kContactHistoryValues> out{};
  std::size_t k = 0;
#define GRAINFLOW_HISTORY_NAMES(Part, member) \
  for (std::string_view n : Part::kHistory) out[k++] = n;
  GRAINFLOW_FOR_EACH_HISTORY_PART(GRAINFLOW_HISTORY_NAMES)
#undef GRAINFLOW_HISTORY_NAMES
  return out;
}

// One contact's whole history: each part's values under the part's member name, in record order, with no
// padding (the restart format writes the records as they lie in memory).
struct ContactHistory {
#define GRAINFLOW_HISTORY_MEMBER(Part, member) double member[Part::History::kSize] = {};
  GRAINFLOW_FOR_EACH_HISTORY_PART(GRAINFLOW_HISTORY_MEMBER)
#undef GRAINFLOW_HISTORY_MEMBER

  bool empty() const {
    bool any = false;
#define GRAINFLOW_HISTORY_ANY(Part, member) \
  for (double v : member) any = any || v != 0.0;
    GRAINFLOW_FOR_EACH_HISTORY_PART(GRAINFLOW_HISTORY_ANY)
#undef GRAINFLOW_HISTORY_ANY
    return !any;
  }
  void clear() {
    *this = ContactHistory{};
  }
};
static_assert(sizeof(ContactHistory) == kContactHistoryValues * sizeof(double), "no padding in the record");
static_assert(std::is_trivially_copyable_v<ContactHistory>);

// The engine's per-part history arrays, one pointer per part (null: the array is not kept and reads as
// zeros). HistoryView reads, HistoryArrays also writes.
template <bool kConst>
struct BasicHistoryArrays {
#define GRAINFLOW_HISTORY_ARRAY(Part, member) \
  std::conditional_t<kConst, const Part::History*, Part::History*> member = nullptr;
  GRAINFLOW_FOR_EACH_HISTORY_PART(GRAINFLOW_HISTORY_ARRAY)
#undef GRAINFLOW_HISTORY_ARRAY
};
using HistoryView = BasicHistoryArrays<true>;
using HistoryArrays = BasicHistoryArrays<false>;

// The combined record of entry k of the arrays, and back (a part without an array is skipped).
inline ContactHistory combine_history(const HistoryView& a, std::size_t k) {
  ContactHistory h;
#define GRAINFLOW_HISTORY_COMBINE(Part, member) \
  if (a.member)                                 \
    for (std::size_t c = 0; c < Part::History::kSize; ++c) h.member[c] = a.member[k].member[c];
  GRAINFLOW_FOR_EACH_HISTORY_PART(GRAINFLOW_HISTORY_COMBINE)
#undef GRAINFLOW_HISTORY_COMBINE
  return h;
}
inline void split_history(const ContactHistory& h, const HistoryArrays& a, std::size_t k) {
#define GRAINFLOW_HISTORY_SPLIT(Part, member) \
  if (a.member)                               \
    for (std::size_t c = 0; c < Part::History::kSize; ++c) a.member[k].member[c] = h.member[c];
  GRAINFLOW_FOR_EACH_HISTORY_PART(GRAINFLOW_HISTORY_SPLIT)
#undef GRAINFLOW_HISTORY_SPLIT
}

}  // namespace grainflow::dem
