#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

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

// The dynamic inverse against a power balance computed from positions alone: the boom
// swinging (L = L0 + A sin wt, bucket cylinder held), the boom force that drives it is
// (dKE/dt + dPE/dt) / dL/dt, the bodies' and the payload's velocities by central differences
// of their posed CG positions (no rates, no pipeline). Unfiltered rows every 3 ms (the
// pipeline's differences lag by about one row: at 15 ms that alone is 3 % of this violent
// swing's 2000 kg of dynamic load; at 3 ms 0.6 %): the dynamic estimate is within 1 % of the payload
// where the boom moves fast, the static one is thousands of kg off.
TEST(Pipeline, DynamicInverseMatchesThePowerBalanceOfASwingingBoom) {
  const Model model = default_model();
  const Machine& m = model.machine();
  const double kg = 3436.0, L0 = 1700.0, A = 150.0, w = 2.5, bucket = 1500.0;
  const Body bodies[4] = {Body::Boom, Body::BellCrank, Body::BucketLink, Body::Bucket};
  auto boom_at = [&](double t) { return L0 + A * std::sin(w * t); };
  // CG positions (m) of the four bodies and the payload at time t.
  auto positions = [&](double t) {
    PoseData<double> d;
    if (solve_pose(model.geometry(), boom_at(t), bucket, d) != PoseStatus::Ok) throw std::logic_error("pose");
    std::array<Vec2, 5> p;
    for (int k = 0; k < 4; ++k) p[static_cast<std::size_t>(k)] = d.cg[index(bodies[k])] / 1000.0;
    p[4] = d.payload_cg / 1000.0;
    return p;
  };
  std::array<double, 5> mass{};
  for (int k = 0; k < 4; ++k) mass[static_cast<std::size_t>(k)] = m.bodies[index(bodies[k])].mass_kg;
  mass[4] = kg;
  auto energy = [&](double t, bool kinetic) {
    const double h = 1e-5;
    const auto a = positions(t - h), b = positions(t + h), c = positions(t);
    double e = 0.0;
    for (std::size_t k = 0; k < 5; ++k)
      e += kinetic ? 0.5 * mass[k] * ((b[k] - a[k]) / (2 * h)).squaredNorm() : mass[k] * kStandardGravity * c[k].y();
    return e;
  };
  auto boom_force_N = [&](double t) {
    const double h = 1e-4;
    const double power = (energy(t + h, true) - energy(t - h, true) + energy(t + h, false) - energy(t - h, false)) / (2 * h);
    const double rate_mps = A * w * std::cos(w * t) / 1000.0;
    return power / rate_mps;  // W / (m/s) = N
  };
  const double dt = 0.003;
  EstimatorModel dyn = make_parameter_free_model(Method::Dynamic, m, 0.0, dt);
  dyn.input_filter_order = 1;
  const Pipeline pd(model, dyn, false), ps(model, make_parameter_free_model(Method::Static, m, 0.0, dt), false);
  PipelineState sd = pd.make_state(), ss = ps.make_state();
  const CylinderSpec& b = model.boom_cylinder();
  int checked = 0;
  double worst_static = 0.0;
  for (int n = 0; n < 2000; ++n) {
    const double t = dt * n;
    SensorRow r = held_row(model, boom_at(t), bucket, 0.0);
    r.boom_rod_kPa = 0.0;
    r.boom_head_kPa = 1000.0 * boom_force_N(t) / b.count / b.head_area_mm2();
    const Estimate ed = pd.update(r, sd), es = ps.update(r, ss);
    if (n < 3 || std::abs(std::cos(w * t)) < 0.5) continue;
    ASSERT_EQ(ed.status, EstimateStatus::Ok);
    EXPECT_NEAR(ed.payload_kg, kg, 0.01 * kg) << "t " << t << " static " << es.payload_kg;
    worst_static = std::max(worst_static, std::abs(es.payload_kg - kg));
    ++checked;
  }
  EXPECT_GT(checked, 1000);
  EXPECT_GT(worst_static, 0.3 * kg);
}

