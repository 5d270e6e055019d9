#include "zbar/tolerance/perturbation.hpp"

#include "normal_quantile.hpp"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace zbar::tolerance {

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
  p.layout_ = BoreParameterLayout::of(spec.model);
  for (int k = 0; k < p.layout_.input_count; ++k) {
    const Joint j = p.layout_.joint_of_input(k);
    const double r = spec.radius_of(j);
    if (!(r > 0.0) || !std::isfinite(r))
      throw bad("tolerance radius of joint " + std::string(name(j)) + " (mm, must be positive):", r);
    p.zones_[k] = ZoneMap::of(spec, j, truncated);
  }
  return p;
}

std::string Perturbation::input_name(int input) const { return layout_.input_name(input); }

double standard_normal_quantile(double p) { return detail::standard_normal_quantile(p); }

void Perturbation::deviations(const double* unit, Vec2* per_input) const {
  for (int k = 0; k < layout_.input_count; ++k) {
    const ZoneMap& z = zones_[k];
    if (z.distribution == ToleranceDistribution::Normal && !z.truncated)
      per_input[k] = Vec2(z.sigma_mm * detail::standard_normal_quantile(unit[2 * k]),
                          z.sigma_mm * detail::standard_normal_quantile(unit[2 * k + 1]));
    else
      per_input[k] = z.deviation(unit[2 * k], unit[2 * k + 1]);
  }
}

void Perturbation::deviations(const double* unit, const double* standard_normal, Vec2* per_input) const {
  for (int k = 0; k < layout_.input_count; ++k) {
    const ZoneMap& z = zones_[k];
    if (z.distribution == ToleranceDistribution::Normal && !z.truncated)
      per_input[k] = Vec2(z.sigma_mm * standard_normal[2 * k], z.sigma_mm * standard_normal[2 * k + 1]);
    else
      per_input[k] = z.deviation(unit[2 * k], unit[2 * k + 1]);
  }
}

void Perturbation::apply(const double* unit, const std::array<Vec2, kBoreCount>& nominal,
                         std::array<Vec2, kBoreCount>& bores_out) const {
  std::array<Vec2, kMaxInputCount> dev;
  deviations(unit, dev.data());
  for (int b = 0; b < kBoreCount; ++b) bores_out[b] = nominal[b] + dev[layout_.input_of_bore[b]];
}

}  // namespace zbar::tolerance
