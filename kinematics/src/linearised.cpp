#include "zbar/kinematics/linearised.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace zbar {

std::array<double, kBorePairCount> link_lengths(const std::array<Vec2, kBoreCount>& bores) {
  std::array<double, kBorePairCount> out{};
  const auto& pairs = bore_pairs();
  for (int k = 0; k < kBorePairCount; ++k)
    out[k] = (bores[index(pairs[k].second)] - bores[index(pairs[k].first)]).norm();
  return out;
}

LinkLengthJacobian link_length_jacobian(const std::array<Vec2, kBoreCount>& bores) {
  LinkLengthJacobian J = LinkLengthJacobian::Zero();
  int row = 0;
  for (const BorePair& p : bore_pairs()) {
    const Vec2 d = bores[index(p.first)] - bores[index(p.second)];
    const Vec2 u = d / d.norm();
    J.block<1, 2>(row, 2 * index(p.first)) = u.transpose();
    J.block<1, 2>(row, 2 * index(p.second)) = -u.transpose();
    ++row;
  }
  return J;
}

Ellipse error_ellipse(const Eigen::Matrix2d& cov, double probability) {
  // Mahalanobis radius^2 of a bivariate normal: chi-square with 2 dof, -2 ln(1 - p).
  const double k2 = -2.0 * std::log1p(-probability);
  const double sxx = cov(0, 0), syy = cov(1, 1), sxy = 0.5 * (cov(0, 1) + cov(1, 0));
  const double mean = 0.5 * (sxx + syy);
  const double half_diff = 0.5 * (sxx - syy);
  const double root = std::hypot(half_diff, sxy);
  const double l1 = std::max(0.0, mean + root), l2 = std::max(0.0, mean - root);
  Ellipse e;
  e.a = std::sqrt(k2 * l1);
  e.b = std::sqrt(k2 * l2);
  double angle = 0.5 * std::atan2(2.0 * sxy, sxx - syy) * 180.0 / std::numbers::pi;  // (-90, 90]
  if (angle <= -90.0) angle += 180.0;
  e.angle_deg = root > 0.0 ? angle : 0.0;
  return e;
}

}  // namespace zbar