// A held linkage: no accelerations, so the dynamic inverse is the static one, through any
// number of filter stages.
TEST(Pipeline, DynamicEqualsStaticOnAHeldLinkage) {
  const Model model = default_model();
  const EstimatorModel dyn = make_parameter_free_model(Method::Dynamic, model.machine(), 0.45);
  EXPECT_EQ(dyn.input_filter_order, 3);
  const Pipeline p(model, dyn, true);
  PipelineState s = p.make_state();
  const SensorRow r = held_row(model, 1600.0, 1500.0, 3945.0, Vec2(-1.5, 10.5));
  for (int n = 0; n < 20; ++n) {
    const Estimate e = p.update(r, s);
    ASSERT_EQ(e.status, EstimateStatus::Ok);
    EXPECT_NEAR(e.payload_kg, 3945.0, 1e-6);
    EXPECT_NEAR(e.features[index(Feature::DynamicKg)], e.features[index(Feature::StaticKg)], 1e-6);
  }
}

// Stages in series: a unit step through three first-order stages is 1 - (1 + x + x^2/2) e^-x
// after n rows, x = n * -ln(1 - a) (the discrete stages are exact exponentials per row).
TEST(Pipeline, MultiStageInputLowPassFollowsAStepLikeTheCascade) {
  const Model model = default_model();
  EstimatorModel dyn = make_parameter_free_model(Method::Dynamic, model.machine(), 0.45);
  const Pipeline p(model, dyn, true);
  PipelineState s = p.make_state();
  SensorRow r = held_row(model, 1600.0, 1500.0, 0.0);
  p.update(r, s);
  r.accel_x_mps2 = 1.0;
  const double a = p.filter_gain();
  double y = 0.0;
  for (int n = 1; n <= 200; ++n) y = p.update(r, s).features[index(Feature::AccelX)];
  // Three stages of y[n] = y[n-1] + a (x - y[n-1]) on a step: the output after N steps.
  double s1 = 0, s2 = 0, s3 = 0;
  for (int n = 1; n <= 200; ++n) {
    s1 += a * (1.0 - s1);
    s2 += a * (s1 - s2);
    s3 += a * (s2 - s3);
  }
  EXPECT_NEAR(y, s3, 1e-12);
  // 200 rows = 3 s: the step is followed to within 1 %.
  EXPECT_GT(y, 0.99);
}

// boom_last_dir latches the sign of the last boom motion beyond 5 mm/s and holds it while
// the boom is still: 0 before any motion, +1 after a raise, -1 after a lowering.
TEST(Pipeline, BoomLastDirLatchesTheLastMotion) {
  const Model model = default_model();
  EstimatorModel em = make_parameter_free_model(Method::Static, model.machine(), 0.0);
  em.velocity_cutoff_hz = 2.0;
  const Pipeline p(model, em, false);
  PipelineState s = p.make_state();
  SensorRow r = held_row(model, 1500.0, 1500.0, 0.0);
  const double pct_per_row = 100.0 * 50.0 * 0.015 / model.boom_cylinder().stroke_mm;
  auto dir = [&] { return p.update(r, s).features[index(Feature::BoomLastDir)]; };
  for (int i = 0; i < 100; ++i) EXPECT_EQ(dir(), 0.0);
  for (int i = 0; i < 100; ++i) r.boom_pos_pct += pct_per_row, dir();
  EXPECT_EQ(dir(), 1.0);
  for (int i = 0; i < 500; ++i) dir();
  EXPECT_EQ(dir(), 1.0);  // still, the latch holds
  for (int i = 0; i < 100; ++i) r.boom_pos_pct -= pct_per_row, dir();
  EXPECT_EQ(dir(), -1.0);
  for (int i = 0; i < 500; ++i) dir();
  EXPECT_EQ(dir(), -1.0);
  EXPECT_EQ(boom_last_direction(0.0, 4.9), 0.0);
  EXPECT_EQ(boom_last_direction(-1.0, 5.1), 1.0);
}

