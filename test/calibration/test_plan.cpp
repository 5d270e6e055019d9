#include <set>

#include <gtest/gtest.h>

#include "zbar/calibration/plan.hpp"
#include "zbar/kinematics/machine_file.hpp"

namespace zbar::calibration {
namespace {

TEST(Plan, PicksDistinctPosesThatIdentifyTheLengths) {
  const Model prior = default_model();
  PlanOptions o;
  o.grid = 7;
  const PlanSummary s = plan_poses(prior, o);
  ASSERT_EQ(s.poses.size(), 12u);
  std::set<std::pair<double, double>> distinct;
  for (const PlannedPose& p : s.poses) {
    distinct.insert({p.boom_cyl_mm, p.bucket_cyl_mm});
    EXPECT_GE(p.boom_cyl_mm, prior.boom_cylinder().retracted_mm);
    EXPECT_LE(p.boom_cyl_mm, prior.boom_cylinder().extended_mm());
  }
  EXPECT_EQ(distinct.size(), 12u);
  // Moving bodies are seen sharply; the frame's B only through the boom cylinder, whose
  // offset is fitted too, so the frame lengths gain less.
  for (int i = 0; i < kBorePairCount; ++i) {
    const bool frame = s.length_keys[i].rfind("frame:", 0) == 0;
    EXPECT_LT(s.planned_std_mm[i], (frame ? 0.8 : 0.3) * s.prior_std_mm[i]) << s.length_keys[i];
  }
  // More poses never identify less.
  o.poses = 4;
  EXPECT_LT(plan_poses(prior, o).log_det_gain, s.log_det_gain);
}

TEST(Plan, RejectsBadOptions) {
  const Model prior = default_model();
  PlanOptions o;
  o.poses = 0;
  EXPECT_THROW(plan_poses(prior, o), std::invalid_argument);
  o = PlanOptions{};
  o.grid = 3;
  o.poses = 50;  // more than the grid holds
  EXPECT_THROW(plan_poses(prior, o), std::invalid_argument);
}

}  // namespace
}  // namespace zbar::calibration
