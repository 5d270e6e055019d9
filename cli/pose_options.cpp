#include "pose_options.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

#include "command.hpp"
#include "zbar/kinematics/inverse.hpp"

namespace zbar::cli {

void require_within_stroke(const CylinderSpec& c, double mm, const std::string& option, const char* which) {
  const double slack = 1e-9;
  if (!std::isfinite(mm) || mm < c.retracted_mm - slack || mm > c.extended_mm() + slack) {
    std::ostringstream os;
    os << "option " << option << ": " << mm << " mm is outside the " << which << " cylinder's stroke ["
       << c.retracted_mm << ", " << c.extended_mm() << "] mm";
    throw UsageError(os.str());
  }
}

CylinderLengths resolve_pose(const Model& model, std::optional<double> boom_cyl_mm, std::optional<double> bucket_cyl_mm,
                             std::optional<double> boom_angle_deg, std::optional<double> bucket_angle_deg,
                             const std::string& boom_cyl_option, const std::string& bucket_cyl_option,
                             const std::string& boom_angle_option, const std::string& bucket_angle_option) {
  constexpr double to_rad = std::numbers::pi / 180.0;
  CylinderLengths L{model.reference_boom_cyl_mm(), model.reference_bucket_cyl_mm()};
  if (boom_cyl_mm) {
    L.boom_mm = *boom_cyl_mm;
    require_within_stroke(model.boom_cylinder(), L.boom_mm, boom_cyl_option, "boom");
  } else if (boom_angle_deg) {
    if (!std::isfinite(*boom_angle_deg)) throw UsageError("option " + boom_angle_option + ": angle must be finite");
    L.boom_mm = boom_cyl_for_angle(model, *boom_angle_deg * to_rad).cyl_mm;
    std::ostringstream os;
    os << boom_angle_option << "=" << *boom_angle_deg << " deg (boom cylinder " << L.boom_mm << " mm)";
    require_within_stroke(model.boom_cylinder(), L.boom_mm, os.str(), "boom");
  }
  if (bucket_cyl_mm) {
    L.bucket_mm = *bucket_cyl_mm;
    require_within_stroke(model.bucket_cylinder(), L.bucket_mm, bucket_cyl_option, "bucket");
  } else if (bucket_angle_deg) {
    if (!std::isfinite(*bucket_angle_deg))
      throw UsageError("option " + bucket_angle_option + ": angle must be finite");
    const InverseResult r = bucket_cyl_for_angle(model, L.boom_mm, *bucket_angle_deg * to_rad);
    if (r.status != PoseStatus::Ok) {
      std::ostringstream os;
      os << "option " << bucket_angle_option << "=" << *bucket_angle_deg << " deg cannot be reached with the boom at "
         << L.boom_mm << " mm: " << describe(r.status);
      throw AssemblyError(os.str());
    }
    L.bucket_mm = r.cyl_mm;
    std::ostringstream os;
    os << bucket_angle_option << "=" << *bucket_angle_deg << " deg (bucket cylinder " << L.bucket_mm << " mm)";
    require_within_stroke(model.bucket_cylinder(), L.bucket_mm, os.str(), "bucket");
  }
  return L;
}

}  // namespace zbar::cli
