#pragma once
// First-order pieces shared by the tolerance study's DLM, the calibration's covariances and
// the reports: the link lengths and their Jacobian with respect to the bore coordinates, and
// the error ellipse of a 2x2 covariance.
//
// Units: mm (ellipse semi-axes in the covariance's unit), angles deg counter-clockwise from +x.

#include <array>

#include <Eigen/Core>

#include "zbar/kinematics/machine.hpp"

namespace zbar {

// The 14 intra-body bore distances, bore_pairs() order.
std::array<double, kBorePairCount> link_lengths(const std::array<Vec2, kBoreCount>& bores);

// d(link length k)/d(bore coordinates) at `bores`: row k, columns 2b (x) and 2b + 1 (y) of
// bore b (topology.hpp's parameter order); +u at the pair's first bore and -u at its second,
// u the unit vector from the second to the first.
using LinkLengthJacobian = Eigen::Matrix<double, kBorePairCount, kBoreParameterCount>;
LinkLengthJacobian link_length_jacobian(const std::array<Vec2, kBoreCount>& bores);

// Semi-axes a >= b and the major axis's angle from x (deg, in (-90, 90]) of the ellipse
// holding `probability` of a bivariate normal: x^T cov^-1 x = -2 ln(1 - probability)
// (chi-square with 2 degrees of freedom). Closed form of the 2x2 eigenproblem; the angle is 0
// for a circle. The caller checks its inputs (reports::ellipse_from_covariance does).
struct Ellipse {
  double a = 0.0;
  double b = 0.0;
  double angle_deg = 0.0;
};
Ellipse error_ellipse(const Eigen::Matrix2d& cov, double probability);

}  // namespace zbar
