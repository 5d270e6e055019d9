#include <cmath>

#include <gtest/gtest.h>

#include "zbar/kinematics/derivatives.hpp"
#include "zbar/kinematics/machine_file.hpp"

namespace zbar {
namespace {

struct Outputs {
  Eigen::Matrix<double, 2 * kJointCount, 1> joints;
  Eigen::Matrix<double, 2 * kBodyCount + 2, 1> cgs;
  Eigen::Matrix<double, kBodyCount, 1> angles;
  double boom_N, bucket_N, capacity;
};

Outputs evaluate(const Model& model, const std::array<Vec2, kBoreCount>& bores, double lb, double lk, double payload) {
  BoreArray<double> b;
  for (int i = 0; i < kBoreCount; ++i) b[i] = bores[i];
  const auto g = prepare<double>(b, model.machine(), model.branches());
  PoseData<double> d;
  EXPECT_EQ(solve_pose(g, lb, lk, d), PoseStatus::Ok);
  solve_rates(g, lb, lk, d);
  Outputs o;
  o.cgs.setZero();
  for (int j = 0; j < kJointCount; ++j) o.joints.segment<2>(2 * j) = d.joints[j];
  for (int k = 1; k < kBodyCount; ++k) o.cgs.segment<2>(2 * k) = d.cg[k];
  o.cgs.segment<2>(2 * kBodyCount) = d.payload_cg;
  for (int k = 0; k < kBodyCount; ++k) o.angles[k] = body_angle(g, d, static_cast<Body>(k));
  const auto f = cylinder_forces(model.machine(), d, payload);
  o.boom_N = f.boom_N;
  o.bucket_N = f.bucket_N;
  EXPECT_EQ(lift_capacity_kg(model, d, o.capacity), StaticsStatus::Ok);
  return o;
}

// Every column of the automatic Jacobian against a central difference.
TEST(Derivatives, JacobianMatchesFiniteDifferences) {
  const Model model = default_model();
  const double payload = 6750.0;
  for (auto [lb, lk] : {std::pair{1670.748, 1449.966}, std::pair{1300.0, 1900.0}, std::pair{2100.0, 1250.0}}) {
    PoseJacobian jac;
    pose_jacobian(model, model.bores(), lb, lk, payload, jac);
    ASSERT_EQ(jac.status, PoseStatus::Ok);
    ASSERT_EQ(jac.statics, StaticsStatus::Ok);
    const double h = 1e-4;
    for (int c = 0; c < kPoseInputCount; ++c) {
      auto bp = model.bores(), bm = model.bores();
      double lbp = lb, lbm = lb, lkp = lk, lkm = lk;
      if (c < kBoreParameterCount) {
        bp[c / 2][c % 2] += h;
        bm[c / 2][c % 2] -= h;
      } else if (c == kBoomCylColumn) {
        lbp += h;
        lbm -= h;
      } else {
        lkp += h;
        lkm -= h;
      }
      const Outputs p = evaluate(model, bp, lbp, lkp, payload), m = evaluate(model, bm, lbm, lkm, payload);
      for (int r = 0; r < 2 * kJointCount; ++r)
        EXPECT_NEAR(jac.joints(r, c), (p.joints[r] - m.joints[r]) / (2 * h), 1e-6) << "joint row " << r << " col " << c;
      for (int r = 0; r < 2 * kBodyCount + 2; ++r)
        EXPECT_NEAR(jac.cgs(r, c), (p.cgs[r] - m.cgs[r]) / (2 * h), 1e-6) << "cg row " << r << " col " << c;
      for (int r = 0; r < kBodyCount; ++r)
        EXPECT_NEAR(jac.angles(r, c), (p.angles[r] - m.angles[r]) / (2 * h), 1e-9) << "angle row " << r;
      const double fb = (p.boom_N - m.boom_N) / (2 * h), fk = (p.bucket_N - m.bucket_N) / (2 * h);
      const double fc = (p.capacity - m.capacity) / (2 * h);
      EXPECT_NEAR(jac.boom_force_N(0, c), fb, 1e-5 * std::abs(fb) + 1e-3) << "col " << c;
      EXPECT_NEAR(jac.bucket_force_N(0, c), fk, 1e-5 * std::abs(fk) + 1e-3) << "col " << c;
      EXPECT_NEAR(jac.lift_capacity_kg(0, c), fc, 1e-5 * std::abs(fc) + 1e-4) << "col " << c;
    }
  }
}

// The analytic rates of solve_rates are the length columns of the Jacobian.
TEST(Derivatives, RatesAreTheLengthColumns) {
  const Model model = default_model();
  const double lb = 1500.0, lk = 1700.0;
  PoseJacobian jac;
  pose_jacobian(model, model.bores(), lb, lk, 0.0, jac);
  PoseData<double> d;
  ASSERT_EQ(solve_pose(model.geometry(), lb, lk, d), PoseStatus::Ok);
  solve_rates(model.geometry(), lb, lk, d);
  for (int j = 0; j < kJointCount; ++j)
    for (int a = 0; a < 2; ++a) {
      EXPECT_NEAR(d.joint_rate[0][j][a], jac.joints(2 * j + a, kBoomCylColumn), 1e-12);
      EXPECT_NEAR(d.joint_rate[1][j][a], jac.joints(2 * j + a, kBucketCylColumn), 1e-12);
    }
  for (int b = 1; b < kBodyCount; ++b) {
    EXPECT_NEAR(d.angular_rate[0][b], jac.angles(b, kBoomCylColumn), 1e-14);
    EXPECT_NEAR(d.angular_rate[1][b], jac.angles(b, kBucketCylColumn), 1e-14);
  }
}

// Moving a frame bore of A moves the boom and everything on it; moving the bucket's I bore
// leaves the boom, the frame and the bell crank where they were.
TEST(Derivatives, SparsityFollowsTheChain) {
  const Model model = default_model();
  PoseJacobian jac;
  pose_jacobian(model, model.bores(), 1670.748, 1449.966, 0.0, jac);
  const int bucket_i_x = 2 * index(Bore::BucketI);
  for (Joint j : {Joint::A, Joint::B, Joint::C, Joint::D, Joint::E, Joint::F, Joint::G, Joint::H})
    EXPECT_EQ(jac.joints(2 * index(j), bucket_i_x), 0.0) << name(j);
  EXPECT_NE(jac.joints(2 * index(Joint::I), bucket_i_x + 1), 0.0);
  EXPECT_DOUBLE_EQ(jac.joints(2 * index(Joint::A), 2 * index(Bore::FrameA)), 1.0);
}

}  // namespace
}  // namespace zbar
