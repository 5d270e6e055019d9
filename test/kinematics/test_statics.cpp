#include <cmath>

#include <gtest/gtest.h>

#include "zbar/kinematics/machine_file.hpp"
#include "zbar/kinematics/statics.hpp"

namespace zbar {
namespace {

PoseData<double> posed(const Model& model, double lb, double lk) {
  PoseData<double> d;
  EXPECT_EQ(solve_pose(model.geometry(), lb, lk, d), PoseStatus::Ok);
  solve_rates(model.geometry(), lb, lk, d);
  return d;
}

// Potential energy of the posed linkage with the payload, N*mm.
double potential_energy(const Model& model, double lb, double lk, double payload_kg) {
  PoseData<double> d;
  EXPECT_EQ(solve_pose(model.geometry(), lb, lk, d), PoseStatus::Ok);
  double v = payload_kg * d.payload_cg.y();
  for (Body b : {Body::Boom, Body::BellCrank, Body::BucketLink, Body::Bucket})
    v += model.machine().bodies[index(b)].mass_kg * d.cg[index(b)].y();
  return v * kStandardGravity;
}

TEST(Statics, ReferencePoseCheckValues) {
  const Model model = default_model();
  const auto d = posed(model, model.reference_boom_cyl_mm(), model.reference_bucket_cyl_mm());
  const auto f = cylinder_forces(model.machine(), d, 6750.0);
  EXPECT_NEAR(f.boom_N / 1000.0, 434.7, 0.05);
  EXPECT_NEAR(f.bucket_N / 1000.0, 82.49, 0.005);
  double cap = 0.0;
  ASSERT_EQ(lift_capacity_kg(model, d, cap), StaticsStatus::Ok);
  EXPECT_NEAR(cap, 13790.0, 1.0);
}

// The specific-force load coefficients reduce to the gravity statics for f = (0, g), and
// the inverse through them recovers the payload for any f.
TEST(Statics, BoomLoadCoefficientsMatchGravityStaticsAndInvert) {
  const Model model = default_model();
  for (double lb : {1200.0, 1670.0, 2150.0})
    for (double lk : {1250.0, 1450.0, 1950.0}) {
      const auto d = posed(model, lb, lk);
      const auto c = boom_load_coefficients(model.machine(), d);
      const Vec2 f_gravity(0.0, kStandardGravity);
      const double force = f_gravity.dot(c.linkage_kg + 4000.0 * c.payload_rate);
      EXPECT_NEAR(force, cylinder_forces(model.machine(), d, 4000.0).boom_N, 1e-6 * std::abs(force));
      const Vec2 f(1.7, 11.2);  // braking while bouncing
      const double loaded = f.dot(c.linkage_kg + 2500.0 * c.payload_rate);
      EXPECT_NEAR((loaded - f.dot(c.linkage_kg)) / f.dot(c.payload_rate), 2500.0, 1e-9);
    }
}

// Virtual work: the cylinder force is the derivative of the potential energy with respect
// to its length, the other held. Checked against a central difference over the stroke.
TEST(Statics, ForcesEqualTheEnergyGradient) {
  const Model model = default_model();
  const auto& bc = model.boom_cylinder();
  const auto& kc = model.bucket_cylinder();
  const double h = 1e-3;
  for (int i = 0; i <= 4; ++i)
    for (int k = 0; k <= 4; ++k) {
      const double lb = bc.retracted_mm + 1.0 + (bc.stroke_mm - 2.0) * i / 4.0;
      const double lk = kc.retracted_mm + 1.0 + (kc.stroke_mm - 2.0) * k / 4.0;
      for (double payload : {0.0, 6750.0}) {
        const auto f = cylinder_forces(model.machine(), posed(model, lb, lk), payload);
        const double dvb = (potential_energy(model, lb + h, lk, payload) - potential_energy(model, lb - h, lk, payload)) / (2 * h);
        const double dvk = (potential_energy(model, lb, lk + h, payload) - potential_energy(model, lb, lk - h, payload)) / (2 * h);
        EXPECT_NEAR(f.boom_N, dvb, 1e-6 * std::abs(dvb) + 1e-3) << lb << ", " << lk;
        EXPECT_NEAR(f.bucket_N, dvk, 1e-6 * std::abs(dvk) + 1e-3) << lb << ", " << lk;
      }
    }
}

// The Monte Carlo engine computes only the rates the statics read (solve_load_rates); its
// forces and capacities must be exactly, not nearly, those of the full solve_rates, for the
// nominal machine and for one whose bores are all off their joints, over the whole stroke.
// Every other rate is poisoned first, so a statics term reading one would show up as NaN.
TEST(Statics, LoadRatesGiveBitIdenticalForcesAndCapacity) {
  for (double scale : {0.0, 0.3}) {
    Machine m = default_model().machine();
    for (int b = 0; b < kBoreCount; ++b) {
      m.bores[b] += Vec2(scale * std::sin(1.3 * b + 0.2), scale * std::cos(0.7 * b + 0.5));
      m.bore_is_as_built[b] = true;
    }
    const Model model = Model::create(m);
    const auto& bc = model.boom_cylinder();
    const auto& kc = model.bucket_cylinder();
    int checked = 0;
    for (int i = 0; i <= 24; ++i)
      for (int k = 0; k <= 24; ++k) {
        const double lb = bc.retracted_mm + bc.stroke_mm * i / 24.0;
        const double lk = kc.retracted_mm + kc.stroke_mm * k / 24.0;
        PoseData<double> full;
        ASSERT_EQ(solve_pose(model.geometry(), lb, lk, full), PoseStatus::Ok) << lb << ", " << lk;
        PoseData<double> lean = full;
        solve_rates(model.geometry(), lb, lk, full);
        const double nan = std::nan("");
        for (int a = 0; a < 2; ++a) {
          for (auto& v : lean.joint_rate[a]) v.setConstant(nan);
          for (auto& v : lean.cg_rate[a]) v.setConstant(nan);
          lean.payload_cg_rate[a].setConstant(nan);
          lean.angular_rate[a].fill(nan);
        }
        solve_load_rates(model.geometry(), lb, lk, lean);
        for (int a = 0; a < 2; ++a) {
          for (Body b : {Body::Boom, Body::BellCrank, Body::BucketLink, Body::Bucket})
            EXPECT_EQ(lean.cg_rate[a][index(b)].y(), full.cg_rate[a][index(b)].y()) << name(b) << " " << lb << ", " << lk;
          EXPECT_EQ(lean.payload_cg_rate[a].y(), full.payload_cg_rate[a].y()) << lb << ", " << lk;
        }
        for (double payload : {0.0, 6750.0}) {
          const auto fl = cylinder_forces(model.machine(), lean, payload);
          const auto ff = cylinder_forces(model.machine(), full, payload);
          EXPECT_EQ(fl.boom_N, ff.boom_N) << lb << ", " << lk;
          EXPECT_EQ(fl.bucket_N, ff.bucket_N) << lb << ", " << lk;
        }
        double cap_lean = 0.0, cap_full = 0.0;
        const StaticsStatus sl = lift_capacity_kg(model, lean, cap_lean);
        ASSERT_EQ(sl, lift_capacity_kg(model, full, cap_full)) << lb << ", " << lk;
        if (sl == StaticsStatus::Ok) EXPECT_EQ(cap_lean, cap_full) << lb << ", " << lk;
        ++checked;
      }
    EXPECT_EQ(checked, 25 * 25);
  }
}

TEST(Statics, LiftCapacityLoadsTheBoomCylindersToRelief) {
  const Model model = default_model();
  for (double lb : {1250.0, 1670.0, 2100.0}) {
    const auto d = posed(model, lb, 1450.0);
    double cap = 0.0;
    ASSERT_EQ(lift_capacity_kg(model, d, cap), StaticsStatus::Ok);
    const auto f = cylinder_forces(model.machine(), d, cap);
    const double relief_force = 2 * 3.14159265358979323846 / 4 * 140.0 * 140.0 * 25.0;
    EXPECT_NEAR(f.boom_N, relief_force, 1e-6 * relief_force);
  }
}

TEST(Statics, PayloadFromPressuresInvertsTheForces) {
  const Model model = default_model();
  const auto& c = model.boom_cylinder();
  for (double lb : {1250.0, 1670.0, 2100.0})
    for (double lk : {1250.0, 1600.0, 1950.0})
      for (double payload : {0.0, 3000.0, 6750.0}) {
        const auto d = posed(model, lb, lk);
        const double force = cylinder_forces(model.machine(), d, payload).boom_N;
        const double rod_MPa = 1.5;
        const double head_MPa = (force / c.count + rod_MPa * c.rod_side_area_mm2()) / c.head_area_mm2();
        double est = -1.0;
        ASSERT_EQ(payload_from_boom_pressures(model, d, head_MPa, rod_MPa, est), StaticsStatus::Ok);
        EXPECT_NEAR(est, payload, 1e-7);
      }
}

TEST(Statics, CapacityIsUndefinedWhereTheBoomCannotRaiseThePayload) {
  const Model model = default_model();
  auto d = posed(model, 1670.0, 1450.0);
  d.payload_cg_rate[0].y() = -0.1;
  double cap = 123.0;
  EXPECT_EQ(lift_capacity_kg(model, d, cap), StaticsStatus::PayloadCannotBeLifted);
  EXPECT_EQ(cap, 123.0);
}

}  // namespace
}  // namespace zbar
