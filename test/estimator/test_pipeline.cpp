#include <cmath>

#include <gtest/gtest.h>

#include "synthetic_log.hpp"
#include "zbar/estimator/model.hpp"
#include "zbar/estimator/pipeline.hpp"
#include "zbar/kinematics/machine_file.hpp"

namespace zbar::estimator {
namespace {

using zbar::test::held_row;

EstimatorModel static_model(const Model& m, double cutoff = 0.0) {
  return make_parameter_free_model(Method::Static, m.machine(), cutoff);
}

// Held linkage, gravity only: the static inverse gives the payload back exactly, at poses
// across the stroke, with the machine's sensor offsets applied to the stroke readings.
TEST(Pipeline, StaticInverseIsExactOnAHeldLinkage) {
  Machine machine = default_model().machine();
  machine.sensors.boom_stroke_offset_mm = 3.5;
  machine.sensors.bucket_stroke_offset_mm = -2.0;
  const Model model = Model::create(machine);
  const Pipeline p(model, static_model(model), false);
  for (double lb : {1250.0, 1700.0, 2100.0})
    for (double lk : {1300.0, 1600.0})
      for (double kg : {0.0, 3436.0, 6750.0}) {
        PipelineState s = p.make_state();
        const Estimate e = p.update(held_row(model, lb, lk, kg), s);
        ASSERT_EQ(e.status, EstimateStatus::Ok);
        EXPECT_NEAR(e.payload_kg, kg, 1e-6) << lb << " " << lk;
        EXPECT_NEAR(e.features[index(Feature::BoomCylMm)], lb, 1e-9);
      }
}

// Without the offsets the same readings pose the linkage elsewhere and the estimate moves:
// the offsets are what calibration hands the estimator.
TEST(Pipeline, SensorOffsetsMatter) {
  Machine machine = default_model().machine();
  machine.sensors.boom_stroke_offset_mm = 8.0;
  machine.sensors.bucket_stroke_offset_mm = -8.0;
  const Model with = Model::create(machine);
  const Model without = default_model();
  const SensorRow r = held_row(with, 1700.0, 1500.0, 4000.0);
  const Pipeline a(with, static_model(with), false), b(without, static_model(without), false);
  PipelineState sa = a.make_state(), sb = b.make_state();
  EXPECT_NEAR(a.update(r, sa).payload_kg, 4000.0, 1e-6);
  EXPECT_GT(std::abs(b.update(r, sb).payload_kg - 4000.0), 1.0);
}

// A uniformly accelerating frame (braking while bouncing): exact with the accelerometer,
// wrong with g in its place.
TEST(Pipeline, StaticUsesTheSpecificForce) {
  const Model model = default_model();
  const Vec2 f(-2.5, 11.0);
  const SensorRow r = held_row(model, 1600.0, 1500.0, 3945.0, f);
  const Pipeline with(model, static_model(model), true), without(model, static_model(model), false);
  PipelineState s1 = with.make_state(), s2 = without.make_state();
  EXPECT_NEAR(with.update(r, s1).payload_kg, 3945.0, 1e-6);
  EXPECT_GT(std::abs(without.update(r, s2).payload_kg - 3945.0), 100.0);
}

// Equation 1 leaves the bucket cylinder out: adding that cylinder's moment about A (its
// force from the statics, along C->H at H) recovers the payload exactly. This checks the
// moment balance independently of the virtual-work inverse.
TEST(Pipeline, Eq1IsTheMomentBalanceWithoutTheBucketCylinder) {
  const Model model = default_model();
  const Pipeline p(model, make_parameter_free_model(Method::ThesisEq1, model.machine(), 0.0), false);
  for (double lb : {1300.0, 1800.0})
    for (double lk : {1350.0, 1650.0}) {
      const double kg = 3000.0;
      PipelineState s = p.make_state();
      const Estimate e = p.update(held_row(model, lb, lk, kg), s);
      ASSERT_EQ(e.status, EstimateStatus::Ok);
      PoseData<double> d;
      ASSERT_EQ(solve_pose(model.geometry(), lb, lk, d), PoseStatus::Ok);
      solve_rates(model.geometry(), lb, lk, d);
      const double bucket_N = cylinder_forces(model.machine(), d, kg).bucket_N;
      const Vec2 A = d.joints[index(Joint::A)], C = d.joints[index(Joint::C)], H = d.joints[index(Joint::H)];
      const double moment = cross<double>(H - A, (H - C).normalized() * bucket_N);
      const double correction = moment / kStandardGravity / (d.payload_cg.x() - A.x());
      EXPECT_NEAR(e.payload_kg + correction, kg, 1e-6);
      EXPECT_GT(std::abs(correction), 1.0);  // the bucket cylinder does matter
      EXPECT_NEAR(e.features[index(Feature::StaticKg)], kg, 1e-6);
    }
}

// The filters of steps 2 and 3: y[0] = x[0], then first order with a = 1 - exp(-2 pi fc dt);
// the velocity of a length ramp settles at the ramp's rate.
TEST(Pipeline, FiltersFollowTheContract) {
  const Model model = default_model();
  EstimatorModel em = static_model(model, 1.0);
  em.velocity_cutoff_hz = 2.0;
  const Pipeline p(model, em, false);
  const double a = 1.0 - std::exp(-2.0 * M_PI * 1.0 * 0.015);
  EXPECT_NEAR(p.filter_gain(), a, 1e-15);
  PipelineState s = p.make_state();
  SensorRow r = held_row(model, 1500.0, 1500.0, 0.0);
  const double head0 = r.boom_head_kPa;
  EXPECT_NEAR(p.update(r, s).features[index(Feature::BoomHeadKPa)], head0, 1e-9);
  r.boom_head_kPa = head0 + 1000.0;
  EXPECT_NEAR(p.update(r, s).features[index(Feature::BoomHeadKPa)], head0 + a * 1000.0, 1e-9);
  // A ramp of 50 mm/s in the boom stroke.
  const double pct_per_row = 100.0 * 50.0 * 0.015 / model.boom_cylinder().stroke_mm;
  Estimate e;
  for (int i = 0; i < 2000; ++i) {
    r.boom_pos_pct += pct_per_row;
    e = p.update(r, s);
  }
  EXPECT_NEAR(e.features[index(Feature::BoomVelMmps)], 50.0, 1e-6);
}

// A pose that does not assemble is a status, never a NaN.
TEST(Pipeline, UnassembledPoseIsAStatus) {
  const Model model = default_model();
  const Pipeline p(model, static_model(model), false);
  PipelineState s = p.make_state();
  SensorRow r = held_row(model, 1500.0, 1500.0, 0.0);
  r.boom_pos_pct = 900.0;
  const Estimate e = p.update(r, s);
  EXPECT_EQ(e.status, EstimateStatus::BoomDoesNotAssemble);
  EXPECT_STREQ(status_code(e.status), "boom-does-not-assemble");
}

TEST(Pipeline, RefusesAnAccelerometerFeatureWithoutTheColumns) {
  const Model model = default_model();
  EstimatorModel em;
  em.method = Method::HybridAccel;
  em.geometry_hash = geometry_hash(model.machine());
  em.features = {Feature::AccelX};
  em.input_scaling = {Range{-5, 5}};
  Layer out;
  out.weights = Eigen::MatrixXd::Ones(1, 1);
  out.biases = Eigen::VectorXd::Zero(1);
  out.activation = Activation::Linear;
  em.layers = {out};
  EXPECT_NO_THROW(Pipeline(model, em, true));
  EXPECT_THROW(Pipeline(model, em, false), std::invalid_argument);
}

}  // namespace
}  // namespace zbar::estimator
