// Engine state capture / restore and its binary format (engine_state.hpp). Nothing here runs in the step
// loop.
#include "grainflow/solver/dem/engine_state.hpp"

#include <algorithm>
#include <istream>
#include <iterator>
#include <ostream>
#include <sstream>

namespace grainflow::dem {
namespace {

constexpr char kMagic[8] = {'G', 'F', 'D', 'E', 'M', 'S', 'T', '1'};

// The contact history's layout as the law's parts declare it (contact_history.hpp): its values' names in
// record order, separated by spaces. Written before the records and checked on reading, so that a state
// saved by a build with other history parts is refused by name rather than misread.
std::string history_layout() {
  std::string out;
  for (std::string_view n : contact_history_names()) {
    if (!out.empty()) out += ' ';
    out += n;
  }
  return out;
}

void check_history_layout(BinaryReader& r, const std::string& what) {
  const std::string saved = r.get_string("contact history layout");
  if (saved != history_layout())
    throw StateFormatError(what + ": its contact history holds (" + saved + "), this build's law keeps (" +
                           history_layout() + ")");
}

void put_particles(BinaryWriter& w, const ParticleStore& p) {
  for (const auto* v :
       {&p.x,  &p.y,  &p.z,  &p.vx, &p.vy, &p.vz, &p.wx, &p.wy,     &p.wz,   &p.fx,       &p.fy,
        &p.fz, &p.tx, &p.ty, &p.tz, &p.ex, &p.ey, &p.ez, &p.radius, &p.mass, &p.inv_mass, &p.inv_inertia})
    w.put_vector(*v);
  w.put_vector(p.id);
  w.put_vector(p.type);
  w.put_vector(p.color);
  // The held force (a coupled run's drag; empty and off for a dry run).
  w.put<std::uint8_t>(p.held_force_enabled() ? 1 : 0);
  if (p.held_force_enabled())
    for (const auto* v : {&p.held_beta, &p.held_ux, &p.held_uy, &p.held_uz, &p.held_impulse_x,
                          &p.held_impulse_y, &p.held_impulse_z})
      w.put_vector(*v);
}

void get_particles(BinaryReader& r, ParticleStore& p) {
  const auto n = r.get<std::uint64_t>("particle count");
  for (auto* v :
       {&p.x,  &p.y,  &p.z,  &p.vx, &p.vy, &p.vz, &p.wx, &p.wy,     &p.wz,   &p.fx,       &p.fy,
        &p.fz, &p.tx, &p.ty, &p.tz, &p.ex, &p.ey, &p.ez, &p.radius, &p.mass, &p.inv_mass, &p.inv_inertia})
    *v = r.get_vector<double>("particle array", n);
  p.id = r.get_vector<std::uint32_t>("particle ids", n);
  p.type = r.get_vector<std::uint16_t>("particle types", n);
  p.color = r.get_vector<std::int32_t>("particle strips", n);
  if (r.get<std::uint8_t>("held force flag") != 0) {
    p.enable_held_force();
    for (auto* v : {&p.held_beta, &p.held_ux, &p.held_uy, &p.held_uz, &p.held_impulse_x, &p.held_impulse_y,
                    &p.held_impulse_z})
      *v = r.get_vector<double>("held force array", n);
  }
}

}  // namespace

std::string encode_engine_state(const EngineState& s) {
  BinaryWriter w;
  w.put<std::uint64_t>(s.particles.size());
  put_particles(w, s.particles);
  w.put_vector(s.nl_offsets);
  w.put_vector(s.nl_neighbors);
  w.put_vector(s.nl_row_ids);
  w.put_string(history_layout());
  w.put_vector(s.nl_history);
  w.put_vector(s.nl_touching);
  w.put_vector(s.x0);
  w.put_vector(s.y0);
  w.put_vector(s.z0);
  w.put<std::uint64_t>(s.wall_slots);
  w.put_vector(s.wall_history);
  w.put<std::int32_t>(static_cast<std::int32_t>(s.gate.mode));
  w.put(s.gate.face_x);
  w.put(s.gate.thickness);
  w.put(s.gate.lift_speed);
  w.put(s.gate.lift_start);
  w.put(s.time);
  w.put(s.dt);
  w.put<std::uint8_t>(s.force_rebuild ? 1 : 0);
  w.put(s.stats.steps);
  w.put(s.stats.rebuilds);
  w.put(s.stats.reorders);
  w.put(s.stats.max_overlap_ratio);
  w.put(s.builds_since_reorder);

  return seal_state(std::string_view(kMagic, sizeof kMagic), kEngineStateVersion, w.bytes());
}

EngineState decode_engine_state(std::string_view bytes, const std::string& what) {
  const std::string_view payload = unseal_state(bytes, std::string_view(kMagic, sizeof kMagic),
                                                kEngineStateVersion, what, "DEM engine state");
  BinaryReader r(payload, what);
  EngineState s;
  get_particles(r, s.particles);
  const std::uint64_t n = s.particles.size();
  s.nl_offsets = r.get_vector<std::uint32_t>("neighbour-list offsets");
  if (!s.nl_offsets.empty() && s.nl_offsets.size() != n + 1)
    throw StateFormatError(what + ": neighbour-list offsets has " + std::to_string(s.nl_offsets.size()) +
                           " entries for " + std::to_string(n) + " particles (expected n + 1)");
  s.nl_neighbors = r.get_vector<std::uint32_t>("neighbour-list entries");
  s.nl_row_ids = r.get_vector<std::uint32_t>("neighbour-list row ids", n);
  check_history_layout(r, what);
  s.nl_history = r.get_vector<ContactHistory>("neighbour-list contact history", s.nl_neighbors.size());
  s.nl_touching = r.get_vector<std::uint8_t>("neighbour-list touching flags", s.nl_neighbors.size());
  if (!s.nl_offsets.empty()) {
    if (s.nl_offsets.front() != 0 || s.nl_offsets.back() != s.nl_neighbors.size() ||
        !std::is_sorted(s.nl_offsets.begin(), s.nl_offsets.end()))
      throw StateFormatError(what + ": neighbour-list offsets are inconsistent with its entries");
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t k = s.nl_offsets[i]; k < s.nl_offsets[i + 1]; ++k) {
        if (s.nl_neighbors[k] >= n)
          throw StateFormatError(what + ": a neighbour-list entry points past the particle count");
        if (s.nl_neighbors[k] <= i)
          throw StateFormatError(what + ": a neighbour-list entry of row " + std::to_string(i) +
                                 " points to slot " + std::to_string(s.nl_neighbors[k]) +
                                 " (the half list keeps each pair in its lower slot's row)");
      }
  }
  s.x0 = r.get_vector<double>("reference positions x", n);
  s.y0 = r.get_vector<double>("reference positions y", n);
  s.z0 = r.get_vector<double>("reference positions z", n);
  s.wall_slots = r.get<std::uint64_t>("wall slots");
  if (s.wall_slots > 64) throw StateFormatError(what + ": implausible wall slot count");
  s.wall_history = r.get_vector<ContactHistory>("wall contact history", n * s.wall_slots);
  const auto mode = r.get<std::int32_t>("gate mode");
  if (mode < static_cast<std::int32_t>(GateMode::absent) ||
      mode > static_cast<std::int32_t>(GateMode::instant))
    throw StateFormatError(what + ": gate mode " + std::to_string(mode) + " is not 0..3");
  s.gate.mode = static_cast<GateMode>(mode);
  s.gate.face_x = r.get<double>("gate face_x");
  s.gate.thickness = r.get<double>("gate thickness");
  s.gate.lift_speed = r.get<double>("gate lift_speed");
  s.gate.lift_start = r.get<double>("gate lift_start");
  s.time = r.get<double>("time");
  s.dt = r.get<double>("dt");
  s.force_rebuild = r.get<std::uint8_t>("force_rebuild") != 0;
  s.stats.steps = r.get<std::uint64_t>("steps");
  s.stats.rebuilds = r.get<std::uint64_t>("rebuilds");
  s.stats.reorders = r.get<std::uint64_t>("reorders");
  s.stats.max_overlap_ratio = r.get<double>("max_overlap_ratio");
  s.builds_since_reorder = r.get<std::uint64_t>("builds_since_reorder");
  if (r.remaining() != 0)
    throw StateFormatError(what + ": " + std::to_string(r.remaining()) + " unread payload bytes");
  return s;
}