// With a gate at rest the residual's correction vanishes on a still boom (the output is the
// base alone) and is whole on a fast-moving one.
TEST(Pipeline, RestGateLeavesTheBaseAtRest) {
  const Model model = default_model();
  EstimatorModel em;
  em.method = Method::Default;
  em.geometry_hash = geometry_hash(model.machine());
  em.velocity_cutoff_hz = 2.0;
  em.residual = true;
  em.features = {Feature::StaticKg, Feature::BoomVelMmps};
  em.input_scaling = {Range{-500, 7000}, Range{-200, 200}};
  em.output_scaling = Range{-300, 300};
  Layer out;
  out.weights = Eigen::MatrixXd::Zero(1, 2);
  out.biases = Eigen::VectorXd::Constant(1, 0.5);  // the network: +150 kg everywhere
  out.activation = Activation::Linear;
  em.layers = {out};
  em.rest_gate_mmps = 10.0;
  const Pipeline p(model, em, false);
  PipelineState s = p.make_state();
  SensorRow r = held_row(model, 1500.0, 1500.0, 1000.0);
  Estimate e = p.update(r, s);
  EXPECT_NEAR(e.payload_kg, e.features[index(Feature::StaticKg)], 1e-9);
  const double pct_per_row = 100.0 * 100.0 * 0.015 / model.boom_cylinder().stroke_mm;
  for (int i = 0; i < 150; ++i) r.boom_pos_pct += pct_per_row, e = p.update(r, s);
  ASSERT_EQ(e.status, EstimateStatus::Ok);
  const double v = e.features[index(Feature::BoomVelMmps)];
  EXPECT_NEAR(v, 100.0, 1e-3);
  EXPECT_NEAR(e.payload_kg - e.features[index(Feature::StaticKg)], 150.0 * v * v / (v * v + 100.0), 1e-6);
  EXPECT_NEAR(rest_gate(10.0, 10.0), 0.5, 1e-15);
  EXPECT_NEAR(rest_gate(0.0, 5.0, 0.5, 0.5), 0.5, 1e-15);   // the accelerometer's term alone
  EXPECT_NEAR(rest_gate(5.0, 5.0, 0.5, 0.5), 2.0 / 3.0, 1e-15);
  EXPECT_NEAR(rest_gate(0.0, 5.0, 0.5, 0.0), 0.0, 1e-15);   // a0 = 0: not read
}

// accel_activity_mps2 is 0 on a steady accelerometer and follows |raw - filtered| when it
// shakes; a gate that reads it refuses a log without the accelerometer.
TEST(Pipeline, AccelActivityFollowsTheShaking) {
  const Model model = default_model();
  EstimatorModel em = make_parameter_free_model(Method::Static, model.machine(), 0.45);
  const Pipeline p(model, em, true);
  PipelineState s = p.make_state();
  SensorRow r = held_row(model, 1500.0, 1500.0, 0.0);
  r.accel_x_mps2 = 0.0;
  r.accel_y_mps2 = 9.80665;
  Estimate e;
  for (int i = 0; i < 200; ++i) e = p.update(r, s);
  EXPECT_NEAR(e.features[index(Feature::AccelActivity)], 0.0, 1e-12);
  for (int i = 0; i < 2000; ++i) {
    r.accel_y_mps2 = 9.80665 + (i % 2 ? 1.0 : -1.0);  // +-1 m/s^2 at the row rate, far above the filter
    e = p.update(r, s);
  }
  EXPECT_NEAR(e.features[index(Feature::AccelActivity)], 1.0, 0.05);
  EstimatorModel gated = em;
  gated.method = Method::Default;
  gated.residual = true;
  gated.features = {Feature::StaticKg};
  gated.input_scaling = {Range{0, 1000}};
  gated.output_scaling = Range{-1, 1};
  Layer out;
  out.weights = Eigen::MatrixXd::Zero(1, 1);
  out.biases = Eigen::VectorXd::Zero(1);
  out.activation = Activation::Linear;
  gated.layers = {out};
  gated.rest_gate_mmps = 5.0;
  gated.rest_gate_accel_mps2 = 0.5;
  EXPECT_THROW(Pipeline(model, gated, false), std::invalid_argument);
  EXPECT_NO_THROW(Pipeline(model, gated, true));
}

