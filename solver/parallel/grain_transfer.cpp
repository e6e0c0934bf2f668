#include "grainflow/solver/parallel/grain_transfer.hpp"

#include <algorithm>
#include <array>
#include <numeric>
#include <stdexcept>
#include <string>

namespace grainflow::parallel {

namespace {
using dem::ContactHistory;
using dem::ParticleStore;

// The double arrays of a grain record, in record order.
std::array<std::vector<double>*, 22> double_arrays(ParticleStore& p) {
  return {&p.x,  &p.y,  &p.z,  &p.vx, &p.vy, &p.vz, &p.wx, &p.wy,     &p.wz,   &p.fx,       &p.fy,
          &p.fz, &p.tx, &p.ty, &p.tz, &p.ex, &p.ey, &p.ez, &p.radius, &p.mass, &p.inv_mass, &p.inv_inertia};
}
std::array<const std::vector<double>*, 22> double_arrays(const ParticleStore& p) {
  return {&p.x,  &p.y,  &p.z,  &p.vx, &p.vy, &p.vz, &p.wx, &p.wy,     &p.wz,   &p.fx,       &p.fy,
          &p.fz, &p.tx, &p.ty, &p.tz, &p.ex, &p.ey, &p.ez, &p.radius, &p.mass, &p.inv_mass, &p.inv_inertia};
}
std::array<std::vector<double>*, kHeldValues> held_arrays(ParticleStore& p) {
  return {&p.held_beta,      &p.held_ux,        &p.held_uy,       &p.held_uz,
          &p.held_impulse_x, &p.held_impulse_y, &p.held_impulse_z};
}
std::array<const std::vector<double>*, kHeldValues> held_arrays(const ParticleStore& p) {
  return {&p.held_beta,      &p.held_ux,        &p.held_uy,       &p.held_uz,
          &p.held_impulse_x, &p.held_impulse_y, &p.held_impulse_z};
}

void append_history(const ContactHistory& h, double sign, std::vector<double>& out) {
  const auto* v = reinterpret_cast<const double*>(&h);  // trivially copyable, no padding (static_assert)
  for (std::size_t c = 0; c < dem::kContactHistoryValues; ++c) out.push_back(sign * v[c]);
}
const double* read_history(const double* in, ContactHistory& h) {
  auto* v = reinterpret_cast<double*>(&h);
  std::copy_n(in, dem::kContactHistoryValues, v);
  return in + dem::kContactHistoryValues;
}
}  // namespace

ContactHistory negated(ContactHistory h) {
  auto* v = reinterpret_cast<double*>(&h);
  for (std::size_t c = 0; c < dem::kContactHistoryValues; ++c) v[c] = -v[c];
  return h;
}

void reserve_grains(GrainSet& set, std::size_t n) {
  ParticleStore& p = set.grains;
  const std::size_t total = p.size() + n;
  for (auto* a : double_arrays(p)) a->reserve(total);
  if (p.held_force_enabled())
    for (auto* a : held_arrays(p)) a->reserve(total);
  p.id.reserve(total);
  p.type.reserve(total);
  p.color.reserve(total);
  set.wall.reserve(total * set.wall_slots);
}

void append_grains_at(const ParticleStore& p, const std::vector<std::uint32_t>& slots, GrainSet& set) {
  ParticleStore& out = set.grains;
  auto append = [&](const auto& src, auto& dst) {
    const std::size_t at = dst.size();
    dst.resize(at + slots.size());
    for (std::size_t k = 0; k < slots.size(); ++k) dst[at + k] = src[slots[k]];
  };
  const auto from = double_arrays(p);
  const auto to = double_arrays(out);
  for (std::size_t a = 0; a < from.size(); ++a) append(*from[a], *to[a]);
  if (out.held_force_enabled()) {
    const auto ht = held_arrays(out);
    if (p.held_force_enabled()) {
      const auto hf = held_arrays(p);
      for (std::size_t a = 0; a < hf.size(); ++a) append(*hf[a], *ht[a]);
    } else {
      for (auto* a : ht) a->resize(a->size() + slots.size(), 0.0);
    }
  }
  append(p.id, out.id);
  append(p.type, out.type);
  append(p.color, out.color);
}

std::size_t grain_record_size(bool held, std::size_t walls_touched) {
  return kGrainValues + (held ? kHeldValues : 0) + 1 + walls_touched * dem::kContactHistoryValues;
}

void append_grain(const ParticleStore& p, std::size_t slot, const ContactHistory* wall,
                  std::size_t wall_slots, std::vector<double>& out) {
  for (const auto* a : double_arrays(p)) out.push_back((*a)[slot]);
  out.push_back(static_cast<double>(p.id[slot]));
  out.push_back(static_cast<double>(p.type[slot]));
  out.push_back(static_cast<double>(p.color[slot]));
  if (p.held_force_enabled())
    for (const auto* a : held_arrays(p)) out.push_back((*a)[slot]);
  // The wall slots with a history (a bit each), then those histories: most grains touch no wall.
  unsigned mask = 0;
  for (std::size_t s = 0; s < wall_slots; ++s)
    if (!wall[s].empty()) mask |= 1U << s;
  out.push_back(static_cast<double>(mask));
  for (std::size_t s = 0; s < wall_slots; ++s)
    if (mask & (1U << s)) append_history(wall[s], 1.0, out);
}

const double* read_grain(const double* in, GrainSet& set) {
  ParticleStore& p = set.grains;
  for (auto* a : double_arrays(p)) a->push_back(*in++);
  p.id.push_back(static_cast<std::uint32_t>(*in++));
  p.type.push_back(static_cast<std::uint16_t>(*in++));
  p.color.push_back(static_cast<std::int32_t>(*in++));
  if (p.held_force_enabled())
    for (auto* a : held_arrays(p)) a->push_back(*in++);
  const auto mask = static_cast<unsigned>(*in++);
  for (std::size_t s = 0; s < set.wall_slots; ++s) {
    set.wall.emplace_back();
    if (mask & (1U << s)) in = read_history(in, set.wall.back());
  }
  return in;
}

bool read_grains_at_their_ids(const double* in, std::size_t count, bool held, ParticleStore& out) {
  const std::size_t record = grain_record_size(held, 0);
  constexpr std::size_t kId = 22, kType = 23, kColour = 24;  // after the 22 double arrays
  std::vector<std::uint8_t> seen(count, 0);
  for (std::size_t k = 0; k < count; ++k) {
    const double* r = in + k * record;
    const double id = r[kId];
    if (!(id >= 0.0 && id < static_cast<double>(count)) || r[record - 1] != 0.0) return false;
    std::uint8_t& s = seen[static_cast<std::size_t>(id)];
    if (s != 0) return false;
    s = 1;
  }
  const auto to = double_arrays(out);
  for (auto* a : to) a->resize(count);
  out.id.resize(count);
  out.type.resize(count);
  out.color.resize(count);
  const auto ht = held_arrays(out);
  if (held)
    for (auto* a : ht) a->resize(count);
  for (std::size_t k = 0; k < count; ++k) {
    const double* r = in + k * record;
    const auto i = static_cast<std::size_t>(r[kId]);
    for (std::size_t a = 0; a < to.size(); ++a) (*to[a])[i] = r[a];
    out.id[i] = static_cast<std::uint32_t>(i);
    out.type[i] = static_cast<std::uint16_t>(r[kType]);
    out.color[i] = static_cast<std::int32_t>(r[kColour]);
    if (held)
      for (std::size_t a = 0; a < ht.size(); ++a) (*ht[a])[i] = r[kGrainValues + a];
  }
  return true;
}

void append_contact(const ContactRecord& c, std::vector<double>& out) {
  out.push_back(static_cast<double>(c.a));
  out.push_back(static_cast<double>(c.b));
  append_history(c.history, 1.0, out);
}

const double* read_contact(const double* in, ContactRecord& c) {
  c.a = static_cast<std::uint32_t>(in[0]);
  c.b = static_cast<std::uint32_t>(in[1]);
  return read_history(in + 2, c.history);
}

void append_grain_block(const GrainSet& set, std::vector<double>& out) {
  out.push_back(static_cast<double>(set.grains.size()));
  for (std::size_t i = 0; i < set.grains.size(); ++i)
    append_grain(set.grains, i, set.wall.data() + i * set.wall_slots, set.wall_slots, out);
  out.push_back(static_cast<double>(set.contacts.size()));
  for (const ContactRecord& c : set.contacts) append_contact(c, out);
}

const double* read_grain_block(const double* in, GrainSet& set) {
  const auto grains = static_cast<std::size_t>(*in++);
  for (std::size_t k = 0; k < grains; ++k) in = read_grain(in, set);
  const auto contacts = static_cast<std::size_t>(*in++);
  for (std::size_t k = 0; k < contacts; ++k) {
    set.contacts.emplace_back();
    in = read_contact(in, set.contacts.back());
  }
  return in;
}

std::vector<ContactRecord> contact_records(const dem::EngineState& s) {
  std::vector<ContactRecord> out;
  const std::size_t rows = s.nl_offsets.empty() ? 0 : s.nl_offsets.size() - 1;
  for (std::size_t i = 0; i < rows; ++i)
    for (std::uint32_t k = s.nl_offsets[i]; k < s.nl_offsets[i + 1]; ++k) {
      if (s.nl_history[k].empty()) continue;
      const std::uint32_t row = s.nl_row_ids[i], partner = s.nl_row_ids[s.nl_neighbors[k]];
      // The list stores the history seen from the row's grain (neighbor_list.hpp).
      if (row < partner)
        out.push_back({row, partner, s.nl_history[k]});
      else
        out.push_back({partner, row, negated(s.nl_history[k])});
    }
  std::sort(out.begin(), out.end(), [](const ContactRecord& l, const ContactRecord& r) {
    return l.a != r.a ? l.a < r.a : l.b < r.b;
  });
  return out;
}

GrainSet grain_set_of(const dem::EngineState& state) {
  GrainSet set;
  set.grains = state.particles;
  set.wall = state.wall_history;
  set.wall_slots = static_cast<std::size_t>(state.wall_slots);
  set.contacts = contact_records(state);
  return set;
}

void clear_grains(GrainSet& set) {
  ParticleStore& p = set.grains;
  for (auto* a : double_arrays(p)) a->clear();
  for (auto* a : held_arrays(p)) a->clear();
  p.id.clear();
  p.type.clear();
  p.color.clear();
  set.wall.clear();
  set.contacts.clear();
}

void fill_engine_state(const GrainSet& set, const dem::EngineState& clock, dem::EngineState& s) {
  const ParticleStore& in = set.grains;
  const std::size_t n = in.size(), ws = set.wall_slots;
  if (set.wall.size() != n * ws)
    throw std::invalid_argument("grain transfer: " + std::to_string(set.wall.size()) +
                                " wall histories for " + std::to_string(n) + " grains of " +
                                std::to_string(ws) + " slots");
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0U);
  std::sort(order.begin(), order.end(),
            [&](std::uint32_t a, std::uint32_t b) { return in.id[a] < in.id[b]; });
  // The grains in id order, gathered into the state's arrays (their memory reused from the last time).
  ParticleStore& p = s.particles;
  if (in.held_force_enabled() && !p.held_force_enabled()) p.enable_held_force();
  auto gather = [&](const auto& src, auto& dst) {
    dst.resize(n);
    for (std::size_t k = 0; k < n; ++k) dst[k] = src[order[k]];
  };
  const auto from = double_arrays(in);
  const auto to = double_arrays(p);
  for (std::size_t a = 0; a < from.size(); ++a) gather(*from[a], *to[a]);
  if (in.held_force_enabled()) {
    const auto hf = held_arrays(in);
    const auto ht = held_arrays(p);
    for (std::size_t a = 0; a < hf.size(); ++a) gather(*hf[a], *ht[a]);
  }
  gather(in.id, p.id);
  gather(in.type, p.type);
  gather(in.color, p.color);
  for (std::size_t k = 1; k < n; ++k)
    if (p.id[k] == p.id[k - 1])
      throw std::invalid_argument("grain transfer: grain " + std::to_string(p.id[k]) + " received twice");
  s.wall_history.resize(n * ws);
  for (std::size_t k = 0; k < n; ++k)
    std::copy_n(set.wall.begin() + static_cast<std::ptrdiff_t>(order[k] * ws), ws,
                s.wall_history.begin() + static_cast<std::ptrdiff_t>(k * ws));
  // Slots are in id order, so a contact a < b sits in the row of a's slot with partner b's slot > a's, seen
  // from a: the half list's convention.
  auto slot_of = [&](std::uint32_t id) -> std::int64_t {
    const auto it = std::lower_bound(p.id.begin(), p.id.end(), id);
    return it != p.id.end() && *it == id ? it - p.id.begin() : -1;
  };
  std::vector<std::uint32_t> by_pair(set.contacts.size());
  std::iota(by_pair.begin(), by_pair.end(), 0U);
  std::stable_sort(by_pair.begin(), by_pair.end(), [&](std::uint32_t l, std::uint32_t r) {
    const ContactRecord &cl = set.contacts[l], &cr = set.contacts[r];
    return cl.a != cr.a ? cl.a < cr.a : cl.b < cr.b;
  });
  s.nl_offsets.assign(n + 1, 0);
  s.nl_neighbors.clear();
  s.nl_history.clear();
  const ContactRecord* previous = nullptr;
  for (const std::uint32_t k : by_pair) {
    const ContactRecord& c = set.contacts[k];
    const std::int64_t sa = slot_of(c.a), sb = slot_of(c.b);
    if (sa < 0 || sb < 0 || c.a >= c.b) continue;
    if (previous && previous->a == c.a && previous->b == c.b)
      continue;  // a contact received twice: the first
    previous = &c;
    ++s.nl_offsets[static_cast<std::size_t>(sa) + 1];
    s.nl_neighbors.push_back(static_cast<std::uint32_t>(sb));
    s.nl_history.push_back(c.history);
  }
  for (std::size_t i = 0; i < n; ++i) s.nl_offsets[i + 1] += s.nl_offsets[i];
  s.nl_touching.assign(s.nl_neighbors.size(), 1);
  s.nl_row_ids = p.id;
  s.x0 = p.x;
  s.y0 = p.y;
  s.z0 = p.z;
  s.wall_slots = ws;
  s.gate = clock.gate;
  s.time = clock.time;
  s.dt = clock.dt;
  s.force_rebuild = true;
  s.stats = clock.stats;
  s.builds_since_reorder = 0;
}

dem::EngineState engine_state_of(const GrainSet& set, const dem::EngineState& clock) {
  dem::EngineState s;
  fill_engine_state(set, clock, s);
  return s;
}

}  // namespace grainflow::parallel
