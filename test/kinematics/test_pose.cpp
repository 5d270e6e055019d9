#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "zbar/kinematics/inverse.hpp"
#include "zbar/kinematics/machine_file.hpp"
#include "zbar/kinematics/pose.hpp"

namespace zbar {
namespace {

// A machine whose every bore is moved off its joint, so that the per-bore path is exercised.
Model perturbed_model(double scale) {
  Machine m = default_model().machine();
  for (int b = 0; b < kBoreCount; ++b) {
    m.bores[b] += Vec2(scale * std::sin(1.3 * b + 0.2), scale * std::cos(0.7 * b + 0.5));
    m.bore_is_as_built[b] = true;
  }
  return Model::create(m);
}

void expect_loop_closure(const Model& model, double lb, double lk, const PoseData<double>& d) {
  const auto& bores = model.bores();
  auto world = [&](Bore b) { return d.joints[index(joint_of(b))]; };
  for (const BorePair& p : bore_pairs()) {
    const double want = (bores[index(p.first)] - bores[index(p.second)]).norm();
    const double got = (world(p.first) - world(p.second)).norm();
    EXPECT_NEAR(got, want, 1e-9) << bore_pair_name(p) << " at " << lb << ", " << lk;
  }
  EXPECT_NEAR((d.joints[index(Joint::D)] - d.joints[index(Joint::B)]).norm(), lb, 1e-9);
  EXPECT_NEAR((d.joints[index(Joint::H)] - d.joints[index(Joint::C)]).norm(), lk, 1e-9);
}

TEST(Pose, ReferencePoseReproducesTheJointsOfTheMachineFile) {
  const Model model = default_model();
  EXPECT_NEAR(model.reference_boom_cyl_mm(), 1670.748, 5e-4);
  EXPECT_NEAR(model.reference_bucket_cyl_mm(), 1449.966, 5e-4);
  PoseData<double> d;
  ASSERT_EQ(solve_pose(model.geometry(), model.reference_boom_cyl_mm(), model.reference_bucket_cyl_mm(), d),
            PoseStatus::Ok);
  for (int j = 0; j < kJointCount; ++j) {
    EXPECT_NEAR(d.joints[j].x(), model.machine().joints[j].x(), 1e-9) << kJointNames[j];
    EXPECT_NEAR(d.joints[j].y(), model.machine().joints[j].y(), 1e-9) << kJointNames[j];
  }
  for (Body b : {Body::Boom, Body::BellCrank, Body::BucketLink, Body::Bucket}) {
    EXPECT_NEAR(body_angle(model.geometry(), d, b), 0.0, 1e-12) << name(b);
    EXPECT_NEAR((d.cg[index(b)] - model.machine().bodies[index(b)].cg).norm(), 0.0, 1e-9) << name(b);
  }
  EXPECT_NEAR((d.payload_cg - model.machine().payload_cg).norm(), 0.0, 1e-9);
}

// Every intra-body distance and both cylinder lengths, over the whole stroke rectangle,
// for the nominal machine and for one whose bores are all off their joints.
TEST(Pose, LoopClosesAcrossTheStrokeRectangle) {
  for (double scale : {0.0, 0.3}) {
    const Model model = perturbed_model(scale);
    const auto& bc = model.boom_cylinder();
    const auto& kc = model.bucket_cylinder();
    PoseData<double> d;
    for (int i = 0; i <= 20; ++i)
      for (int k = 0; k <= 20; ++k) {
        const double lb = bc.retracted_mm + bc.stroke_mm * i / 20.0;
        const double lk = kc.retracted_mm + kc.stroke_mm * k / 20.0;
        ASSERT_EQ(solve_pose(model.geometry(), lb, lk, d), PoseStatus::Ok) << lb << ", " << lk;
        expect_loop_closure(model, lb, lk, d);
      }
  }
}

// Along a fine grid, no joint jumps: a flip to the mirror branch would move a pin by
// hundreds of mm between neighbouring lengths.
TEST(Pose, StaysOnTheReferenceBranchAcrossTheStroke) {
  const Model model = default_model();
  const auto& bc = model.boom_cylinder();
  const auto& kc = model.bucket_cylinder();
  const int n = 200;
  for (int i = 0; i <= n; i += 10) {
    PoseData<double> prev, d;
    const double lb = bc.retracted_mm + bc.stroke_mm * i / n;
    ASSERT_EQ(solve_pose(model.geometry(), lb, kc.retracted_mm, prev), PoseStatus::Ok);
    for (int k = 1; k <= n; ++k) {
      const double lk = kc.retracted_mm + kc.stroke_mm * k / n;
      ASSERT_EQ(solve_pose(model.geometry(), lb, lk, d), PoseStatus::Ok);
      for (int j = 0; j < kJointCount; ++j)
        EXPECT_LT((d.joints[j] - prev.joints[j]).norm(), 30.0) << kJointNames[j] << " at " << lb << ", " << lk;
      // The branch sign of each dyad is the reference one.
      EXPECT_GT(cross<double>(d.joints[index(Joint::B)] - d.joints[index(Joint::A)],
                              d.joints[index(Joint::D)] - d.joints[index(Joint::A)]) *
                    model.branches().boom,
                0.0);
      EXPECT_GT(cross<double>(d.joints[index(Joint::C)] - d.joints[index(Joint::E)],
                              d.joints[index(Joint::H)] - d.joints[index(Joint::E)]) *
                    model.branches().bell_crank,
                0.0);
      EXPECT_GT(cross<double>(d.joints[index(Joint::G)] - d.joints[index(Joint::F)],
                              d.joints[index(Joint::I)] - d.joints[index(Joint::F)]) *
                    model.branches().bucket,
                0.0);
      prev = d;
    }
  }
}

TEST(Pose, BoomRisesWithTheBoomCylinder) {
  const Model model = default_model();
  PoseData<double> lo, hi;
  const double lk = model.reference_bucket_cyl_mm();
  ASSERT_EQ(solve_pose(model.geometry(), 1300.0, lk, lo), PoseStatus::Ok);
  ASSERT_EQ(solve_pose(model.geometry(), 2100.0, lk, hi), PoseStatus::Ok);
  EXPECT_GT(body_angle(model.geometry(), hi, Body::Boom), body_angle(model.geometry(), lo, Body::Boom));
  EXPECT_GT(hi.joints[index(Joint::F)].y(), lo.joints[index(Joint::F)].y() + 1000.0);
}

TEST(Pose, NonAssemblingPosesSayWhichDyadFailed) {
  const Model model = default_model();
  PoseData<double> d;
  // |A-D| + |A-B| bounds the boom cylinder.
  EXPECT_EQ(solve_pose(model.geometry(), 5000.0, 1450.0, d), PoseStatus::BoomDoesNotAssemble);
  EXPECT_EQ(solve_pose(model.geometry(), 1.0, 1450.0, d), PoseStatus::BoomDoesNotAssemble);
  EXPECT_EQ(solve_pose(model.geometry(), model.reference_boom_cyl_mm(), 5000.0, d),
            PoseStatus::BellCrankDoesNotAssemble);
  // A bucket link far too short to reach the bucket from G.
  Machine m = default_model().machine();
  m.bores[index(Bore::BucketLinkI)] = m.bores[index(Bore::BucketLinkG)] + Vec2(40.0, 0.0);
  const Model broken = Model::create(m);
  EXPECT_EQ(solve_pose(broken.geometry(), broken.reference_boom_cyl_mm(), broken.reference_bucket_cyl_mm(), d),
            PoseStatus::BucketDoesNotAssemble);
  EXPECT_NE(std::string(describe(PoseStatus::BucketDoesNotAssemble)).find("bucket link"), std::string::npos);
}

TEST(Pose, TransmissionSineMatchesTheAngleAtTheSolvedPin) {
  const Model model = default_model();
  PoseData<double> d;
  ASSERT_EQ(solve_pose(model.geometry(), 1500.0, 1600.0, d), PoseStatus::Ok);
  const Vec2 A = d.joints[index(Joint::A)], B = d.joints[index(Joint::B)], D = d.joints[index(Joint::D)];
  const double angle = std::acos((A - D).normalized().dot((B - D).normalized()));
  EXPECT_NEAR(d.transmission_sin[0], std::sin(angle), 1e-12);
}

TEST(Inverse, BoomAngleRoundTrips) {
  const Model model = default_model();
  for (double deg : {-20.0, -5.0, 0.0, 10.0, 35.0}) {
    const InverseResult r = boom_cyl_for_angle(model, deg * std::numbers::pi / 180.0);
    ASSERT_EQ(r.status, PoseStatus::Ok);
    PoseData<double> d;
    ASSERT_EQ(solve_pose(model.geometry(), r.cyl_mm, model.reference_bucket_cyl_mm(), d), PoseStatus::Ok);
    EXPECT_NEAR(body_angle(model.geometry(), d, Body::Boom) * 180.0 / std::numbers::pi, deg, 1e-9);
  }
  EXPECT_NEAR(boom_cyl_for_angle(model, 0.0).cyl_mm, model.reference_boom_cyl_mm(), 1e-9);
}

TEST(Inverse, BucketAngleRoundTripsAtSeveralBoomLengths) {
  for (double scale : {0.0, 0.3}) {
    const Model model = perturbed_model(scale);
    for (double lb : {1250.0, 1670.0, 2100.0})
      for (double deg : {-30.0, -10.0, 0.0, 15.0, 40.0}) {
        const InverseResult r = bucket_cyl_for_angle(model, lb, deg * std::numbers::pi / 180.0);
        ASSERT_EQ(r.status, PoseStatus::Ok) << lb << " " << deg;
        PoseData<double> d;
        ASSERT_EQ(solve_pose(model.geometry(), lb, r.cyl_mm, d), PoseStatus::Ok);
        EXPECT_NEAR(body_angle(model.geometry(), d, Body::Bucket) * 180.0 / std::numbers::pi, deg, 1e-8)
            << lb << " " << deg;
      }
  }
}

}  // namespace
}  // namespace zbar