// The weighing window's tests: static with a 2 Hz velocity filter, V 10 mm/s, T 0.3 s (20 rows
// of 0.015 s) and the release D (0: never); the bucket's stroke step of 50 mm/s a row.
EstimatorModel window_model(const Model& model, double release_kg) {
  EstimatorModel em = make_parameter_free_model(Method::Static, model.machine(), 0.0);
  em.velocity_cutoff_hz = 2.0;
  em.hold_bucket_mmps = 10.0;
  em.hold_after_s = 0.3;
  em.hold_release_kg = release_kg;
  return em;
}
double bucket_pct_per_row_at_50mmps(const Model& model) {
  return 100.0 * 50.0 * 0.015 / model.bucket_cylinder().stroke_mm;
}

// The weighing window on the bucket: while the bucket cylinder moves faster than the hold's
// speed, and for hold_after_s after it stops, the output is the last estimate from before
// (flagged held); outside the window it is the row's own.
TEST(Pipeline, BucketHoldKeepsTheLastEstimateWhileTheBucketMoves) {
  const Model model = default_model();
  const EstimatorModel em = window_model(model, 0.0);
  const Pipeline p(model, em, false);
  PipelineState s = p.make_state();
  SensorRow r = held_row(model, 1500.0, 1500.0, 2000.0);
  Estimate e;
  for (int i = 0; i < 50; ++i) e = p.update(r, s);
  ASSERT_FALSE(e.held);
  EXPECT_NEAR(e.payload_kg, 2000.0, 1e-6);
  // The bucket curls at 50 mm/s; once the window is open the boom pressures change: held at
  // the estimate from before the window.
  const SensorRow other = held_row(model, 1500.0, 1500.0, 3000.0);
  const double pct_per_row = bucket_pct_per_row_at_50mmps(model);
  int held = 0;
  double last_free = e.payload_kg;
  for (int i = 0; i < 100; ++i) {
    r.bucket_pos_pct += pct_per_row;
    if (i == 10) r.boom_head_kPa = other.boom_head_kPa, r.boom_rod_kPa = other.boom_rod_kPa;
    e = p.update(r, s);
    if (i == 9) {
      ASSERT_TRUE(e.held);
    }
    if (e.held) {
      ++held;
      EXPECT_EQ(e.payload_kg, last_free);
    } else {
      last_free = e.payload_kg;
    }
  }
  EXPECT_NEAR(last_free, 2000.0, 5.0);  // the bucket's pose moved a little before the window opened
  EXPECT_GE(held, 95);  // all but the rows the velocity filter takes to pass 10 mm/s
  // Still again: held for hold_after_s once the filtered velocity is below the speed, then free.
  int still_held = 0;
  for (int i = 0; i < 100; ++i) {
    e = p.update(r, s);
    still_held += e.held ? 1 : 0;
  }
  EXPECT_GT(still_held, 20);
  EXPECT_LT(still_held, 60);
  EXPECT_FALSE(e.held);
  EXPECT_GT(std::abs(e.payload_kg - 2000.0), 100.0);  // the row's own estimate again
}

// With hold_release_kg a change of load inside the window (here 2000 -> 3000 kg while the
// bucket moves) releases it: from the first row whose own estimate is more than that away
// from the held one, every row of the window gives its own estimate; the next window holds
// again.
TEST(Pipeline, BucketHoldIsReleasedByAChangeOfLoad) {
  const Model model = default_model();
  const EstimatorModel em = window_model(model, 500.0);
  const Pipeline p(model, em, false);
  PipelineState s = p.make_state();
  SensorRow r = held_row(model, 1500.0, 1500.0, 2000.0);
  Estimate e;
  for (int i = 0; i < 50; ++i) e = p.update(r, s);
  const SensorRow other = held_row(model, 1500.0, 1500.0, 3000.0);
  const double pct_per_row = bucket_pct_per_row_at_50mmps(model);
  for (int i = 0; i < 100; ++i) {
    r.bucket_pos_pct += pct_per_row;
    if (i == 10) r.boom_head_kPa = other.boom_head_kPa, r.boom_rod_kPa = other.boom_rod_kPa;
    e = p.update(r, s);
    if (i == 9) {
      EXPECT_TRUE(e.held);
    }
    if (i >= 10) {
      EXPECT_FALSE(e.held) << i;
    }
  }
  EXPECT_GT(e.payload_kg, 2600.0);  // the row's own estimate (the pressures of 3000 kg at the pose before the curl)
  for (int i = 0; i < 100; ++i) e = p.update(r, s);  // the window closes
  EXPECT_FALSE(e.held);
  r.bucket_pos_pct -= 20 * pct_per_row;  // a second motion: a new window, held again
  for (int i = 0; i < 20; ++i) r.bucket_pos_pct += pct_per_row, e = p.update(r, s);
  EXPECT_TRUE(e.held);
}

