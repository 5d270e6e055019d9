#include "zbar/calibration/simulate.hpp"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "random.hpp"
#include "zbar/kinematics/number_text.hpp"
#include "zbar/kinematics/pose.hpp"

namespace zbar::calibration {

namespace {
std::string value(double v) { return message_text(v); }
}  // namespace

bool SimulationOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (poses < 1) return fail("poses: value " + std::to_string(poses) + " must be at least 1");
  if (!points && !angles) return fail("kinds: at least one of point and angle is needed");
  if (points && point_targets.empty()) return fail("point_targets: empty list for kind point");
  if (angles && angle_targets.empty()) return fail("angle_targets: empty list for kind angle");
  for (Body b : angle_targets)
    if (b == Body::Frame) return fail("angle_targets: the frame does not turn");
  if (!(noise_mm > 0.0) || !std::isfinite(noise_mm))
    return fail("noise_mm: value " + value(noise_mm) + " must be positive");
  if (!(noise_deg > 0.0) || !std::isfinite(noise_deg))
    return fail("noise_deg: value " + value(noise_deg) + " must be positive");
  if (!std::isfinite(boom_offset_mm)) return fail("boom_offset_mm: must be finite");
  if (!std::isfinite(bucket_offset_mm)) return fail("bucket_offset_mm: must be finite");
  if (!(min_transmission_deg >= 0.0 && min_transmission_deg < 90.0))
    return fail("min_transmission_deg: value " + value(min_transmission_deg) +
                                " must lie in [0, 90)");
  return true;
}

void SimulationOptions::validate() const {
  if (std::string why; !IsValid(&why)) throw std::invalid_argument(why);
}

MeasurementSet simulate_measurements(const Model& truth, const Model& prior, const SimulationOptions& o) {
  o.validate();
  PhiloxStream rng(o.seed, detail::kCalibrationKey, /*stream=*/2);
  const double min_sin = std::sin(o.min_transmission_deg * std::numbers::pi / 180.0);
  auto well_posed = [&](const Model& model, double lb, double lk, PoseData<double>& d) {
    if (solve_pose(model.geometry(), lb, lk, d) != PoseStatus::Ok) return false;
    for (double s : d.transmission_sin)
      if (s < min_sin) return false;
    return true;
  };
  const CylinderSpec& bc = prior.boom_cylinder();
  const CylinderSpec& kc = prior.bucket_cylinder();
  MeasurementSet m;
  m.source = "<simulated>";
  PoseData<double> d, d_prior;
  const bool planned = !o.readings.empty();
  const int wanted = planned ? static_cast<int>(o.readings.size()) : o.poses;
  const int max_attempts = 1000 * wanted;
  for (int attempt = 0; static_cast<int>(m.poses.size()) < wanted; ++attempt) {
    if (planned && attempt >= wanted)
      throw std::invalid_argument("readings: a given pose does not assemble or transmit well on the true machine");
    if (attempt >= max_attempts)
      throw std::invalid_argument("min_transmission_deg: fewer than " + std::to_string(o.poses) +
                                  " poses of the stroke range transmit better than " +
                                  value(o.min_transmission_deg) + " deg");
    double readings[2];
    if (planned) {
      readings[0] = o.readings[static_cast<std::size_t>(attempt)].first;
      readings[1] = o.readings[static_cast<std::size_t>(attempt)].second;
    } else {
      readings[0] = bc.retracted_mm + bc.stroke_mm * rng.uniform();
      readings[1] = kc.retracted_mm + kc.stroke_mm * rng.uniform();
    }
    const double lb = readings[0] + o.boom_offset_mm, lk = readings[1] + o.bucket_offset_mm;
    if (!well_posed(truth, lb, lk, d) || !well_posed(prior, readings[0], readings[1], d_prior)) continue;
    const std::size_t pose = m.poses.size();
    std::string id = "p";
    id += std::to_string(pose + 1);
    m.poses.push_back(MeasuredPose{std::move(id), readings[0], readings[1], 0});
    if (o.points)
      for (Joint j : o.point_targets) {
        const std::array<double, 2> n = rng.normals();
        Observation ob;
        ob.pose = pose;
        ob.kind = ObservationKind::Point;
        ob.joint = j;
        ob.point_mm = d.joints[index(j)] + o.noise_mm * Vec2(n[0], n[1]);
        ob.sigma = o.noise_mm;
        m.observations.push_back(ob);
      }
    if (o.angles)
      for (Body b : o.angle_targets) {
        const std::array<double, 2> n = rng.normals();
        Observation ob;
        ob.pose = pose;
        ob.kind = ObservationKind::Angle;
        ob.body = b;
        ob.angle_deg = body_angle(truth.geometry(), d, b) * 180.0 / std::numbers::pi + o.noise_deg * n[0];
        ob.sigma = o.noise_deg;
        m.observations.push_back(ob);
      }
  }
  // Lines as the CSV file will number them (header on line 1), so messages match the file.
  for (std::size_t k = 0; k < m.observations.size(); ++k) m.observations[k].line = static_cast<int>(k) + 2;
  for (MeasuredPose& p : m.poses) p.line = 0;
  for (const Observation& ob : m.observations)
    if (m.poses[ob.pose].line == 0) m.poses[ob.pose].line = ob.line;
  return m;
}

}  // namespace zbar::calibration
