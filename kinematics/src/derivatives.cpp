#include "zbar/kinematics/derivatives.hpp"

#include <ceres/jet.h>

namespace zbar {

void pose_jacobian(const Model& model, const std::array<Vec2, kBoreCount>& bores, double boom_cyl_mm,
                   double bucket_cyl_mm, double payload_kg, PoseJacobian& out) {
  using J = ceres::Jet<double, kPoseInputCount>;
  BoreArray<J> jb;
  for (int b = 0; b < kBoreCount; ++b) {
    jb[b].x() = J(bores[b].x(), 2 * b);
    jb[b].y() = J(bores[b].y(), 2 * b + 1);
  }
  const J lb(boom_cyl_mm, kBoomCylColumn);
  const J lk(bucket_cyl_mm, kBucketCylColumn);
  const PreparedGeometry<J> g = prepare<J>(jb, model.machine(), model.branches());
  PoseData<J> d;
  out.status = solve_pose(g, lb, lk, d);
  out.joints.setZero();
  out.cgs.setZero();
  out.angles.setZero();
  out.boom_force_N.setZero();
  out.bucket_force_N.setZero();
  out.lift_capacity_kg.setZero();
  if (out.status != PoseStatus::Ok) return;
  solve_rates(g, lb, lk, d);
  for (int j = 0; j < kJointCount; ++j) {
    out.joints.row(2 * j) = d.joints[j].x().v.transpose();
    out.joints.row(2 * j + 1) = d.joints[j].y().v.transpose();
  }
  for (int b = 1; b < kBodyCount; ++b) {
    out.cgs.row(2 * b) = d.cg[b].x().v.transpose();
    out.cgs.row(2 * b + 1) = d.cg[b].y().v.transpose();
    out.angles.row(b) = body_angle(g, d, static_cast<Body>(b)).v.transpose();
  }
  out.cgs.row(2 * kBodyCount) = d.payload_cg.x().v.transpose();
  out.cgs.row(2 * kBodyCount + 1) = d.payload_cg.y().v.transpose();
  const CylinderForces<J> f = cylinder_forces(model.machine(), d, payload_kg);
  out.boom_force_N.row(0) = f.boom_N.v.transpose();
  out.bucket_force_N.row(0) = f.bucket_N.v.transpose();
  J cap;
  out.statics = lift_capacity_kg(model, d, cap);
  if (out.statics == StaticsStatus::Ok) out.lift_capacity_kg.row(0) = cap.v.transpose();
}

}  // namespace zbar
