#include "zbar/kinematics/dynamics.hpp"

#include <ceres/jet.h>

#include "zbar/kinematics/pose.hpp"

namespace zbar {

bool boom_dynamic_coefficients(const Model& model, double boom_cyl_mm, double bucket_cyl_mm,
                               BoomDynamicCoefficients& out) {
  // Jets over (q_boom, q_bucket): a rate's value is J_ij, its derivative part dJ_ij/dq_k.
  using J = ceres::Jet<double, 2>;
  BoreArray<J> bores;
  for (int b = 0; b < kBoreCount; ++b) {
    bores[b].x() = J(model.bores()[b].x());
    bores[b].y() = J(model.bores()[b].y());
  }
  const PreparedGeometry<J> g = prepare<J>(bores, model.machine(), model.branches());
  const J lb(boom_cyl_mm, 0), lk(bucket_cyl_mm, 1);
  PoseData<J> d;
  if (solve_pose(g, lb, lk, d) != PoseStatus::Ok) return false;
  solve_rates(g, lb, lk, d);
  out = BoomDynamicCoefficients{};
  const Machine& m = model.machine();
  // Accelerations: a_i = J_ij q''_j + (dJ_ij/dq_k) q'_j q'_k (mm/s^2; / 1000 -> m/s^2).
  // The q'_j q'_k pairs (0,0), (0,1)+(1,0), (1,1) -> link_c[0..2].
  auto accumulate = [](const Vec2T<J>* rate, const Vec2T<J>& lever, double weight, std::array<double, 2>& mm,
                       std::array<double, 3>& cc) {
    for (int j = 0; j < 2; ++j) {
      mm[j] += weight * (lever.x().a * rate[j].x().a + lever.y().a * rate[j].y().a);
      for (int k = 0; k < 2; ++k) {
        const double h = weight * (lever.x().a * rate[j].x().v[k] + lever.y().a * rate[j].y().v[k]);
        cc[j == 0 && k == 0 ? 0 : (j == 1 && k == 1 ? 2 : 1)] += h;
      }
    }
  };
  for (Body b : {Body::Boom, Body::BellCrank, Body::BucketLink, Body::Bucket}) {
    const MassProperties& mp = m.bodies[index(b)];
    const Vec2T<J> rate[2] = {d.cg_rate[0][index(b)], d.cg_rate[1][index(b)]};
    accumulate(rate, rate[0], mp.mass_kg / 1000.0, out.link_m, out.link_c);
    if (mp.inertia_kgm2) {
      // I alpha w_0: kg m^2 * rad/s^2 * rad/mm = 1000 N.
      const J w[2] = {d.angular_rate[0][index(b)], d.angular_rate[1][index(b)]};
      const double k = *mp.inertia_kgm2 * 1000.0 * w[0].a;
      for (int j = 0; j < 2; ++j) {
        out.link_m[j] += k * w[j].a;
        for (int q = 0; q < 2; ++q) out.link_c[j == 0 && q == 0 ? 0 : (j == 1 && q == 1 ? 2 : 1)] += k * w[j].v[q];
      }
    }
  }
  const Vec2T<J> prate[2] = {d.payload_cg_rate[0], d.payload_cg_rate[1]};
  accumulate(prate, prate[0], 1.0 / 1000.0, out.pay_m, out.pay_c);
  return true;
}

}  // namespace zbar
