#pragma once
// Exact first derivatives of a pose with respect to every bore coordinate and both
// cylinder lengths, by forward-mode automatic differentiation (ceres::Jet) through the
// same closed-form code that poses in double. The tolerance engine's linearised method
// (covariance = S Sigma S^T) and calibration both use them.
//
// Columns: bore b's x at 2b, y at 2b+1 (topology.hpp), then the boom and bucket cylinder
// lengths at kBoreParameterCount and kBoreParameterCount+1. Units: mm/mm, rad/mm, N/mm, kg/mm.

#include <Eigen/Core>

#include "zbar/kinematics/model.hpp"
#include "zbar/kinematics/statics.hpp"

namespace zbar {

inline constexpr int kPoseInputCount = kBoreParameterCount + 2;
inline constexpr int kBoomCylColumn = kBoreParameterCount;
inline constexpr int kBucketCylColumn = kBoreParameterCount + 1;

template <int Rows>
using InputJacobian = Eigen::Matrix<double, Rows, kPoseInputCount, Eigen::RowMajor>;

struct PoseJacobian {
  PoseStatus status = PoseStatus::Ok;
  StaticsStatus statics = StaticsStatus::Ok;
  // Rows: joint j's x at 2j, y at 2j+1.
  InputJacobian<2 * kJointCount> joints;
  // Rows: body b's CG x at 2b, y at 2b+1 (frame rows zero), then the payload CG.
  InputJacobian<2 * kBodyCount + 2> cgs;
  InputJacobian<kBodyCount> angles;  // body rotations, rad
  InputJacobian<1> boom_force_N;
  InputJacobian<1> bucket_force_N;
  InputJacobian<1> lift_capacity_kg;  // zero when statics != Ok
};

// Derivatives at the pose (boom_cyl_mm, bucket_cyl_mm) of a machine whose bores sit at
// `bores` (body reference-pose frames), with payload_kg in the bucket for the forces.
// Uses the model's mass properties, cylinders and branches.
void pose_jacobian(const Model& model, const std::array<Vec2, kBoreCount>& bores, double boom_cyl_mm,
                   double bucket_cyl_mm, double payload_kg, PoseJacobian& out);

}  // namespace zbar
