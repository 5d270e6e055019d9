#pragma once
// Sensor rows of a held linkage built from the kinematics' statics, so the estimator can be
// tested exactly where statics is exact, without the virtual loader.

#include <cmath>

#include "zbar/estimator/pipeline.hpp"
#include "zbar/kinematics/pose.hpp"
#include "zbar/kinematics/statics.hpp"

namespace zbar::test {

// The row a held machine at (boom_mm, bucket_mm) with payload_kg reads under specific force
// f, rod sides at rod_kPa. Stroke readings through the machine's [sensors] offsets.
inline estimator::SensorRow held_row(const Model& model, double boom_mm, double bucket_mm, double payload_kg,
                                     const Vec2& f = Vec2(0.0, kStandardGravity), double rod_kPa = 350.0) {
  PoseData<double> d;
  if (solve_pose(model.geometry(), boom_mm, bucket_mm, d) != PoseStatus::Ok) throw std::logic_error("pose");
  solve_rates(model.geometry(), boom_mm, bucket_mm, d);
  const auto c = boom_load_coefficients(model.machine(), d);
  const double force = f.dot(c.linkage_kg + payload_kg * c.payload_rate);
  const CylinderSpec& b = model.boom_cylinder();
  const CylinderSpec& k = model.bucket_cylinder();
  const Machine& m = model.machine();
  estimator::SensorRow r;
  r.boom_rod_kPa = rod_kPa;
  r.boom_head_kPa = 1000.0 * (force / b.count + rod_kPa / 1000.0 * b.rod_side_area_mm2()) / b.head_area_mm2();
  r.boom_pos_pct = 100.0 * (boom_mm - b.retracted_mm - m.sensors.boom_stroke_offset_mm) / b.stroke_mm;
  r.bucket_rod_kPa = 400.0;
  r.bucket_head_kPa = 9000.0;
  r.bucket_pos_pct = 100.0 * (bucket_mm - k.retracted_mm - m.sensors.bucket_stroke_offset_mm) / k.stroke_mm;
  r.accel_x_mps2 = f.x();
  r.accel_y_mps2 = f.y();
  return r;
}

}  // namespace zbar::test
