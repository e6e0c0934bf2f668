// Engine::exchange_grains: a rank's grains changed in place at a migration (engine.hpp). What the engine
// keeps is compacted within its own arrays; only the grains and contacts it receives are new. The list that
// results is a pseudo-list like a restored state's (only the touching pairs, each with its history); the
// forced rebuild of the next step carries the histories into the real list by permanent id
// (NeighborList::build), after a reorder that, with EngineConfig::reorder_ids_within_cells, puts the grains
// in the order of their cells and ids whatever order they arrived in.
#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

#include "grainflow/solver/dem/engine.hpp"

namespace grainflow::dem {

namespace {
constexpr std::uint32_t kNone = ~std::uint32_t{0};
using IdSlots = std::vector<std::pair<std::uint32_t, std::uint32_t>>;  // (id, slot), ordered by id

std::uint32_t slot_in(const IdSlots& by_id, std::uint32_t id) {
  const auto it = std::lower_bound(by_id.begin(), by_id.end(), std::make_pair(id, std::uint32_t{0}));
  return it != by_id.end() && it->first == id ? it->second : kNone;
}

bool has_roll(const ContactHistory& h) {
  return std::any_of(std::begin(h.roll), std::end(h.roll), [](double v) { return v != 0.0; });
}

// Compacts groups of `g` values: group k takes group kept[k] (kept ascending, so in place), then `size`
// groups.
template <class T>
void keep_groups(std::vector<T>& v, const std::vector<std::uint32_t>& kept, std::size_t g, std::size_t size) {
  for (std::size_t k = 0; k < kept.size(); ++k)
    if (kept[k] != k)
      std::copy_n(v.begin() + static_cast<std::ptrdiff_t>(kept[k] * g), g,
                  v.begin() + static_cast<std::ptrdiff_t>(k * g));
  v.resize(size * g);
}
}  // namespace

void Engine::exchange_grains(const std::vector<std::uint8_t>& keep,
                             const std::vector<std::uint8_t>& pairs_from, const ParticleStore& received,
                             const std::vector<ContactHistory>& received_wall,
                             const std::vector<ContactRecord>& contacts) {
  const std::size_t n = p_.size(), ws = wall_slots_, r = received.size();
  std::string error;
  if (keep.size() != n)
    error = std::to_string(keep.size()) + " keep flags for " + std::to_string(n) + " grains";
  else if (!pairs_from.empty() && pairs_from.size() != n)
    error = std::to_string(pairs_from.size()) + " pair flags for " + std::to_string(n) + " grains";
  else if (received_wall.size() != r * ws)
    error = std::to_string(received_wall.size()) + " wall histories for " + std::to_string(r) +
            " received grains of " + std::to_string(ws) + " slots";
  for (std::size_t g = 0; g < r && error.empty(); ++g)
    if (received.type[g] >= mats_.grains.size())
      error = "received grain " + std::to_string(received.id[g]) + " has an undefined material type";
  if (error.empty()) {
    std::vector<std::uint32_t> ids(received.id);
    std::sort(ids.begin(), ids.end());
    const auto twice = std::adjacent_find(ids.begin(), ids.end());
    if (twice != ids.end()) error = "grain " + std::to_string(*twice) + " received twice";
  }
  if (!error.empty()) throw std::invalid_argument("DEM engine: cannot exchange grains: " + error);

  // Rolling torques among what arrives: kept from now on, as a restored state keeps them.
  const bool roll_in = std::any_of(received_wall.begin(), received_wall.end(), has_roll) ||
                       std::any_of(contacts.begin(), contacts.end(),
                                   [](const ContactRecord& c) { return has_roll(c.history); });
  if (roll_in) enable_rolling_history();
  if (received.held_force_enabled() && !p_.held_force_enabled()) p_.enable_held_force();

  // The new slots: the kept grains in their order, then the received ones that replace none.
  std::vector<std::uint32_t> kept, new_of_old(n, kNone);
  kept.reserve(n);
  for (std::size_t s = 0; s < n; ++s)
    if (keep[s]) {
      new_of_old[s] = static_cast<std::uint32_t>(kept.size());
      kept.push_back(static_cast<std::uint32_t>(s));
    }
  IdSlots by_id;
  by_id.reserve(kept.size() + r);
  {
    std::vector<std::uint64_t> keys(kept.size());  // one 64-bit key per grain sorts faster than pairs
    for (std::size_t k = 0; k < kept.size(); ++k) keys[k] = (std::uint64_t{p_.id[kept[k]]} << 32) | k;
    std::sort(keys.begin(), keys.end());
    for (const std::uint64_t key : keys)
      by_id.emplace_back(static_cast<std::uint32_t>(key >> 32), static_cast<std::uint32_t>(key));
  }
  std::vector<std::uint32_t> at(r);
  std::size_t m = kept.size();
  for (std::size_t g = 0; g < r; ++g) {
    const std::uint32_t s = slot_in(by_id, received.id[g]);
    at[g] = s != kNone ? s : static_cast<std::uint32_t>(m++);
  }
  const std::size_t before = by_id.size();
  for (std::size_t g = 0; g < r; ++g)
    if (at[g] >= kept.size()) by_id.emplace_back(received.id[g], at[g]);
  std::sort(by_id.begin() + static_cast<std::ptrdiff_t>(before), by_id.end());
  std::inplace_merge(by_id.begin(), by_id.begin() + static_cast<std::ptrdiff_t>(before), by_id.end());

  // The pseudo-list over the new slots: a kept row's touching entries with a kept partner (where pairs_from
  // flags one of the two), then the received contacts in the row of their lower id's grain.
  auto entry_kept = [&](std::size_t o, std::uint32_t e) {
    const std::uint32_t j = nl_.j_[e];
    return !nl_.history_empty(e) && new_of_old[j] != kNone &&
           (pairs_from.empty() || pairs_from[o] || pairs_from[j]);
  };
  std::vector<std::uint32_t> offsets(m + 1, 0);
  for (std::size_t k = 0; k < kept.size(); ++k)
    for (std::uint32_t e = nl_.offsets_[kept[k]]; e < nl_.offsets_[kept[k] + 1]; ++e)
      offsets[k + 1] += entry_kept(kept[k], e) ? 1 : 0;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> contact_slots(contacts.size(), {kNone, kNone});
  for (std::size_t c = 0; c < contacts.size(); ++c) {
    const std::uint32_t sa = slot_in(by_id, contacts[c].a), sb = slot_in(by_id, contacts[c].b);
    if (sa == kNone || sb == kNone) continue;
    contact_slots[c] = {sa, sb};
    ++offsets[sa + 1];
  }
  for (std::size_t i = 0; i < m; ++i) offsets[i + 1] += offsets[i];
  const std::size_t entries = offsets[m];
  const bool rolling = nl_.rolling_;
  std::vector<std::uint32_t> partner(entries), fill(offsets.begin(), offsets.end() - 1);
  std::vector<ShearHistory> shear(entries);
  std::vector<RollHistory> roll(rolling ? entries : 0);
  for (std::size_t k = 0; k < kept.size(); ++k)
    for (std::uint32_t e = nl_.offsets_[kept[k]]; e < nl_.offsets_[kept[k] + 1]; ++e) {
      if (!entry_kept(kept[k], e)) continue;
      const std::uint32_t at_e = fill[k]++;
      partner[at_e] = new_of_old[nl_.j_[e]];
      shear[at_e] = nl_.shear_[e];
      if (rolling) roll[at_e] = nl_.roll_[e];
    }
  const HistoryArrays list_arrays{shear.data(), rolling ? roll.data() : nullptr};
  for (std::size_t c = 0; c < contacts.size(); ++c) {
    const auto [sa, sb] = contact_slots[c];
    if (sa == kNone) continue;
    const std::uint32_t at_e = fill[sa]++;
    partner[at_e] = sb;
    split_history(contacts[c].history, list_arrays, at_e);
  }

  // The wall histories and their held bits, then the grains themselves.
  keep_groups(wall_shear_, kept, ws, m);
  if (!wall_roll_.empty()) keep_groups(wall_roll_, kept, ws, m);
  keep_groups(wall_held_, kept, 1, m);
  for (std::size_t g = 0; g < r; ++g) {
    std::uint8_t held = 0;
    for (std::size_t w = 0; w < ws; ++w) {
      const ContactHistory& h = received_wall[g * ws + w];
      split_history(h, wall_history_arrays(), at[g] * ws + w);
      if (!h.empty()) held |= static_cast<std::uint8_t>(1U << w);
    }
    wall_held_[at[g]] = held;
  }
  p_.keep_and_place(kept, m, received, at);

  // Assigned, not moved: the list's arrays keep their capacity for the rebuild (a fresh, small block would be
  // regrown and faulted in at every migration).
  nl_.offsets_.assign(offsets.begin(), offsets.end());
  nl_.j_.assign(partner.begin(), partner.end());
  nl_.shear_.assign(shear.begin(), shear.end());
  if (rolling) nl_.roll_.assign(roll.begin(), roll.end());
  nl_.touch_.assign(entries, 1);
  nl_.id_ = p_.id;
  ghost_.clear();
  x0_ = p_.x;
  y0_ = p_.y;
  z0_ = p_.z;
  double rmax = 0.0;
  for (double rad : p_.radius) rmax = std::max(rmax, rad);
  grid_ = CellGrid(cfg_.tank, std::max({2.0 * rmax + cfg_.skin, cfg_.min_cell_size, 1e-12}));
  nl_.update_chunking(grid_, x0_);
  force_rebuild_ = true;
  builds_since_reorder_ = 0;
}

}  // namespace grainflow::dem