void write_engine_state(std::ostream& out, const EngineState& s) {
  const std::string bytes = encode_engine_state(s);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("cannot write the engine state");
}

EngineState read_engine_state(std::istream& in, const std::string& what) {
  const std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  return decode_engine_state(bytes, what);
}

EngineState Engine::capture_state() const {
  EngineState s;
  s.particles = p_;
  s.nl_offsets = nl_.offsets_;
  s.nl_neighbors = nl_.j_;
  s.nl_row_ids = nl_.id_;
  // The format keeps the combined records: roll = 0 where no rolling history is kept.
  s.nl_history.resize(nl_.shear_.size());
  for (std::size_t k = 0; k < s.nl_history.size(); ++k)
    s.nl_history[k] = combine_history(nl_.history_view(), k);
  s.nl_touching = nl_.touch_;
  s.x0 = x0_;
  s.y0 = y0_;
  s.z0 = z0_;
  s.wall_history.resize(wall_shear_.size());
  for (std::size_t k = 0; k < s.wall_history.size(); ++k)
    s.wall_history[k] = combine_history(wall_history_view(), k);
  s.wall_slots = wall_slots_;
  s.gate = cfg_.gate;
  s.time = time_;
  s.dt = cfg_.dt;
  s.force_rebuild = force_rebuild_;
  s.stats = stats_;
  s.builds_since_reorder = builds_since_reorder_;
  return s;
}

