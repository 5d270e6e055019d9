#include "zbar/tolerance/perturbation.hpp"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include <boost/math/special_functions/erf.hpp>

namespace zbar::tolerance {

namespace {
// Boost.Math promotes double to long double by default; in double the inverse is still
// accurate to a few ulp and several times faster, and it runs once per coordinate drawn.
using DoublePolicy = boost::math::policies::policy<boost::math::policies::promote_double<false>>;
}  // namespace

double normal_sigma_mm(double radius_mm, double containment) {
  return radius_mm / std::sqrt(-2.0 * std::log1p(-containment));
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

Perturbation Perturbation::create(const ToleranceSpec& spec, bool truncated) {
  auto bad = [](const std::string& what, double v) {
    std::ostringstream os;
    os.precision(12);
    os << what << " " << v << " is out of range";
    return std::invalid_argument(os.str());
  };
  if (!(spec.containment > 0.0 && spec.containment < 1.0))
    throw bad("tolerance containment (must lie strictly between 0 and 1):", spec.containment);
  Perturbation p;
  p.model_ = spec.model;
  auto zone_for = [&](Joint j) {
    const double r = spec.radius_of(j);
    if (!(r > 0.0) || !std::isfinite(r))
      throw bad("tolerance radius of joint " + std::string(name(j)) + " (mm, must be positive):", r);
    ZoneMap z;
    z.distribution = spec.distribution;
    z.truncated = truncated && spec.distribution == ToleranceDistribution::Normal;
    z.radius_mm = r;
    z.containment = spec.containment;
    z.sigma_mm = normal_sigma_mm(r, spec.containment);
    return z;
  };
  if (spec.model == ToleranceModel::Bore) {
    p.input_count_ = kBoreCount;
    for (int b = 0; b < kBoreCount; ++b) {
      p.zones_[b] = zone_for(kBoreInfo[b].joint);
      p.input_of_bore_[b] = b;
    }
  } else {
    p.input_count_ = kJointCount;
    for (int j = 0; j < kJointCount; ++j) p.zones_[j] = zone_for(static_cast<Joint>(j));
    for (int b = 0; b < kBoreCount; ++b) p.input_of_bore_[b] = index(kBoreInfo[b].joint);
  }
  return p;
}

std::string Perturbation::input_name(int input) const {
  if (model_ == ToleranceModel::Bore) return bore_name(static_cast<Bore>(input));
  return std::string(kJointNames[input]);
}

void Perturbation::deviations(const double* unit, Vec2* per_input) const {
  for (int k = 0; k < input_count_; ++k) per_input[k] = zones_[k].deviation(unit[2 * k], unit[2 * k + 1]);
}

void Perturbation::apply(const double* unit, const std::array<Vec2, kBoreCount>& nominal,
                         std::array<Vec2, kBoreCount>& bores_out) const {
  std::array<Vec2, kMaxInputCount> dev;
  deviations(unit, dev.data());
  for (int b = 0; b < kBoreCount; ++b) bores_out[b] = nominal[b] + dev[input_of_bore_[b]];
}

}  // namespace zbar::tolerance