// The release by persistence: a change of load smaller than hold_release_kg inside the window
// (2000 -> 2300 kg, release 500 kg) whose rows stay more than hold_persist_kg (150 kg) above
// the held estimate for hold_persist_s (0.15 s, 10 rows) releases the window on the tenth such
// row; a departure as large that lasts fewer rows (here 6, then back) does not, nor does one
// that swings from one side to the other.
TEST(Pipeline, BucketHoldIsReleasedByAPersistentSmallChange) {
  const Model model = default_model();
  EstimatorModel em = window_model(model, 500.0);
  em.hold_persist_kg = 150.0;
  em.hold_persist_s = 0.15;
  ASSERT_EQ(hold_persist_rows(em), 10);
  const Pipeline p(model, em, false);
  const SensorRow at_2000 = held_row(model, 1500.0, 1500.0, 2000.0);
  const SensorRow at_2300 = held_row(model, 1500.0, 1500.0, 2300.0);
  const SensorRow at_1700 = held_row(model, 1500.0, 1500.0, 1700.0);
  const double pct_per_row = bucket_pct_per_row_at_50mmps(model);
  const auto with_load = [](SensorRow r, const SensorRow& load) {
    r.boom_head_kPa = load.boom_head_kPa;
    r.boom_rod_kPa = load.boom_rod_kPa;
    return r;
  };
  // Persistent: released on the tenth row beyond 150 kg (no input filter: the step is there at once).
  {
    PipelineState s = p.make_state();
    SensorRow r = at_2000;
    Estimate e;
    for (int i = 0; i < 50; ++i) e = p.update(r, s);
    const double before = e.payload_kg;
    int first_free = -1;
    for (int i = 0; i < 100; ++i) {
      r.bucket_pos_pct += pct_per_row;
      if (i == 10) r = with_load(r, at_2300);
      e = p.update(r, s);
      if (i == 9) {
        ASSERT_TRUE(e.held);
      }
      if (!e.held && first_free < 0 && i >= 10) first_free = i;
      if (i >= 10 && first_free >= 0) {
        EXPECT_FALSE(e.held) << i;  // the rest of the window is released
      }
    }
    EXPECT_EQ(first_free, 19);  // rows 10 to 18 held, the tenth (19) gives its own
    EXPECT_GT(e.payload_kg, before + 200.0);
  }
  // Short: 6 rows beyond 150 kg, then back to 2000 kg: held throughout.
  {
    PipelineState s = p.make_state();
    SensorRow r = at_2000;
    Estimate e;
    for (int i = 0; i < 50; ++i) e = p.update(r, s);
    const double before = e.payload_kg;
    for (int i = 0; i < 100; ++i) {
      r.bucket_pos_pct += pct_per_row;
      r = with_load(r, i >= 10 && i < 16 ? at_2300 : at_2000);
      e = p.update(r, s);
      if (i >= 10) {
        ASSERT_TRUE(e.held) << i;
        EXPECT_NEAR(e.payload_kg, before, 5.0) << i;
      }
    }
  }
  // Swinging: 6 rows above, 6 below, repeated: each side's run restarts, never 10.
  {
    PipelineState s = p.make_state();
    SensorRow r = at_2000;
    Estimate e;
    for (int i = 0; i < 50; ++i) e = p.update(r, s);
    for (int i = 0; i < 100; ++i) {
      r.bucket_pos_pct += pct_per_row;
      r = with_load(r, i < 10 ? at_2000 : (i / 6) % 2 ? at_2300 : at_1700);
      e = p.update(r, s);
      if (i >= 10) {
        ASSERT_TRUE(e.held) << i;
      }
    }
  }
  // The run beyond d starts again in every window: a window released by a large change
  // (2700 kg) after 6 rows above d keeps no count into the next window (whose first row in
  // the window could otherwise continue it), and the next window's persistent change is
  // released on its own tenth row.
  {
    PipelineState s = p.make_state();
    SensorRow r = at_2000;
    Estimate e;
    for (int i = 0; i < 50; ++i) e = p.update(r, s);
    const SensorRow at_2700 = held_row(model, 1500.0, 1500.0, 2700.0);
    for (int i = 0; i < 20; ++i) {
      r.bucket_pos_pct += pct_per_row;
      r = with_load(r, i < 10 ? at_2000 : i < 16 ? at_2300 : at_2700);
      e = p.update(r, s);
      if (i >= 9) {
        ASSERT_EQ(e.held, i < 16) << i;  // released by the large change on row 16
      }
    }
    EXPECT_EQ(s.persist_side, 1);  // the released window's count stays as it was ...
    EXPECT_EQ(s.persist_rows, 6);
    r = with_load(r, at_2000);
    for (int i = 0; i < 100; ++i) e = p.update(r, s);  // the bucket still: the window closes
    ASSERT_FALSE(e.held);
    EXPECT_EQ(s.persist_side, 0);  // ... until the window closes
    EXPECT_EQ(s.persist_rows, 0);
    int first_free = -1;
    for (int i = 0; i < 40 && first_free < 0; ++i) {
      r.bucket_pos_pct += pct_per_row;
      r = with_load(r, i < 10 ? at_2000 : at_2300);
      e = p.update(r, s);
      if (i == 9) {
        ASSERT_TRUE(e.held);
      }
      if (i >= 10 && !e.held) first_free = i;
    }
    EXPECT_EQ(first_free, 19);
  }
  // Off (hold_persist_s 0): the persistent change is held to the end, as without it.
  EstimatorModel off = em;
  off.hold_persist_s = 0.0;
  EXPECT_EQ(hold_persist_rows(off), 0);
  {
    const Pipeline q(model, off, false);
    PipelineState s = q.make_state();
    SensorRow r = at_2000;
    Estimate e;
    for (int i = 0; i < 50; ++i) e = q.update(r, s);
    for (int i = 0; i < 100; ++i) {
      r.bucket_pos_pct += pct_per_row;
      r = with_load(r, i < 10 ? at_2000 : at_2300);
      e = q.update(r, s);
      if (i >= 9) {
        ASSERT_TRUE(e.held) << i;
      }
    }
  }
}

