#pragma once
// Logs made from the exact statics, for the fixed-point tests until the virtual loader's
// logs are used: the linkage moves through its stroke under a specific force that varies
// (braking, bouncing), and the boom pressures are exactly those that hold the payload there
// (F_boom = f . (linkage_kg + payload * payload_rate)). Engineering values, as a log has them.

#include <cmath>
#include <sstream>
#include <string>

#include "zbar/kinematics/statics.hpp"

namespace zbar::test {

struct SyntheticLogOptions {
  double payload_kg = 3000.0;
  double duration_s = 12.0;
  double dt = 0.015;
  double phase = 0.0;         // shifts the motion so that logs differ
  double accel_scale = 1.0;   // 0: parked on level ground
};

inline std::string synthetic_log(const Model& model, const SyntheticLogOptions& o) {
  const Machine& m = model.machine();
  const CylinderSpec& bc = m.boom_cylinder;
  const CylinderSpec& kc = m.bucket_cylinder;
  std::ostringstream s;
  s.precision(10);
  s << "time_s,boom_rod_kPa,boom_head_kPa,boom_pos_pct,bucket_rod_kPa,bucket_head_kPa,bucket_pos_pct,accel_x_mps2,"
       "accel_y_mps2,true_payload_kg\n";
  const int rows = int(std::lround(o.duration_s / o.dt));
  constexpr double kTwoPi = 6.283185307179586;
  for (int i = 0; i < rows; ++i) {
    const double t = i * o.dt;
    // Lengths inside the stroke (2 % margin), smooth.
    const double ub = 0.5 + 0.46 * std::sin(kTwoPi * t / 9.0 + o.phase);
    const double uk = 0.5 + 0.44 * std::sin(kTwoPi * t / 5.5 + 1.0 + 2.0 * o.phase);
    const double lb = bc.retracted_mm + bc.stroke_mm * ub;
    const double lk = kc.retracted_mm + kc.stroke_mm * uk;
    PoseData<double> d;
    if (solve_pose(model.geometry(), lb, lk, d) != PoseStatus::Ok) continue;
    solve_rates(model.geometry(), lb, lk, d);
    const auto c = boom_load_coefficients(m, d);
    const Vec2 f(o.accel_scale * 1.8 * std::sin(kTwoPi * 0.6 * t + o.phase),
                 kStandardGravity + o.accel_scale * 1.2 * std::sin(kTwoPi * 1.1 * t + 0.5));
    const double force = f.dot(c.linkage_kg + o.payload_kg * c.payload_rate);
    const double rod_MPa = 0.4 + 0.25 * std::sin(kTwoPi * 0.3 * t);
    const double head_MPa = (force / bc.count + rod_MPa * bc.rod_side_area_mm2()) / bc.head_area_mm2();
    const auto g = cylinder_forces(m, d, o.payload_kg);
    const double bucket_head_MPa = std::max(0.2, g.bucket_N / kc.count / kc.head_area_mm2());
    s << t << "," << rod_MPa * 1000.0 << "," << head_MPa * 1000.0 << ","
      << 100.0 * (lb - bc.retracted_mm - m.sensors.boom_stroke_offset_mm) / bc.stroke_mm << "," << 300.0 << ","
      << bucket_head_MPa * 1000.0 << "," << 100.0 * (lk - kc.retracted_mm - m.sensors.bucket_stroke_offset_mm) / kc.stroke_mm
      << "," << f.x() << "," << f.y() << "," << o.payload_kg << "\n";
  }
  return s.str();
}

}  // namespace zbar::test
