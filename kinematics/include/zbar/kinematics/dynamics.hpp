#pragma once
// The boom cylinders' dynamic load as a function of the cylinder motion: with q = (boom,
// bucket pin-to-pin lengths, mm) and every body's CG moving as v_i = J_ij(q) q'_j,
//   sum_i m_i a_i . J_i0 + I_i alpha_i w_i0 = M_j(q) q''_j + C_jk(q) q'_j q'_k
// (J_i0 = d cg_i / d q_boom, w_i0 = d theta_i / d q_boom), by virtual work the force the
// boom cylinders need beyond the quasi-static one (statics.hpp, boom_load_coefficients).
// The same for the payload per kg. The second derivatives dJ_ij / dq_k come from forward
// automatic differentiation (ceres::Jet) through solve_pose / solve_rates, not from
// hand-derived formulas.
//
// Units: q' mm/s, q'' mm/s^2; linkage terms in N, payload terms in m/s^2 per kg of payload
// (so that payload_kg = (F - f . linkage_kg - linkage_dyn) / (f . payload_rate + payload_dyn)).

#include <array>

#include "zbar/kinematics/model.hpp"

namespace zbar {

struct BoomDynamicCoefficients {
  // linkage_dyn_N = link_m[0] q''_boom + link_m[1] q''_bucket
  //               + link_c[0] q'_boom^2 + link_c[1] q'_boom q'_bucket + link_c[2] q'_bucket^2.
  // link_m in N per mm/s^2, link_c in N per (mm/s)^2 (C_01 + C_10 in link_c[1]).
  std::array<double, 2> link_m{};
  std::array<double, 3> link_c{};
  // payload_dyn = pay_m . q'' + pay_c . (q'_b^2, q'_b q'_k, q'_k^2): m/s^2 per kg of payload
  // (kg * m/s^2 = N of boom force per kg).
  std::array<double, 2> pay_m{};
  std::array<double, 3> pay_c{};
};

// At the pose (boom_cyl_mm, bucket_cyl_mm) of the model (as built: its bores, masses,
// inertias, branches). Returns false when the linkage does not assemble there.
bool boom_dynamic_coefficients(const Model& model, double boom_cyl_mm, double bucket_cyl_mm,
                               BoomDynamicCoefficients& out);

// The dynamic terms for a motion (q', q''): {linkage N, payload m/s^2 per kg}.
inline std::array<double, 2> boom_dynamic_load(const BoomDynamicCoefficients& c, double boom_vel, double bucket_vel,
                                               double boom_acc, double bucket_acc) {
  const double bb = boom_vel * boom_vel, bk = boom_vel * bucket_vel, kk = bucket_vel * bucket_vel;
  return {c.link_m[0] * boom_acc + c.link_m[1] * bucket_acc + c.link_c[0] * bb + c.link_c[1] * bk + c.link_c[2] * kk,
          c.pay_m[0] * boom_acc + c.pay_m[1] * bucket_acc + c.pay_c[0] * bb + c.pay_c[1] * bk + c.pay_c[2] * kk};
}

}  // namespace zbar
