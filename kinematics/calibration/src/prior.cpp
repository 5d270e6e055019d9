#include "zbar/calibration/prior.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "random.hpp"

namespace zbar::calibration {

double bore_sigma_mm(const ToleranceSpec& t, Joint j) {
  const double r = t.radius_of(j);
  switch (t.distribution) {
    case ToleranceDistribution::Normal: return r / std::sqrt(-2.0 * std::log(1.0 - t.containment));
    case ToleranceDistribution::UniformDisk: return r / 2.0;
    case ToleranceDistribution::UniformSquare: return r / std::sqrt(3.0);
  }
  return r;
}

namespace {

// One deviation drawn from the zone of joint j (mm).
Vec2 draw_deviation(const ToleranceSpec& t, Joint j, detail::CounterRandom& rng) {
  const double r = t.radius_of(j);
  switch (t.distribution) {
    case ToleranceDistribution::Normal: {
      const double s = bore_sigma_mm(t, j);
      const r123::double2 n = rng.normals();
      return Vec2(s * n.x, s * n.y);
    }
    case ToleranceDistribution::UniformDisk: {
      // Area-uniform: the radius goes as the square root of a uniform draw.
      const double rho = r * std::sqrt(rng.uniform());
      const double phi = 2.0 * std::numbers::pi * rng.uniform();
      return Vec2(rho * std::cos(phi), rho * std::sin(phi));
    }
    case ToleranceDistribution::UniformSquare: {
      const double u = rng.uniform(), v = rng.uniform();
      return Vec2(r * (2.0 * u - 1.0), r * (2.0 * v - 1.0));
    }
  }
  return Vec2::Zero();
}

}  // namespace

Machine perturb_machine(const Machine& nominal, std::uint64_t seed, double scale) {
  if (!(scale >= 0.0) || !std::isfinite(scale))
    throw std::invalid_argument("perturbation scale " + std::to_string(scale) + " must be zero or positive");
  Machine m = nominal;
  detail::CounterRandom rng(seed, /*stream=*/1);
  std::array<Vec2, kJointCount> joint_deviation{};
  for (int j = 0; j < kJointCount; ++j) joint_deviation[j] = draw_deviation(nominal.tolerance, static_cast<Joint>(j), rng);
  for (int b = 0; b < kBoreCount; ++b) {
    const Joint j = kBoreInfo[b].joint;
    const Vec2 dev = nominal.tolerance.model == ToleranceModel::Joint ? joint_deviation[index(j)]
                                                                      : draw_deviation(nominal.tolerance, j, rng);
    m.bores[b] = nominal.bores[b] + scale * dev;
    m.bore_is_as_built[b] = true;
  }
  return m;
}

}  // namespace zbar::calibration
