// The fixed-point core's multi-stage input low-pass and dynamic inverse (dynamic.hpp) on the
// host: the closed form against the double pipeline's finite differences, fixed point against
// the double pipeline for dynamic and dynamic-net, the no-overflow interval argument over the
// ADC box for the dynamic table, and the parameter set's dynamic fields.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <gtest/gtest.h>

#include "firmware_test_support.hpp"
#include "zbar/estimator/pipeline.hpp"
#include "zbar/estimator_core/estimator.hpp"
#include "zbar/kinematics/dynamics.hpp"
#include "zbar/kinematics/statics.hpp"
#include "zbar/simulation/simulate.hpp"

namespace zbar::test {
namespace {

using fxcore::Params;
using firmware::ByteSpan;

constexpr double kFullScaleKg = 6750.0;
// The signed mean of fixed - double may not exceed 0.25 kg + 2e-4 x the payload: half the
// output's rounding and 1.5 x the tables' interpolation bias (test_firmware_core.cpp's
// SignedMeanDifferenceFromTheDoublePipelineIsNotABias says why).
constexpr double kMeanBoundKg = 0.25;
constexpr double kMeanBoundPerKg = 2e-4;

struct Comparison {
  double p95 = 0.0, max = 0.0;  // of |diff|
  double mean = 0.0;            // of diff, signed (test_firmware_core.cpp's bias bound)
  std::size_t rows = 0;
};
// diff signed: a - b per row.
Comparison summarize(std::vector<double> diff) {
  Comparison c;
  c.rows = diff.size();
  if (diff.empty()) return c;
  for (double& d : diff) {
    c.mean += d / double(diff.size());
    d = std::abs(d);
  }
  std::sort(diff.begin(), diff.end());
  c.p95 = diff[std::size_t(0.95 * double(diff.size() - 1))];
  c.max = diff.back();
  return c;
}

// A held-out virtual-loader run as examples/estimator/protocol.py makes it (zbar simulate-run
// SCENARIO --payload KG --seed S on the default machine), in process.
estimator::SensorLog virtual_loader_log(const std::string& scenario, double payload_kg, std::uint64_t seed) {
  const Model model = default_model();
  const simulation::Scenario sc =
      simulation::load_scenario(std::string(ZBAR_EXAMPLES_DIR) + "/runs/" + scenario + ".toml");
  simulation::SimulationOptions o;
  o.payload_kg = payload_kg;
  o.seed = seed;
  std::string csv;
  const auto& columns = simulation::log_columns();
  for (std::size_t i = 0; i < columns.size(); ++i) csv += (i ? "," : "") + columns[i];
  csv += '\n';
  char buf[40];
  simulation::simulate(model, sc, o, [&](const simulation::LogRow& r) {
    for (std::size_t i = 0; i < r.size(); ++i) {
      std::snprintf(buf, sizeof buf, i ? ",%.9g" : "%.9g", r[i]);
      csv += buf;
    }
    csv += '\n';
  });
  return estimator::parse_log(csv, scenario);
}

struct HeldOut {
  const char* scenario;
  double payload_kg;
  std::uint64_t seed;
};
// protocol.py's held-out transport-raise-lower run and its heaviest truck-loading run.
constexpr HeldOut kHeldOut[] = {{"transport-raise-lower", 3436.0, 201}, {"truck-loading", 5000.0, 260}};

// Fixed point against the double pipeline on the values the codes decode to (as
// test_firmware_core.cpp's compare), skipping nothing.
Comparison compare(const Model& model, const std::vector<std::uint8_t>& bytes, const estimator::EstimatorModel& est,
                   const estimator::SensorLog& log) {
  const Params p = firmware::read_parameter_header(bytes, "<set>");
  const firmware::CodedLog coded = firmware::to_codes(p, log);
  const firmware::LogRun run = firmware::run_on_host(bytes, coded);
  const estimator::Pipeline reference(model, est, true);
  estimator::PipelineState state = reference.make_state();
  const firmware::Transducers t = firmware::transducers_of(p);
  std::vector<double> diff;
  for (std::size_t i = 0; i < coded.codes.size(); ++i) {
    const estimator::Estimate d = reference.update(decoded_row(coded.codes[i], t), state);
    EXPECT_EQ(d.status, estimator::EstimateStatus::Ok) << "row " << i;
    EXPECT_EQ(run.estimates[i].status & (fxcore::kStatusSaturated | fxcore::kStatusCannotLift), 0) << "row " << i;
    diff.push_back(double(run.estimates[i].payload_kg) - d.payload_kg);
  }
  return summarize(diff);
}

// The closed form (kinematics/dynamics.hpp: M q'' + C q' q') in double, on the double
// pipeline's own filtered values, against its dynamic_kg (first differences of the CG
// velocities J(q_t) q'_t): the two definitions' difference alone.
Comparison analytic_against_differences(const Model& model, const estimator::SensorLog& log, double* largest_term_kg) {
  const estimator::EstimatorModel est = dynamic_model(model);
  const estimator::Pipeline pipe(model, est, true);
  estimator::PipelineState st = pipe.make_state();
  const Machine& m = model.machine();
  const CylinderSpec& boom = m.boom_cylinder;
  const double dt = est.sample_period_s;
  std::vector<double> diff;
  double q[3][2] = {};  // filtered lengths at t, t-1, t-2
  *largest_term_kg = 0.0;
  for (std::size_t i = 0; i < log.rows.size(); ++i) {
    const estimator::Estimate e = pipe.update(log.rows[i], st);
    EXPECT_EQ(e.status, estimator::EstimateStatus::Ok);
    if (e.status != estimator::EstimateStatus::Ok) return {};
    const auto& f = e.features;
    using estimator::Feature;
    using estimator::index;
    for (int k = 0; k < 2; ++k) {
      q[2][k] = q[1][k];
      q[1][k] = q[0][k];
    }
    q[0][0] = f[index(Feature::BoomCylMm)];
    q[0][1] = f[index(Feature::BucketCylMm)];
    if (i < 2) continue;
    double vel[2], acc[2];
    for (int k = 0; k < 2; ++k) {
      vel[k] = (q[0][k] - q[1][k]) / dt;
      acc[k] = (q[0][k] - 2.0 * q[1][k] + q[2][k]) / (dt * dt);
    }
    PoseData<double> d;
    if (solve_pose(model.geometry(), q[0][0], q[0][1], d) != PoseStatus::Ok) return {};
    solve_rates(model.geometry(), q[0][0], q[0][1], d);
    const auto c = boom_load_coefficients(m, d);
    BoomDynamicCoefficients dc;
    if (!boom_dynamic_coefficients(model, q[0][0], q[0][1], dc)) return {};
    const auto dyn = boom_dynamic_load(dc, vel[0], vel[1], acc[0], acc[1]);
    const Vec2 sf(f[index(Feature::AccelX)], f[index(Feature::AccelY)]);
    const double force = boom.count * (f[index(Feature::BoomHeadKPa)] / 1000.0 * boom.head_area_mm2() -
                                       f[index(Feature::BoomRodKPa)] / 1000.0 * boom.rod_side_area_mm2());
    const double analytic = (force - sf.dot(c.linkage_kg) - dyn[0]) / (sf.dot(c.payload_rate) + dyn[1]);
    diff.push_back(analytic - f[index(Feature::DynamicKg)]);
    *largest_term_kg = std::max(*largest_term_kg, std::abs(f[index(Feature::DynamicKg)] - f[index(Feature::StaticKg)]));
  }
  return summarize(diff);
}

TEST(FirmwareDynamic, ClosedFormAgreesWithTheDoublePipelinesFiniteDifferences) {
  const Model model = default_model();
  for (const HeldOut& h : kHeldOut) {
    double largest = 0.0;
    const Comparison c = analytic_against_differences(model, virtual_loader_log(h.scenario, h.payload_kg, h.seed), &largest);
    std::printf("closed form vs finite differences, %s %.0f kg seed %llu: |diff| p95 %.3f kg, max %.3f kg over %zu rows "
                "(largest |dynamic - static| %.1f kg)\n",
                h.scenario, h.payload_kg, static_cast<unsigned long long>(h.seed), c.p95, c.max, c.rows, largest);
    EXPECT_LE(c.p95, 0.0005 * kFullScaleKg) << h.scenario;
    EXPECT_LE(c.max, 0.002 * kFullScaleKg) << h.scenario;
    EXPECT_GT(largest, 100.0) << "the run moves the linkage enough for the dynamic terms to matter";
  }
}

// The jets' second derivatives against central differences of the rates.
TEST(FirmwareDynamic, DynamicCoefficientsMatchDifferencesOfTheRates) {
  const Model model = default_model();
  const Machine& m = model.machine();
  const double lb = m.boom_cylinder.retracted_mm + 0.4 * m.boom_cylinder.stroke_mm;
  const double lk = m.bucket_cylinder.retracted_mm + 0.6 * m.bucket_cylinder.stroke_mm;
  BoomDynamicCoefficients c;
  ASSERT_TRUE(boom_dynamic_coefficients(model, lb, lk, c));
  auto rates = [&](double b, double k) {
    PoseData<double> d;
    EXPECT_EQ(solve_pose(model.geometry(), b, k, d), PoseStatus::Ok);
    solve_rates(model.geometry(), b, k, d);
    return d;
  };
  const PoseData<double> d0 = rates(lb, lk);
  const double h = 1e-3;
  // payload: pay_c[0] = J_p0 . dJ_p0/dq_0 / 1000; pay_m[1] = J_p0 . J_p1 / 1000.
  const Vec2 dJ00 = (rates(lb + h, lk).payload_cg_rate[0] - rates(lb - h, lk).payload_cg_rate[0]) / (2 * h);
  EXPECT_NEAR(c.pay_c[0], d0.payload_cg_rate[0].dot(dJ00) / 1000.0, 1e-9 + 1e-5 * std::abs(c.pay_c[0]));
  EXPECT_NEAR(c.pay_m[1], d0.payload_cg_rate[0].dot(d0.payload_cg_rate[1]) / 1000.0, 1e-12);
  const Vec2 dJ01 = (rates(lb, lk + h).payload_cg_rate[0] - rates(lb, lk - h).payload_cg_rate[0]) / (2 * h);
  const Vec2 dJ10 = (rates(lb + h, lk).payload_cg_rate[1] - rates(lb - h, lk).payload_cg_rate[1]) / (2 * h);
  EXPECT_NEAR(c.pay_c[1], d0.payload_cg_rate[0].dot(dJ01 + dJ10) / 1000.0, 1e-9 + 1e-5 * std::abs(c.pay_c[1]));
}

TEST(FirmwareDynamic, DynamicWithinATenthOfAPercentOfFullScaleOfTheDoublePipeline) {
  const Model model = default_model();
  const estimator::EstimatorModel est = dynamic_model(model);
  const auto bytes = firmware::export_parameter_set(model, est, firmware::ExportOptions{});
  const Params p = firmware::read_parameter_header(bytes, "<set>");
  EXPECT_EQ(p.method, fxcore::kMethodDynamic);
  EXPECT_EQ(p.input_filter_order, 3);
  EXPECT_GT(p.dyn_offset, p.table_offset);
  EXPECT_LE(bytes.size(), firmware::parameter_set_capacity());
  for (const HeldOut& h : kHeldOut) {
    const Comparison c = compare(model, bytes, est, virtual_loader_log(h.scenario, h.payload_kg, h.seed));
    std::printf("dynamic, %s %.0f kg: |fixed - double| p95 %.2f kg, max %.2f kg, mean fixed - double %+.3f kg over %zu rows\n",
                h.scenario, h.payload_kg, c.p95, c.max, c.mean, c.rows);
    EXPECT_LE(c.p95, 0.001 * kFullScaleKg) << h.scenario;
    EXPECT_LE(c.max, 0.004 * kFullScaleKg) << h.scenario;
    EXPECT_LE(std::abs(c.mean), kMeanBoundKg + kMeanBoundPerKg * h.payload_kg) << h.scenario;
    RecordProperty(std::string("dynamic_p95_kg_") + h.scenario, std::to_string(c.p95));
  }
}

TEST(FirmwareDynamic, DynamicNetWithinATenthOfAPercentOfFullScaleOfTheDoublePipeline) {
  const Model model = default_model();
  const estimator::EstimatorModel est = dynamic_net(model);
  const auto bytes = firmware::export_parameter_set(model, est, firmware::ExportOptions{});
  const Params p = firmware::read_parameter_header(bytes, "<set>");
  EXPECT_EQ(p.method, fxcore::kMethodDynamicResidual);
  EXPECT_EQ(p.feature_id[0], fxcore::kFeatDynamic);
  for (const HeldOut& h : kHeldOut) {
    const Comparison c = compare(model, bytes, est, virtual_loader_log(h.scenario, h.payload_kg, h.seed));
    std::printf("dynamic-net (3x4x1), %s %.0f kg: |fixed - double| p95 %.2f kg, max %.2f kg, mean fixed - double %+.3f kg over %zu rows\n",
                h.scenario, h.payload_kg, c.p95, c.max, c.mean, c.rows);
    EXPECT_LE(c.p95, 0.001 * kFullScaleKg) << h.scenario;
    EXPECT_LE(std::abs(c.mean), kMeanBoundKg + kMeanBoundPerKg * h.payload_kg) << h.scenario;
    RecordProperty(std::string("dynamic_net_p95_kg_") + h.scenario, std::to_string(c.p95));
  }
}

// The weighing window on `est` (its hold_* set): the core holds the same rows as the double
// pipeline (the bucket velocity's threshold in Q12 and the release in integer kg may move a
// window's edge by a row) and stays within 0.1 % of full scale of it, on every held-out run.
void expect_window_as_the_double_pipeline(const Model& model, const estimator::EstimatorModel& est, const char* label,
                                          bool truck_loading_only = false) {
  const auto bytes = firmware::export_parameter_set(model, est, firmware::ExportOptions{});
  const Params p = firmware::read_parameter_header(bytes, "<set>");
  EXPECT_EQ(p.hold_velocity_q12, 10 * 4096);
  EXPECT_EQ(p.hold_rows, estimator::hold_window_rows(est));
  EXPECT_EQ(p.hold_release_kg, 675);
  EXPECT_EQ(p.hold_persist_rows, estimator::hold_persist_rows(est));
  EXPECT_EQ(p.hold_persist_kg, p.hold_persist_rows > 0 ? std::lround(est.hold_persist_kg) : 0);
  for (const HeldOut& h : kHeldOut) {
    if (truck_loading_only && std::string(h.scenario) != "truck-loading") continue;
    const estimator::SensorLog log = virtual_loader_log(h.scenario, h.payload_kg, h.seed);
    const Comparison c = compare(model, bytes, est, log);
    // Held rows, core and double, on the same decoded rows.
    const firmware::CodedLog coded = firmware::to_codes(p, log);
    const firmware::LogRun run = firmware::run_on_host(bytes, coded);
    const estimator::Pipeline reference(model, est, true);
    estimator::PipelineState state = reference.make_state();
    const firmware::Transducers t = firmware::transducers_of(p);
    std::size_t held_fixed = 0, held_double = 0, differ = 0;
    for (std::size_t i = 0; i < coded.codes.size(); ++i) {
      const bool f = (run.estimates[i].status & fxcore::kStatusHeld) != 0;
      const bool d = reference.update(decoded_row(coded.codes[i], t), state).held;
      held_fixed += f;
      held_double += d;
      differ += f != d;
    }
    std::printf("%s + window, %s %.0f kg: |fixed - double| p95 %.2f kg, max %.2f kg over %zu rows; "
                "held %zu (core) %zu (double), %zu rows differ\n",
                label, h.scenario, h.payload_kg, c.p95, c.max, c.rows, held_fixed, held_double, differ);
    EXPECT_LE(c.p95, 0.001 * kFullScaleKg) << label << ", " << h.scenario;
    EXPECT_LE(double(differ), 0.01 * double(coded.codes.size())) << label << ", " << h.scenario;
    if (std::string(h.scenario) == "truck-loading") EXPECT_GT(held_double, 0u) << label;
    ::testing::Test::RecordProperty(std::string(label) + "_window_p95_kg_" + h.scenario, std::to_string(c.p95));
  }
}

// As `default` carries it (10 mm/s, 1 s, release 10 % of full scale, and by persistence
// zbar train's), on dynamic-net.
TEST(FirmwareDynamic, WeighingWindowHoldsTheDoublePipelinesRowsWithinATenthOfAPercentOfFullScale) {
  const Model model = default_model();
  estimator::EstimatorModel est = dynamic_net(model);
  est.hold_bucket_mmps = 10.0;
  est.hold_after_s = 1.0;
  est.hold_release_kg = 0.1 * kFullScaleKg;
  est.hold_persist_kg = estimator::kDefaultHoldPersistFraction * kFullScaleKg;
  est.hold_persist_s = estimator::kDefaultHoldPersist_s;
  expect_window_as_the_double_pipeline(model, est, "dynamic-net");
}

// A release by persistence that fires on the held-out truck-loading run (100 kg for 0.3 s:
// the estimate's own swings inside its windows exceed it): the core still holds the double
// pipeline's rows, and fewer rows are held than without it, in both.
TEST(FirmwareDynamic, WeighingWindowReleasedByPersistenceHoldsTheDoublePipelinesRows) {
  const Model model = default_model();
  estimator::EstimatorModel est = dynamic_net(model);
  est.hold_bucket_mmps = 10.0;
  est.hold_after_s = 1.0;
  est.hold_release_kg = 0.1 * kFullScaleKg;
  est.hold_persist_kg = 100.0;
  est.hold_persist_s = 0.3;
  expect_window_as_the_double_pipeline(model, est, "dynamic-net, persist 100 kg 0.3 s", true);
  estimator::EstimatorModel without = est;
  without.hold_persist_kg = without.hold_persist_s = 0.0;
  const estimator::SensorLog log = virtual_loader_log("truck-loading", 5000.0, 260);
  std::size_t held[2][2] = {};  // [with, without][core, double]
  for (int k = 0; k < 2; ++k) {
    const estimator::EstimatorModel& m = k == 0 ? est : without;
    const auto bytes = firmware::export_parameter_set(model, m, firmware::ExportOptions{});
    const Params p = firmware::read_parameter_header(bytes, "<set>");
    const firmware::CodedLog coded = firmware::to_codes(p, log);
    const firmware::LogRun run = firmware::run_on_host(bytes, coded);
    const estimator::Pipeline reference(model, m, true);
    estimator::PipelineState state = reference.make_state();
    const firmware::Transducers t = firmware::transducers_of(p);
    for (std::size_t i = 0; i < coded.codes.size(); ++i) {
      held[k][0] += (run.estimates[i].status & fxcore::kStatusHeld) != 0;
      held[k][1] += reference.update(decoded_row(coded.codes[i], t), state).held;
    }
  }
  std::printf("held rows with / without the release by persistence: core %zu / %zu, double %zu / %zu\n", held[0][0],
              held[1][0], held[0][1], held[1][1]);
  EXPECT_LT(held[0][0], held[1][0]);
  EXPECT_LT(held[0][1], held[1][1]);
}

// The same on static, where nothing but the window reads the bucket velocity (the core
// computes it for the window alone: load()'s used_velocities_); truck-loading alone, the
// held-out run whose bucket moves.
TEST(FirmwareDynamic, WeighingWindowOnStaticHoldsTheDoublePipelinesRows) {
  const Model model = default_model();
  estimator::EstimatorModel est = firmware::static_model(model);
  est.hold_bucket_mmps = 10.0;
  est.hold_after_s = 1.0;
  est.hold_release_kg = 0.1 * kFullScaleKg;
  expect_window_as_the_double_pipeline(model, est, "static", true);  // the run whose bucket moves
}

// Step 1 alone: the static inverse behind a three-stage low-pass.
TEST(FirmwareDynamic, MultiStageInputFilterWithinATenthOfAPercentOfFullScale) {
  const Model model = default_model();
  estimator::EstimatorModel est = firmware::static_model(model, 0.45);
  est.input_filter_order = 3;
  const auto bytes = firmware::export_parameter_set(model, est, firmware::ExportOptions{});
  const Params p = firmware::read_parameter_header(bytes, "<set>");
  EXPECT_EQ(p.input_filter_order, 3);
  EXPECT_EQ(p.dyn_offset, 0u) << "no dynamic table for a static method";
  for (double payload : {0.0, 5563.0}) {
    SyntheticLogOptions o;
    o.payload_kg = payload;
    o.phase = 1.1 + payload / 1000.0;
    const Comparison c = compare(model, bytes, est, log_of(model, o));
    std::printf("static, 3-stage filter, payload %.0f kg: |fixed - double| p95 %.2f kg, max %.2f kg\n", payload, c.p95,
                c.max);
    EXPECT_LE(c.p95, 0.001 * kFullScaleKg) << "payload " << payload;
  }
  // The filter order is checked at load: 5 stages is not a set the core runs.
  estimator::EstimatorModel five = est;
  five.input_filter_order = 5;
  EXPECT_THROW(firmware::export_parameter_set(model, five, firmware::ExportOptions{}), std::invalid_argument);
}

// ---------------------------------------------------------------- no overflow in the input box

struct Interval {
  long double lo, hi;
};
long double mag(Interval a) { return std::max(std::abs(a.lo), std::abs(a.hi)); }
Interval scaled(Interval x, const fxcore::Scale& k) {
  const long double f = static_cast<long double>(k.m) / std::ldexp(1.0L, k.s);
  const long double a = x.lo * f, b = x.hi * f;
  return {std::floor(std::min(a, b)) - 1, std::ceil(std::max(a, b)) + 1};
}
Interval plus(Interval a, long double c) { return {a.lo + c, a.hi + c}; }
Interval minus(Interval a, Interval b) { return {a.lo - b.hi, a.hi - b.lo}; }
Interval add(Interval a, Interval b) { return {a.lo + b.lo, a.hi + b.hi}; }
Interval times(Interval a, Interval b) {
  const long double c[4] = {a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi};
  return {*std::min_element(c, c + 4), *std::max_element(c, c + 4)};
}
Interval shifted(Interval a, int s) {
  return {std::floor(a.lo / std::ldexp(1.0L, s)) - 1, std::ceil(a.hi / std::ldexp(1.0L, s)) + 1};
}
Interval symmetric(long double m) { return {-m, m}; }
bool fits32(Interval a) { return a.lo >= -2147483648.0L && a.hi <= 2147483647.0L; }
bool fits62(Interval a) { return mag(a) < std::ldexp(1.0L, 62); }

// Bounds every intermediate of DynamicInverse over all codes 0..4095 on every channel and
// every filter history. The filtered codes stay in [0, R], R = 4095 * 2^16 (convex
// combinations); a stage's step is a (in - y) rounded, so |d1| <= a R + 1/2 for every stage
// and |d2| = |a (d_in - d1_prev)| + 1 <= a (R + a R + 1/2) + 1 for one stage (its input steps
// by up to R), a (2 a R + 1) + 1 behind earlier stages (their steps are at most a R + 1/2).
void dynamic_bounds(const Params& p, const std::vector<std::uint8_t>& bytes, Interval static_numerator,
                    Interval static_denominator, bool& ok) {
  ok = true;
  auto check = [&](Interval v, const char* what) {
    if (!fits32(v)) {
      ADD_FAILURE() << what << " can reach [" << double(v.lo) << ", " << double(v.hi) << "]";
      ok = false;
    }
    return v;
  };
  const long double R = 4095.0L * 65536.0L;
  const long double a = p.input_a_q15 / 32768.0L;
  const long double d1 = a * R + 0.5L + 2;
  const long double d2 = (p.input_filter_order == 1 ? a * (R + a * R + 0.5L) : a * (2 * a * R + 1)) + 1 + 2;
  check(symmetric(d1), "d1");
  check(symmetric(d2), "d2");
  const Interval pair = check(shifted(times(symmetric(d1), symmetric(d1)), fxcore::kPairShift), "pair");
  const ByteSpan span{bytes.data(), bytes.size()};
  const std::uint32_t n = std::uint32_t(p.dyn_boom_axis.nodes) * p.dyn_bucket_axis.nodes;
  long double coef[fxcore::kDynEntries] = {};
  for (std::uint32_t i = 0; i < n; ++i)
    for (int q = 0; q < fxcore::kDynEntries; ++q)
      coef[q] = std::max(coef[q], std::abs(fxcore::read_i16(span, p.dyn_offset + 20 * i + 2 * q) * 32768.0L));
  Interval part[4];
  const int first[4] = {0, 2, 5, 7}, count[4] = {2, 3, 2, 3};
  for (int g = 0; g < 4; ++g) {
    Interval sum{0, 0};
    for (int i = 0; i < count[g]; ++i)
      sum = add(sum, times(symmetric(coef[first[g] + i]), (g & 1) ? pair : symmetric(d2)));
    EXPECT_TRUE(fits62(sum)) << "group " << g;
    part[g] = check(shifted(sum, fxcore::kDynShiftBase[g] + p.dyn_exp[g]), "dynamic group");
  }
  const Interval link = check(add(part[0], part[1]), "linkage_dyn");
  const Interval pay = check(add(part[2], part[3]), "payload_dyn");
  const Interval num = check(minus(static_numerator, link), "dynamic numerator");
  check(add(static_denominator, pay), "dynamic denominator");
  // The quotient is formed only for a denominator above 2^14.
  EXPECT_TRUE(fits32(symmetric(mag(num) * 65536.0L / 16384.0L))) << "dynamic_kg";
  std::printf("dynamic bounds: |d1| <= %.0f, |d2| <= %.0f (Q16 codes), |linkage_dyn| <= %.0f N, |payload_dyn| <= %.3f m/s^2\n",
              double(d1), double(d2), double(mag(link) / 16), double(mag(pay) / 65536));
}

// The static numerator F - f . linkage_kg and denominator f . payload_rate over the box (as
// test_firmware_core.cpp's static_bounds).
void static_parts(const Params& p, const std::vector<std::uint8_t>& bytes, Interval& num, Interval& den) {
  const Interval code{0, 4095.0L * 65536};
  Interval eng[8];
  for (int j = 0; j < 8; ++j) eng[j] = plus(scaled(code, p.channel[j].k), p.channel[j].offset);
  const Interval force = minus(scaled(eng[0], p.head_force), scaled(eng[1], p.rod_force));
  const ByteSpan span{bytes.data(), bytes.size()};
  Interval coef[4] = {{1e30L, -1e30L}, {1e30L, -1e30L}, {1e30L, -1e30L}, {1e30L, -1e30L}};
  const std::uint32_t n = std::uint32_t(p.boom_axis.nodes) * p.bucket_axis.nodes;
  for (std::uint32_t i = 0; i < n; ++i)
    for (int q = 0; q < 4; ++q) {
      const long double v = fxcore::read_i16(span, p.table_offset + 8 * i + 2 * q) * 32768.0L;
      coef[q] = {std::min(coef[q].lo, v), std::max(coef[q].hi, v)};
    }
  const Interval fx = eng[6], fy = eng[7];
  num = minus(force, shifted(add(times(fx, coef[0]), times(fy, coef[1])), 27 + p.linkage_exp));
  den = shifted(add(times(fx, coef[2]), times(fy, coef[3])), 15 + p.rate_exp);
}

TEST(FirmwareDynamic, NoDynamicIntermediateLeavesItsWidthAnywhereInTheAdcBox) {
  const Model model = default_model();
  const estimator::EstimatorModel sets[2] = {dynamic_model(model), dynamic_net(model)};
  for (const auto& est : sets) {
    const auto bytes = firmware::export_parameter_set(model, est, firmware::ExportOptions{});
    const Params p = firmware::read_parameter_header(bytes, "<set>");
    Interval num, den;
    static_parts(p, bytes, num, den);
    bool ok = false;
    dynamic_bounds(p, bytes, num, den, ok);
    EXPECT_TRUE(ok);
  }
}

TEST(FirmwareDynamic, ExhaustiveCornersNeverSaturateAndRailsAreReported) {
  const Model model = default_model();
  const auto bytes = firmware::export_parameter_set(model, dynamic_model(model), firmware::ExportOptions{});
  const ByteSpan span{bytes.data(), bytes.size()};
  fxcore::Estimator<ByteSpan> e;
  ASSERT_EQ(e.load(span), fxcore::kLoadOk);
  // Every corner held, and stepped to from the opposite corner and back (the differences'
  // extremes through the three stages).
  for (int mask = 0; mask < 256; ++mask) {
    std::uint16_t a[8], b[8];
    for (int j = 0; j < 8; ++j) {
      a[j] = (mask >> j) & 1 ? 4095 : 0;
      b[j] = std::uint16_t(4095 - a[j]);
    }
    e.reset();
    for (int k = 0; k < 3; ++k) e.update(b);
    for (int k = 0; k < 6; ++k) {
      const fxcore::Estimate est = e.update(k % 3 == 2 ? b : a);
      ASSERT_EQ(est.status & fxcore::kStatusSaturated, 0) << "mask " << mask << " step " << k;
      EXPECT_EQ(est.status & fxcore::kStatusRailMask, 0xFF);
    }
  }
}

TEST(FirmwareDynamic, TermsStartOnTheThirdUpdateAfterAReset) {
  const Model model = default_model();
  const auto bytes = firmware::export_parameter_set(model, dynamic_model(model), firmware::ExportOptions{});
  const ByteSpan span{bytes.data(), bytes.size()};
  fxcore::Estimator<ByteSpan> e;
  ASSERT_EQ(e.load(span), fxcore::kLoadOk);
  std::uint16_t codes[8] = {2400, 400, 1000, 300, 1000, 2048, 2048, 2560};
  for (int i = 0; i < 4; ++i) {
    codes[4] = std::uint16_t(1000 + 200 * i * i);  // accelerating boom
    const fxcore::Estimate est = e.update(codes);
    EXPECT_EQ(est.status & fxcore::kStatusSaturated, 0);
    if (i < 2)
      EXPECT_EQ(e.dynamic_trace().link_q4, 0) << "update " << i;
    else
      EXPECT_NE(e.dynamic_trace().link_q4, 0) << "update " << i;
    // Before the terms, dynamic_kg is the static quotient (which a dynamic set does not form
    // itself: formed here from the trace's numerator and denominator).
    fxcore::Saturation sat{false};
    if (i < 2)
      EXPECT_EQ(e.trace().dynamic_q4,
                fxcore::divide_shifted(e.trace().numerator_q4, e.trace().denominator_q16, fxcore::kAccelFrac, sat))
          << "update " << i;
    EXPECT_EQ(e.trace().static_q4, 0);
  }
}

// A set of a method without a network reads no feature: a thesis-eq1 or dynamic set whose
// feature_count says 200 (its CRC made good) runs exactly as the set as written (the channel
// selection once read feature_id[] that far for thesis-eq1).
TEST(FirmwareDynamic, AFeatureCountOfAMethodWithoutANetworkIsNotRead) {
  const Model model = default_model();
  for (int set = 0; set < 2; ++set) {
    const auto bytes = set == 0 ? firmware::export_parameter_set(model, firmware::eq1_model(model), firmware::ExportOptions{})
                                : firmware::export_parameter_set(model, dynamic_model(model), firmware::ExportOptions{});
    Params p = firmware::read_parameter_header(bytes, "<set>");
    auto damaged = bytes;
    p.feature_count = 200;
    rewrite_header(damaged, p);
    const ByteSpan a{bytes.data(), bytes.size()}, b{damaged.data(), damaged.size()};
    fxcore::Estimator<ByteSpan> ea, eb;
    ASSERT_EQ(ea.load(a), fxcore::kLoadOk);
    ASSERT_EQ(eb.load(b), fxcore::kLoadOk);
    std::uint16_t codes[8] = {2400, 400, 1000, 300, 1000, 2048, 2048, 2560};
    for (int i = 0; i < 5; ++i) {
      codes[4] = std::uint16_t(1000 + 150 * i);
      const fxcore::Estimate x = ea.update(codes), y = eb.update(codes);
      EXPECT_EQ(x.payload_kg, y.payload_kg) << "set " << set << " update " << i;
      EXPECT_EQ(x.status, y.status) << "set " << set << " update " << i;
    }
  }
}

}  // namespace
}  // namespace zbar::test
