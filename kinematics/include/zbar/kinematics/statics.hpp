#pragma once
// Exact statics of the posed Z-bar by virtual work: with every rate d(y)/d(L) known,
// the force a cylinder must push is F = g * sum(m_i * dy_i/dL), the other cylinder held
// at its length. Positive = the cylinder pushes (extends against gravity).
//
// Units: kg, mm, N, MPa (MPa * mm^2 = N). g = 9.80665 m/s^2.

#include "zbar/kinematics/model.hpp"
#include "zbar/kinematics/pose.hpp"

namespace zbar {

inline constexpr double kStandardGravity = 9.80665;

template <class T>
struct CylinderForces {
  T boom_N;    // all boom cylinders together
  T bucket_N;
};

// Forces holding the posed linkage (solve_pose and solve_rates done) with payload_kg in the bucket.
template <class T, class P>
CylinderForces<T> cylinder_forces(const Machine& m, const PoseData<T>& d, const P& payload_kg) {
  CylinderForces<T> f{T(0.0), T(0.0)};
  T* out[2] = {&f.boom_N, &f.bucket_N};
  for (int k = 0; k < 2; ++k) {
    T sum = d.payload_cg_rate[k].y() * payload_kg;
    for (Body b : {Body::Boom, Body::BellCrank, Body::BucketLink, Body::Bucket})
      sum += d.cg_rate[k][index(b)].y() * m.bodies[index(b)].mass_kg;
    *out[k] = sum * kStandardGravity;
  }
  return f;
}

enum class StaticsStatus : std::uint8_t {
  Ok = 0,
  PayloadCannotBeLifted,  // raising the boom does not raise the payload here (dy/dL <= 0)
};
const char* describe(StaticsStatus s);

// The payload (kg) at which the boom cylinders need count x head area x relief pressure,
// rod side at zero, the bucket cylinder holding its length. Negative when even the empty
// linkage needs more than that.
template <class T>
StaticsStatus lift_capacity_kg(const Model& model, const PoseData<T>& d, T& capacity_kg) {
  const T per_kg = d.payload_cg_rate[0].y() * kStandardGravity;  // N of boom force per kg of payload
  if (!(per_kg > T(1e-9))) return StaticsStatus::PayloadCannotBeLifted;
  const CylinderForces<T> empty = cylinder_forces(model.machine(), d, 0.0);
  capacity_kg = (T(model.boom_max_force_N()) - empty.boom_N) / per_kg;
  return StaticsStatus::Ok;
}

// The net push of the boom cylinders from their head- and rod-side pressures (MPa).
inline double boom_cylinder_force_N(const CylinderSpec& c, double head_MPa, double rod_MPa) {
  return c.count * (head_MPa * c.head_area_mm2() - rod_MPa * c.rod_side_area_mm2());
}

// The payload (kg) that the measured boom pressures hold at this pose: the exact inverse of
// cylinder_forces for the boom cylinders, the bucket cylinder holding its length.
template <class T>
StaticsStatus payload_from_boom_pressures(const Model& model, const PoseData<T>& d, double head_MPa, double rod_MPa,
                                          T& payload_kg) {
  const T per_kg = d.payload_cg_rate[0].y() * kStandardGravity;
  if (!(per_kg > T(1e-9))) return StaticsStatus::PayloadCannotBeLifted;
  const CylinderForces<T> empty = cylinder_forces(model.machine(), d, 0.0);
  payload_kg = (T(boom_cylinder_force_N(model.boom_cylinder(), head_MPa, rod_MPa)) - empty.boom_N) / per_kg;
  return StaticsStatus::Ok;
}

// The boom cylinders' load in a frame that carries a uniform specific force f (m/s^2, the
// accelerometer's reading in machine axes: parked on level ground f = (0, +g)), the linkage
// held (no relative motion) and the bucket cylinder holding its length. By virtual work
//   F_boom = f . (linkage_kg + payload_kg * payload_rate)      [N]
// so the exact quasi-static inverse is
//   payload_kg = (F_boom - f . linkage_kg) / (f . payload_rate).
// linkage_kg = sum over boom, bell crank, bucket link and bucket of m_i * d(cg_i)/dL_boom
// (kg, each component kg * mm/mm); payload_rate = d(payload cg)/dL_boom (mm/mm).
// With f = (0, g) this is exactly cylinder_forces / payload_from_boom_pressures.
template <class T>
struct BoomLoadCoefficients {
  Vec2T<T> linkage_kg;
  Vec2T<T> payload_rate;
};

// From a posed linkage whose rates are solved (solve_rates).
template <class T>
BoomLoadCoefficients<T> boom_load_coefficients(const Machine& m, const PoseData<T>& d) {
  BoomLoadCoefficients<T> c{Vec2T<T>(T(0.0), T(0.0)), d.payload_cg_rate[0]};
  for (Body b : {Body::Boom, Body::BellCrank, Body::BucketLink, Body::Bucket})
    c.linkage_kg += d.cg_rate[0][index(b)] * m.bodies[index(b)].mass_kg;
  return c;
}

}  // namespace zbar
