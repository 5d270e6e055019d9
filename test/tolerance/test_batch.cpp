// The study engine's batch pose (tolerance/src/batch.*) against the kinematics library: the
// engine restates solve_pose / solve_load_rates / cylinder_forces / lift_capacity_kg with what
// depends on the sample computed once and one reciprocal per shared denominator, so its last
// bits may differ from the library's, never more than rounding; and its SIMD lanes are its scalar
// reference's bits.
#include <cmath>
#include <cstring>
#include <numbers>

#include <gtest/gtest.h>

#include "batch.hpp"  // tolerance/src
#include "zbar/kinematics/machine_file.hpp"
#include "zbar/kinematics/statics.hpp"

namespace zbar::tolerance::detail {
namespace {

constexpr std::array<Body, kMovingBodyCount> kBodies{Body::Boom, Body::BellCrank, Body::BucketLink, Body::Bucket};

TEST(BatchPose, AgreesWithTheKinematicsLibraryWithinRoundingAndSimdIsTheScalarBits) {
  const Model model = default_model();
  const Machine& m = model.machine();
  // 16 machines with every bore moved by up to 0.4 mm (a fixed pattern, no generator).
  GeometryBatch batch;
  for (int l = 0; l < kBatchLanes; ++l) {
    BoreArray<double> bores = m.bores;
    for (int b = 0; b < kBoreCount; ++b)
      bores[b] += Vec2(0.4 * std::sin(1.0 + 3.1 * l + 7.3 * b), 0.4 * std::cos(2.0 + 1.7 * l + 5.9 * b));
    batch.lane[l] = prepare<double>(bores, m, model.branches());
    batch.store(l);
  }
  int posed = 0;
  for (const double boom : {1300.0, model.reference_boom_cyl_mm(), 2000.0})
    for (const double bucket : {1250.0, model.reference_bucket_cyl_mm(), 1650.0}) {
      PoseData<double> nominal;
      ASSERT_EQ(solve_pose(model.geometry(), boom, bucket, nominal), PoseStatus::Ok);
      solve_rates(model.geometry(), boom, bucket, nominal);
      PoseConstants pc;
      pc.boom_cyl_mm = boom;
      pc.bucket_cyl_mm = bucket;
      pc.boom_cyl_mm2 = boom * boom;
      pc.bucket_cyl_mm2 = bucket * bucket;
      pc.branches = model.branches();
      pc.nominal_joints = nominal.joints;
      for (int k = 0; k < kMovingBodyCount; ++k) {
        const double a = body_angle(model.geometry(), nominal, kBodies[k]);
        pc.nominal_cos_sin[k] = Vec2(std::cos(a), std::sin(a));
        pc.mass_kg[k] = m.bodies[index(kBodies[k])].mass_kg;
      }
      pc.payload_kg = m.full_scale_payload_kg;
      pc.boom_max_force_N = model.boom_max_force_N();
      pc.lift_defined = true;
      BatchOutputs scalar, simd;
      evaluate_batch_scalar(batch, pc, kBatchLanes, scalar);
      evaluate_batch_simd(batch, pc, simd);
      for (int l = 0; l < kBatchLanes; ++l) {
        const PreparedGeometry<double>& g = batch.lane[l];
        PoseData<double> d;
        const bool ok = solve_pose(g, boom, bucket, d) == PoseStatus::Ok;
        ASSERT_EQ(scalar.assembled[l] != 0, ok) << boom << ", " << bucket << ", lane " << l;
        ASSERT_EQ(simd.assembled[l], scalar.assembled[l]);
        if (!ok) continue;
        ++posed;
        solve_rates(g, boom, bucket, d);
        for (int j = 3; j < kJointCount; ++j)
          for (int c = 0; c < 2; ++c) {
            const double library = d.joints[j][c] - nominal.joints[j][c];
            EXPECT_NEAR(scalar.dev[2 * j + c][l], library, 1e-9) << "joint " << j;
          }
        for (int k = 0; k < kMovingBodyCount; ++k) {
          double library = (body_angle(g, d, kBodies[k]) - body_angle(model.geometry(), nominal, kBodies[k])) * 180.0 /
                           std::numbers::pi;
          EXPECT_NEAR(scalar.rotation_deg[k][l], library, 1e-9) << "body " << k;
        }
        const CylinderForces<double> f = cylinder_forces(m, d, m.full_scale_payload_kg);
        EXPECT_NEAR(scalar.boom_force_N[l], f.boom_N, 1e-9 * std::abs(f.boom_N));
        EXPECT_NEAR(scalar.bucket_force_N[l], f.bucket_N, 1e-9 * std::abs(f.bucket_N));
        double lift = 0.0;
        const bool lift_ok = lift_capacity_kg(model, d, lift) == StaticsStatus::Ok;
        ASSERT_EQ(scalar.lift_ok[l] != 0, lift_ok);
        if (lift_ok) EXPECT_NEAR(scalar.lift_kg[l], lift, 1e-9 * std::abs(lift));
        // The SIMD lanes: the scalar reference's bits.
        auto same = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
        for (int r = 6; r < 2 * kJointCount; ++r) EXPECT_TRUE(same(simd.dev[r][l], scalar.dev[r][l])) << r;
        for (int k = 0; k < kMovingBodyCount; ++k) EXPECT_TRUE(same(simd.rotation_deg[k][l], scalar.rotation_deg[k][l]));
        EXPECT_TRUE(same(simd.boom_force_N[l], scalar.boom_force_N[l]));
        EXPECT_TRUE(same(simd.bucket_force_N[l], scalar.bucket_force_N[l]));
        if (lift_ok) EXPECT_TRUE(same(simd.lift_kg[l], scalar.lift_kg[l]));
      }
    }
  EXPECT_GT(posed, 100);
}

}  // namespace
}  // namespace zbar::tolerance::detail
