#pragma once
// What a machine's tolerance (ToleranceSpec, machine.hpp) means for its bores, in one place
// for the tolerance study, the calibration prior and the reports: the zone's per-axis sigma,
// how two unit numbers become a deviation inside a zone, and how a tolerance model's
// independent inputs map onto the 14 bores (the parameter layout).
//
// Units: mm. Frame: each bore in its body's reference-pose frame (the machine file's frame).

#include <array>
#include <string>

#include <Eigen/Core>

#include "zbar/kinematics/machine.hpp"

namespace zbar {

// Per-axis sigma (mm) of a normal zone of radius r that holds `containment` of the bore
// centres: a bivariate isotropic normal has P(|d| <= r) = 1 - exp(-r^2 / (2 sigma^2)), so
// sigma = r / sqrt(-2 ln(1 - containment)) (0.95 gives r / 2.4477).
double normal_sigma_mm(double radius_mm, double containment);

// Standard deviation per axis (mm) of a bore centre at joint j under `tolerance`:
//  - normal: normal_sigma_mm(radius, containment);
//  - uniform-disk (uniform over the disk of radius r): r / 2;
//  - uniform-square (each axis uniform on [-r, r]): r / sqrt(3).
// The normal case is not truncated (ZoneMap::variance_per_axis has the truncated one).
double zone_sigma_mm(const ToleranceSpec& tolerance, Joint j);

// The planar deviation (mm) that unit numbers u1, u2 in (0, 1) map to, for one zone.
// normal: each axis through the normal inverse CDF (Boost.Math), so that QMC points
// keep their stratification per axis. normal truncated: the exact bivariate normal
// conditioned on the disk, by inverting the truncated radial (Rayleigh) law.
// uniform-disk: equal area per unit square cell (radius r sqrt(u1), angle 2 pi u2).
// uniform-square: [-r, r] per axis.
struct ZoneMap {
  ToleranceDistribution distribution = ToleranceDistribution::Normal;
  bool truncated = false;
  double radius_mm = 0.0;
  double sigma_mm = 0.0;        // normal only
  double containment = 0.95;    // normal only

  // The zone of joint j under `tolerance` (truncation applies to the normal only).
  static ZoneMap of(const ToleranceSpec& tolerance, Joint j, bool truncated);

  Vec2 deviation(double u1, double u2) const;
  // Variance of each coordinate of the deviation, mm^2 (the two axes are uncorrelated).
  double variance_per_axis() const;
};

// The independent planar deviations ("inputs") of a tolerance model and the bores each
// moves: the bore model has one per bore (14 inputs: every drawing tolerances its own
// bores), the joint model one per joint (9 inputs: both bores of a joint move together, as
// in the reference study). Input k owns parameters 2k (x) and 2k + 1 (y), so the tolerance
// study's unit dimensions, its DLM columns and the calibration's geometry block share this
// order.
struct BoreParameterLayout {
  ToleranceModel model = ToleranceModel::Bore;
  int input_count = 0;                         // 14 or 9
  std::array<int, kBoreCount> input_of_bore{};  // which input moves bore b

  static BoreParameterLayout of(ToleranceModel model);

  int parameter_count() const { return 2 * input_count; }
  // The joint whose zone input k is drawn from.
  Joint joint_of_input(int input) const;
  // "boom:F" (bore_name) in the bore model, the joint label "F" in the joint model.
  std::string input_name(int input) const;
  // kBoreParameterCount x parameter_count(): bore coordinates = base + selection * parameters
  // (both bores of a joint take the same columns in the joint model).
  Eigen::MatrixXd selection() const;
};

}  // namespace zbar
