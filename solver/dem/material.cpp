#include "grainflow/solver/dem/material.hpp"

#include <cmath>
#include <numbers>

#include <sstream>
#include <stdexcept>
#include "grainflow/solver/dem/contact/contact_law.hpp"

namespace grainflow::dem {

PairConstants make_pair_constants(const Material& a, const Material& b, const Interaction& ab,
                                  NormalModel model, double characteristic_velocity) {
  PairConstants c;
  // Y* = 1 / ((1-nu_a^2)/Y_a + (1-nu_b^2)/Y_b)   (LIGGGHTS MODEL_PARAMS::createYeff)
  c.y_eff = 1.0 / ((1.0 - a.poisson_ratio * a.poisson_ratio) / a.youngs_modulus +
                   (1.0 - b.poisson_ratio * b.poisson_ratio) / b.youngs_modulus);
  // G* = 1 / (2(2-nu_a)(1+nu_a)/Y_a + 2(2-nu_b)(1+nu_b)/Y_b)   (LIGGGHTS MODEL_PARAMS::createGeff)
  c.g_eff = 1.0 / (2.0 * (2.0 - a.poisson_ratio) * (1.0 + a.poisson_ratio) / a.youngs_modulus +
                   2.0 * (2.0 - b.poisson_ratio) * (1.0 + b.poisson_ratio) / b.youngs_modulus);
  c.beta = restitution_beta(ab.restitution);
  c.friction = ab.friction;
  c.rolling_friction = ab.rolling_friction;
  c.characteristic_velocity = characteristic_velocity;
  with_normal_model(model,
                    [&](auto normal) { ContactLaw<decltype(normal)>::make_constants(c, c.law.data()); });
  return c;
}

MaterialSet MaterialSet::single(const Material& grain, const Interaction& grain_grain, const Material& wall,
                                const Interaction& grain_wall) {
  MaterialSet s;
  s.grains = {grain};
  s.wall = wall;
  s.grain_grain = {grain_grain};
  s.grain_wall = {grain_wall};
  return s;
}

namespace {
void check_material(const Material& m, const std::string& what) {
  std::ostringstream err;
  if (!(m.density > 0.0)) err << what << ": density must be > 0 kg/m^3 (got " << m.density << "); ";
  if (!(m.youngs_modulus > 0.0))
    err << what << ": Young's modulus must be > 0 Pa (got " << m.youngs_modulus << "); ";
  if (!(m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5))
    err << what << ": Poisson ratio must be in (-1, 0.5) (got " << m.poisson_ratio << "); ";
  if (!err.str().empty()) throw std::invalid_argument(err.str());
}
void check_interaction(const Interaction& in, const std::string& what) {
  std::ostringstream err;
  if (!(in.restitution > 0.0 && in.restitution <= 1.0))
    err << what << ": restitution must be in (0, 1] (got " << in.restitution << "); ";
  if (!(in.friction >= 0.0)) err << what << ": friction must be >= 0 (got " << in.friction << "); ";
  if (!(in.rolling_friction >= 0.0))
    err << what << ": rolling friction must be >= 0 (got " << in.rolling_friction << "); ";
  if (!err.str().empty()) throw std::invalid_argument(err.str());
}
}  // namespace

void MaterialSet::validate() const {
  const std::size_t n = grains.size();
  if (n == 0) throw std::invalid_argument("MaterialSet: no grain material");
  if (grain_grain.size() != n * n)
    throw std::invalid_argument("MaterialSet: grain_grain must hold types^2 interactions");
  if (grain_wall.size() != n) throw std::invalid_argument("MaterialSet: grain_wall must hold one per type");
  if (!parse_normal_model(normal_model_name(normal_model)))
    throw std::invalid_argument("MaterialSet: unknown normal contact model");
  if (!(characteristic_velocity > 0.0 && characteristic_velocity <= 1e3))
    throw std::invalid_argument("MaterialSet: characteristic velocity must be in (0, 1000] m/s (got " +
                                std::to_string(characteristic_velocity) + ")");
  for (std::size_t a = 0; a < n; ++a) check_material(grains[a], "grain type " + std::to_string(a));
  check_material(wall, "wall");
  for (std::size_t a = 0; a < n; ++a) {
    check_interaction(grain_wall[a], "grain-wall " + std::to_string(a));
    for (std::size_t b = 0; b < n; ++b) {
      check_interaction(grain_grain[a * n + b], "grain-grain " + std::to_string(a) + "," + std::to_string(b));
      const Interaction& x = grain_grain[a * n + b];
      const Interaction& y = grain_grain[b * n + a];
      if (x.restitution != y.restitution || x.friction != y.friction ||
          x.rolling_friction != y.rolling_friction)
        throw std::invalid_argument("MaterialSet: grain_grain must be symmetric");
    }
  }
}

PairTable::PairTable(const MaterialSet& set) : n_(set.grains.size()), model_(set.normal_model) {
  set.validate();
  grain_.resize(n_ * n_);
  wall_.resize(n_);
  const double vc = set.characteristic_velocity;
  for (std::size_t a = 0; a < n_; ++a) {
    wall_[a] = make_pair_constants(set.grains[a], set.wall, set.grain_wall[a], model_, vc);
    for (std::size_t b = 0; b < n_; ++b)
      grain_[a * n_ + b] =
          make_pair_constants(set.grains[a], set.grains[b], set.grain_grain[a * n_ + b], model_, vc);
  }
}

bool PairTable::any_rolling_friction() const {
  for (const auto& c : grain_)
    if (c.rolling_friction > 0.0) return true;
  for (const auto& c : wall_)
    if (c.rolling_friction > 0.0) return true;
  return false;
}

}  // namespace grainflow::dem
