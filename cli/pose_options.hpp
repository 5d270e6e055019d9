#pragma once
// Turning what the user typed (cylinder lengths or body angles) into checked cylinder
// lengths, shared by every subcommand that takes poses.

#include <optional>
#include <string>

#include "zbar/kinematics/model.hpp"

namespace zbar::cli {

struct CylinderLengths {
  double boom_mm = 0.0;
  double bucket_mm = 0.0;
};

// Lengths win over angles; a missing one falls back to the reference pose. Angles go
// through the inverse kinematics. Throws UsageError naming the option when a length is
// outside its cylinder's stroke, or AssemblyError when an angle cannot be reached.
CylinderLengths resolve_pose(const Model& model, std::optional<double> boom_cyl_mm, std::optional<double> bucket_cyl_mm,
                             std::optional<double> boom_angle_deg, std::optional<double> bucket_angle_deg,
                             const std::string& boom_cyl_option, const std::string& bucket_cyl_option,
                             const std::string& boom_angle_option, const std::string& bucket_angle_option);

// Throws UsageError unless `mm` lies within the cylinder's stroke (1e-9 mm slack).
void require_within_stroke(const CylinderSpec& c, double mm, const std::string& option, const char* which);

}  // namespace zbar::cli