// A change of load smaller than hold_release_kg inside the window (2000 -> 2300 kg, release
// 500 kg) is not followed: every row of the window is held at the estimate from before, until
// the window closes (the cost of the release's threshold: README, "A change of load below the
// release").
TEST(Pipeline, BucketHoldHoldsAChangeOfLoadBelowTheRelease) {
  const Model model = default_model();
  const EstimatorModel em = window_model(model, 500.0);
  const Pipeline p(model, em, false);
  PipelineState s = p.make_state();
  SensorRow r = held_row(model, 1500.0, 1500.0, 2000.0);
  Estimate e;
  for (int i = 0; i < 50; ++i) e = p.update(r, s);
  const double before = e.payload_kg;
  const SensorRow other = held_row(model, 1500.0, 1500.0, 2300.0);
  const double pct_per_row = bucket_pct_per_row_at_50mmps(model);
  for (int i = 0; i < 100; ++i) {
    r.bucket_pos_pct += pct_per_row;
    if (i == 10) r.boom_head_kPa = other.boom_head_kPa, r.boom_rod_kPa = other.boom_rod_kPa;
    e = p.update(r, s);
    if (i >= 10) {
      ASSERT_TRUE(e.held) << i;
      EXPECT_NEAR(e.payload_kg, before, 5.0) << i;
    }
  }
  int held_after_stop = 0;
  for (int i = 0; i < 100; ++i) {
    e = p.update(r, s);
    held_after_stop += e.held ? 1 : 0;
  }
  EXPECT_GT(held_after_stop, 0);
  EXPECT_FALSE(e.held);
  EXPECT_GT(e.payload_kg, before + 200.0);  // followed once the window has closed
}

}  // namespace
}  // namespace zbar::estimator
