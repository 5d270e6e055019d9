#include "zbar/calibration/prior.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "random.hpp"

namespace zbar::calibration {

namespace {

// One deviation drawn from the zone of joint j (mm). Normal zones draw two Box-Muller
// normals; uniform zones map two uniform draws through the shared ZoneMap.
Vec2 draw_deviation(const ToleranceSpec& t, Joint j, PhiloxStream& rng) {
  if (t.distribution == ToleranceDistribution::Normal) {
    const double s = zone_sigma_mm(t, j);
    const std::array<double, 2> n = rng.normals();
    return Vec2(s * n[0], s * n[1]);
  }
  const double u1 = rng.uniform();
  const double u2 = rng.uniform();
  return ZoneMap::of(t, j, /*truncated=*/false).deviation(u1, u2);
}

}  // namespace

Machine perturb_machine(const Machine& nominal, std::uint64_t seed, double scale) {
  if (!(scale >= 0.0) || !std::isfinite(scale))
    throw std::invalid_argument("perturbation scale " + std::to_string(scale) + " must be zero or positive");
  Machine m = nominal;
  PhiloxStream rng(seed, detail::kCalibrationKey, /*stream=*/1);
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
