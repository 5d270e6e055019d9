#include "zbar/kinematics/tolerance_zone.hpp"

#include <cmath>
#include <numbers>

#include <boost/math/special_functions/erf.hpp>

namespace zbar {

namespace {
// Boost.Math promotes double to long double by default; in double the inverse is still
// accurate to a few ulp and several times faster, and it runs once per coordinate drawn.
using DoublePolicy = boost::math::policies::policy<boost::math::policies::promote_double<false>>;
}  // namespace

double normal_sigma_mm(double radius_mm, double containment) {
  return radius_mm / std::sqrt(-2.0 * std::log1p(-containment));
}

double zone_sigma_mm(const ToleranceSpec& t, Joint j) {
  const double r = t.radius_of(j);
  switch (t.distribution) {
    case ToleranceDistribution::Normal: return normal_sigma_mm(r, t.containment);
    case ToleranceDistribution::UniformDisk: return r / 2.0;
    case ToleranceDistribution::UniformSquare: return r / std::sqrt(3.0);
  }
  return r;
}

ZoneMap ZoneMap::of(const ToleranceSpec& t, Joint j, bool truncated) {
  ZoneMap z;
  z.distribution = t.distribution;
  z.truncated = truncated && t.distribution == ToleranceDistribution::Normal;
  z.radius_mm = t.radius_of(j);
  z.containment = t.containment;
  z.sigma_mm = normal_sigma_mm(z.radius_mm, t.containment);
  return z;
}

Vec2 ZoneMap::deviation(double u1, double u2) const {
  switch (distribution) {
    case ToleranceDistribution::Normal: {
      if (!truncated) {
        // Phi^-1(u) = -sqrt(2) erfc^-1(2u)
        const double s = -std::numbers::sqrt2 * sigma_mm;
        return Vec2(s * boost::math::erfc_inv(2.0 * u1, DoublePolicy()), s * boost::math::erfc_inv(2.0 * u2, DoublePolicy()));
      }
      // |d|^2 / (2 sigma^2) is exponential; conditioned on |d| <= r it is a truncated
      // exponential, inverted in closed form. The zone holds `containment` of the mass.
      const double rho = sigma_mm * std::sqrt(-2.0 * std::log1p(-u1 * containment));
      const double theta = 2.0 * std::numbers::pi * u2;
      return Vec2(rho * std::cos(theta), rho * std::sin(theta));
    }
    case ToleranceDistribution::UniformDisk: {
      const double rho = radius_mm * std::sqrt(u1);
      const double theta = 2.0 * std::numbers::pi * u2;
      return Vec2(rho * std::cos(theta), rho * std::sin(theta));
    }
    case ToleranceDistribution::UniformSquare:
      return Vec2(radius_mm * (2.0 * u1 - 1.0), radius_mm * (2.0 * u2 - 1.0));
  }
  return Vec2::Zero();
}

double ZoneMap::variance_per_axis() const {
  switch (distribution) {
    case ToleranceDistribution::Normal: {
      const double s2 = sigma_mm * sigma_mm;
      if (!truncated) return s2;
      // E|d|^2 = 2 s^2 (1 - t e^-t / (1 - e^-t)) with t = r^2 / (2 s^2) = -ln(1 - c).
      const double t = -std::log1p(-containment);
      return s2 * (1.0 - t * (1.0 - containment) / containment);
    }
    case ToleranceDistribution::UniformDisk: return radius_mm * radius_mm / 4.0;
    case ToleranceDistribution::UniformSquare: return radius_mm * radius_mm / 3.0;
  }
  return 0.0;
}

BoreParameterLayout BoreParameterLayout::of(ToleranceModel model) {
  BoreParameterLayout l;
  l.model = model;
  l.input_count = model == ToleranceModel::Bore ? kBoreCount : kJointCount;
  for (int b = 0; b < kBoreCount; ++b) l.input_of_bore[b] = model == ToleranceModel::Bore ? b : index(kBoreInfo[b].joint);
  return l;
}

Joint BoreParameterLayout::joint_of_input(int input) const {
  return model == ToleranceModel::Bore ? kBoreInfo[input].joint : static_cast<Joint>(input);
}

std::string BoreParameterLayout::input_name(int input) const {
  if (model == ToleranceModel::Bore) return bore_name(static_cast<Bore>(input));
  return std::string(kJointNames[input]);
}

Eigen::MatrixXd BoreParameterLayout::selection() const {
  Eigen::MatrixXd s = Eigen::MatrixXd::Zero(kBoreParameterCount, parameter_count());
  for (int b = 0; b < kBoreCount; ++b)
    for (int a = 0; a < 2; ++a) s(2 * b + a, 2 * input_of_bore[b] + a) = 1.0;
  return s;
}

}  // namespace zbar
