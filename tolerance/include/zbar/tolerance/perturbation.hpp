#pragma once
// How a tolerance zone turns uniform numbers into bore deviations.
//
// Each random input is one planar deviation (2 coordinates): one per bore in the bore
// model (14 inputs: every drawing tolerances its own bores), one per joint in the joint
// model (9 inputs: both bores of a joint move together, as in the reference study).
// Input k owns the unit coordinates 2k and 2k+1.
//
// Units: mm. Frame: each bore's body reference-pose frame (the machine file's frame).

#include <array>
#include <string>

#include <Eigen/Core>

#include "zbar/kinematics/machine.hpp"

namespace zbar::tolerance {

inline constexpr int kMaxInputCount = kBoreCount;
inline constexpr int kMaxDimensionCount = 2 * kMaxInputCount;

// Per-axis sigma (mm) of a normal zone of radius r that holds `containment` of the bore
// centres: a bivariate isotropic normal has P(|d| <= r) = 1 - exp(-r^2 / (2 sigma^2)).
double normal_sigma_mm(double radius_mm, double containment);

// The planar deviation (mm) that unit numbers u1, u2 in (0, 1) map to, for one zone.
// normal: each axis through the normal inverse CDF (Boost.Math), so that QMC points
// keep their stratification per axis. normal truncated: the exact bivariate normal
// conditioned on the disk, by inverting the truncated radial (Rayleigh) law.
// uniform-disk: equal area per unit square cell. uniform-square: [-r, r] per axis.
struct ZoneMap {
  ToleranceDistribution distribution = ToleranceDistribution::Normal;
  bool truncated = false;
  double radius_mm = 0.0;
  double sigma_mm = 0.0;        // normal only
  double containment = 0.95;    // normal only

  Vec2 deviation(double u1, double u2) const;
  // Variance of each coordinate of the deviation, mm^2 (the two axes are uncorrelated).
  double variance_per_axis() const;
};

class Perturbation {
 public:
  // Throws std::invalid_argument naming the value when the spec is unusable (containment
  // outside (0,1), non-positive radius).
  static Perturbation create(const ToleranceSpec& spec, bool truncated);

  ToleranceModel model() const { return model_; }
  int input_count() const { return input_count_; }
  int dimension_count() const { return 2 * input_count_; }
  // "boom:F" in the bore model (zbar::bore_name), the joint label in the joint model.
  std::string input_name(int input) const;
  const ZoneMap& zone(int input) const { return zones_[input]; }
  // Which input moves bore b.
  int input_of_bore(int bore) const { return input_of_bore_[bore]; }

  // bores_out[b] = nominal[b] + deviation of b's input, from dimension_count() unit numbers.
  void apply(const double* unit, const std::array<Vec2, kBoreCount>& nominal,
             std::array<Vec2, kBoreCount>& bores_out) const;
  // The deviations themselves, one per input (mm).
  void deviations(const double* unit, Vec2* per_input) const;

 private:
  ToleranceModel model_ = ToleranceModel::Bore;
  int input_count_ = 0;
  std::array<ZoneMap, kMaxInputCount> zones_{};
  std::array<int, kBoreCount> input_of_bore_{};
};

}  // namespace zbar::tolerance