void Engine::restore_state(const EngineState& s) {
  const std::size_t n = s.particles.size();
  std::vector<std::string> errors;
  if (n != p_.size())
    errors.push_back("the state has " + std::to_string(n) + " particles, this engine " +
                     std::to_string(p_.size()));
  if (s.wall_slots != wall_slots_)
    errors.push_back("the state has " + std::to_string(s.wall_slots) + " wall slots per grain, this engine " +
                     std::to_string(wall_slots_) + " (another tank or gate configuration)");
  if (s.dt != cfg_.dt) {
    std::ostringstream m;
    m.precision(17);
    m << "the state's dt " << s.dt << " s differs from this engine's " << cfg_.dt << " s";
    errors.push_back(m.str());
  }
  if (s.nl_offsets.size() != n + 1 || s.nl_row_ids.size() != n || s.x0.size() != n ||
      s.wall_history.size() != n * wall_slots_ || s.nl_history.size() != s.nl_neighbors.size() ||
      s.nl_touching.size() != s.nl_neighbors.size())
    errors.push_back("the state's neighbour list or reference positions do not match its particle count");
  double rmax = 0.0, rmax_here = 0.0;
  for (double r : s.particles.radius) rmax = std::max(rmax, r);
  for (double r : p_.radius) rmax_here = std::max(rmax_here, r);
  if (rmax != rmax_here) errors.push_back("the state's largest radius differs from this engine's");
  if (!errors.empty()) {
    std::string all = "cannot restore the DEM engine state:";
    for (const auto& e : errors) all += "\n  - " + e;
    throw std::invalid_argument(all);
  }
  apply_state(s);
}

void Engine::replace_state(const EngineState& s) {
  const std::size_t n = s.particles.size();
  std::vector<std::string> errors;
  if (s.wall_slots != wall_slots_)
    errors.push_back("the state has " + std::to_string(s.wall_slots) + " wall slots per grain, this engine " +
                     std::to_string(wall_slots_));
  if (s.dt != cfg_.dt) errors.push_back("the state's dt differs from this engine's");
  if (s.nl_offsets.size() != n + 1 || s.nl_row_ids.size() != n || s.x0.size() != n ||
      s.wall_history.size() != n * wall_slots_ || s.nl_history.size() != s.nl_neighbors.size() ||
      s.nl_touching.size() != s.nl_neighbors.size())
    errors.push_back("the state's neighbour list or reference positions do not match its particle count");
  for (std::size_t i = 0; i < n && errors.empty(); ++i)
    if (s.particles.type[i] >= mats_.grains.size())
      errors.push_back("particle " + std::to_string(s.particles.id[i]) + " has an undefined material type");
  if (!errors.empty()) {
    std::string all = "cannot replace the DEM engine state:";
    for (const auto& e : errors) all += "\n  - " + e;
    throw std::invalid_argument(all);
  }
  double rmax = 0.0;
  for (double r : s.particles.radius) rmax = std::max(rmax, r);
  grid_ = CellGrid(cfg_.tank, std::max({2.0 * rmax + cfg_.skin, cfg_.min_cell_size, 1e-12}));
  apply_state(s);
  if (rolling_) enable_rolling_history();
}

void Engine::apply_state(const EngineState& s) {
  p_ = s.particles;
  nl_.offsets_ = s.nl_offsets;
  nl_.j_ = s.nl_neighbors;
  nl_.id_ = s.nl_row_ids;
  // Split the combined records: the tangential springs always, the rolling torques when this engine keeps
  // them (rolling friction on) or the state holds a non-zero one (as the saved engine then kept them).
  nl_.touch_ = s.nl_touching;
  nl_.shear_.resize(s.nl_history.size());
  wall_shear_.resize(s.wall_history.size());
  auto any_roll = [](const std::vector<ContactHistory>& v) {
    return std::any_of(v.begin(), v.end(), [](const ContactHistory& h) {
      return std::any_of(std::begin(h.roll), std::end(h.roll), [](double x) { return x != 0.0; });
    });
  };
  const bool keep_roll =
      nl_.rolling_ || !wall_roll_.empty() || any_roll(s.nl_history) || any_roll(s.wall_history);
  nl_.rolling_ = false;
  std::vector<RollHistory>().swap(nl_.roll_);
  std::vector<RollHistory>().swap(wall_roll_);
  if (keep_roll) enable_rolling_history();  // zero-filled, then the saved torques
  for (std::size_t k = 0; k < s.nl_history.size(); ++k)
    split_history(s.nl_history[k], nl_.history_arrays(), k);
  for (std::size_t k = 0; k < s.wall_history.size(); ++k)
    split_history(s.wall_history[k], wall_history_arrays(), k);
  mark_held_walls();
  ghost_.clear();
  x0_ = s.x0;
  y0_ = s.y0;
  z0_ = s.z0;
  nl_.update_chunking(grid_, x0_);  // the list's rows were built at the reference positions
  set_gate(s.gate);
  time_ = s.time;
  force_rebuild_ = s.force_rebuild;
  stats_ = s.stats;
  builds_since_reorder_ = s.builds_since_reorder;
}

void Engine::save_state(std::ostream& out) const {
  write_engine_state(out, capture_state());
}

void Engine::restore_state(std::istream& in) {
  restore_state(read_engine_state(in));
}

}  // namespace grainflow::dem
