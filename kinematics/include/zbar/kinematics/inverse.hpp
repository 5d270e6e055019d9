#pragma once
// Inverse kinematics: cylinder lengths for body angles (rotation from the reference
// orientation, rad, counter-clockwise), in closed form on the model's as-built geometry.

#include "zbar/kinematics/model.hpp"

namespace zbar {

struct InverseResult {
  PoseStatus status = PoseStatus::Ok;
  double cyl_mm = 0.0;
};

// Boom cylinder length (mm) that turns the boom by boom_angle_rad about A.
InverseResult boom_cyl_for_angle(const Model& model, double boom_angle_rad);

// Bucket cylinder length (mm) that puts the bucket at bucket_angle_rad (absolute, from its
// reference orientation) with the boom cylinder at boom_cyl_mm.
InverseResult bucket_cyl_for_angle(const Model& model, double boom_cyl_mm, double bucket_angle_rad);

}  // namespace zbar
