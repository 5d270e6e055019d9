#include "zbar/kinematics/inverse.hpp"

#include <cmath>

namespace zbar {

namespace {
Vec2 rotate(const Vec2& v, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}
}  // namespace

InverseResult boom_cyl_for_angle(const Model& model, double boom_angle_rad) {
  const PreparedGeometry<double>& g = model.geometry();
  const Vec2 D = g.frame_A + rotate(g.boom.reference_axis, boom_angle_rad) * g.boom.length;
  return {PoseStatus::Ok, (D - g.frame_B).norm()};
}

InverseResult bucket_cyl_for_angle(const Model& model, double boom_cyl_mm, double bucket_angle_rad) {
  const PreparedGeometry<double>& g = model.geometry();
  // Pose the boom alone: the bucket cylinder length does not move it.
  Vec2 D;
  double sin_boom = 0.0;
  if (!detail::solve_dyad(g.frame_A, g.boom.length, g.frame_B, boom_cyl_mm, g.branches.boom, D, sin_boom))
    return {PoseStatus::BoomDoesNotAssemble, 0.0};
  const Vec2 u_boom = (D - g.frame_A) / g.boom.length;
  const Vec2 E = detail::place(g.frame_A, u_boom, g.boom_E);
  const Vec2 F = detail::place(g.frame_A, u_boom, g.boom_F);
  const Vec2 I = F + rotate(g.bucket.reference_axis, bucket_angle_rad) * g.bucket.length;
  // G closes the triangle E (bell crank E-G) and I (bucket link G-I).
  const double r_EG = g.bell_crank_G.norm();
  Vec2 G;
  double sin_g = 0.0;
  if (!detail::solve_dyad(E, r_EG, I, g.bucket_link.length, g.branches.inverse_bell_crank, G, sin_g))
    return {PoseStatus::BucketDoesNotAssemble, 0.0};
  // The bell crank's axis u satisfies place(E, u, G_local) = G: rotate G's local direction onto G-E.
  const Vec2 want = (G - E) / r_EG;
  const Vec2 have = g.bell_crank_G / r_EG;  // direction of G in the crank's local frame
  const Vec2 u_bc(want.x() * have.x() + want.y() * have.y(), want.y() * have.x() - want.x() * have.y());
  const Vec2 H = E + u_bc * g.bell_crank.length;
  return {PoseStatus::Ok, (H - g.frame_C).norm()};
}

}  // namespace zbar
