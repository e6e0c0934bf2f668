#pragma once
// Grain and wall materials, and the per-material-pair constants of the contact law, precomputed once.
// Mixing rules are those of LIGGGHTS (MODEL_PARAMS::createYeff / createGeff / createBetaEff).
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "grainflow/solver/dem/contact/normal_models.hpp"
#include "grainflow/solver/dem/contact/pair_materials.hpp"

namespace grainflow::dem {

// Elastic and mass properties of one solid.
struct Material {
  std::string name = "glass";
  double density = 2500.0;      // kg/m^3, > 0
  double youngs_modulus = 5e7;  // Pa, > 0
  double poisson_ratio = 0.45;  // -, in (-1, 0.5)
};

// Properties of one contact pair (LIGGGHTS peratomtypepair matrices).
struct Interaction {
  double restitution = 0.9;       // e, in (0, 1]
  double friction = 0.4;          // Coulomb mu, >= 0
  double rolling_friction = 0.0;  // mu_r of `rolling_friction epsd2`, >= 0 (0 disables the torque)
};

// Constants of one pair, derived once from the two materials and their interaction: the mixed properties
// and the contact law's constants (contact/contact_law.hpp: one block per part, in the law's order).
struct PairConstants : PairMaterials {
  std::array<double, kMaxLawConstants> law{};
};

PairConstants make_pair_constants(const Material& a, const Material& b, const Interaction& ab,
                                  NormalModel model = NormalModel::hertz,
                                  double characteristic_velocity = 1.0);

// All materials of a run: grain types (particle `type` indexes them) and one wall material.
struct MaterialSet {
  std::vector<Material> grains;
  Material wall;
  std::vector<Interaction> grain_grain;  // grains.size()^2, symmetric, row-major
  std::vector<Interaction> grain_wall;   // grains.size()
  // The normal part of the contact law (contact/normal_models.hpp) and, for the linear spring, the
  // characteristic impact velocity its stiffness is sized for (m/s, > 0).
  NormalModel normal_model = NormalModel::hertz;
  double characteristic_velocity = 1.0;

  static MaterialSet single(const Material& grain, const Interaction& grain_grain, const Material& wall,
                            const Interaction& grain_wall);
  // Throws std::invalid_argument naming the offending value.
  void validate() const;
};

// Precomputed constants for every (type, type) and (type, wall) pair.
class PairTable {
 public:
  PairTable() = default;
  explicit PairTable(const MaterialSet& set);
  const PairConstants& grain(std::size_t a, std::size_t b) const { return grain_[a * n_ + b]; }
  const PairConstants& wall(std::size_t a) const { return wall_[a]; }
  std::size_t types() const { return n_; }
  bool any_rolling_friction() const;
  NormalModel normal_model() const { return model_; }

 private:
  std::size_t n_ = 0;
  NormalModel model_ = NormalModel::hertz;
  std::vector<PairConstants> grain_;
  std::vector<PairConstants> wall_;
};

}  // namespace grainflow::dem
