#pragma once
// Grain and wall materials, and the per-material-pair constants of the Hertz-Mindlin law, precomputed once.
// Mixing rules are those of LIGGGHTS (MODEL_PARAMS::createYeff / createGeff / createBetaEff).
#include <cstddef>
#include <string>
#include <vector>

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

// Constants of one pair, derived once from the two materials and their interaction.
struct PairConstants {
  double y_eff = 0.0;     // Y* = 1 / ((1-nu_a^2)/Y_a + (1-nu_b^2)/Y_b)
  double g_eff = 0.0;     // G* = 1 / (2(2-nu_a)(1+nu_a)/Y_a + 2(2-nu_b)(1+nu_b)/Y_b)
  double beta = 0.0;      // beta = ln e / sqrt(ln^2 e + pi^2)   (<= 0)
  double kn_coef = 0.0;   // kn = kn_coef sqrt(R* dn),  kn_coef = 4/3 Y*
  double kt_coef = 0.0;   // kt = kt_coef sqrt(R* dn),  kt_coef = 8 G*
  double gn_coef = 0.0;   // gamma_n = gn_coef sqrt(sqrt(R* dn) m*), gn_coef = -2 sqrt(5/6) beta sqrt(2 Y*)
  double gt_coef = 0.0;   // gamma_t = gt_coef sqrt(sqrt(R* dn) m*), gt_coef = -2 sqrt(5/6) beta sqrt(8 G*)
  double friction = 0.0;  // mu
  double rolling_friction = 0.0;  // mu_r
};

PairConstants make_pair_constants(const Material& a, const Material& b, const Interaction& ab);

// All materials of a run: grain types (particle `type` indexes them) and one wall material.
struct MaterialSet {
  std::vector<Material> grains;
  Material wall;
  std::vector<Interaction> grain_grain;  // grains.size()^2, symmetric, row-major
  std::vector<Interaction> grain_wall;   // grains.size()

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

 private:
  std::size_t n_ = 0;
  std::vector<PairConstants> grain_;
  std::vector<PairConstants> wall_;
};

}  // namespace grainflow::dem
