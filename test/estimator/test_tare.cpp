#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "synthetic_log.hpp"
#include "zbar/estimator/evaluate.hpp"
#include "zbar/estimator/tare.hpp"
#include "zbar/kinematics/machine_file.hpp"

namespace zbar::estimator {
namespace {

// A held linkage read through transducers with offsets (head +200 kPa, rod -150 kPa),
// boom at `boom_mm`, optionally swinging (amplitude in mm) to make the hold a bad one.
// head_gain: the boom head transducer's gain error (1: none), applied before the offsets.
SensorLog offset_log(const Model& model, double payload_kg, double boom_mm, double swing_mm = 0.0,
                     double head_gain = 1.0) {
  std::string csv =
      "time_s,boom_rod_kPa,boom_head_kPa,boom_pos_pct,bucket_rod_kPa,bucket_head_kPa,bucket_pos_pct,accel_x_mps2,"
      "accel_y_mps2\n";
  char line[256];
  for (int i = 0; i < 1000; ++i) {
    const double t = i * 0.015;
    const SensorRow r = zbar::test::held_row(model, boom_mm + swing_mm * std::sin(t), 1500.0, payload_kg);
    std::snprintf(line, sizeof line, "%.3f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", t, r.boom_rod_kPa - 150.0,
                  head_gain * r.boom_head_kPa + 200.0, r.boom_pos_pct, r.bucket_rod_kPa, r.bucket_head_kPa, r.bucket_pos_pct,
                  r.accel_x_mps2, r.accel_y_mps2);
    csv += line;
  }
  return parse_log(csv, "offsets.csv");
}

// The tare measures the boom force the offsets add, and with it the estimate at another
// pose and payload is exact again; without it, it is not.
TEST(Tare, MeasuresTheOffsetsForceAndTheEstimateIsExactAgain) {
  const Model model = default_model();
  const CylinderSpec& b = model.boom_cylinder();
  const double expected_N = b.count * (0.200 * b.head_area_mm2() + 0.150 * b.rod_side_area_mm2());
  const Tare t = measure_tare(model, offset_log(model, 0.0, 1350.0), TareOptions{});
  EXPECT_NEAR(t.boom_force_offset_N, expected_N, 1e-6 * expected_N);
  EXPECT_GT(t.rows, 600u);
  EXPECT_GT(t.payload_kg_equivalent, 10.0);
  const SensorLog work = offset_log(model, 3436.0, 1800.0);
  for (Method m : {Method::Static, Method::Dynamic}) {
    const EstimatorModel em = make_parameter_free_model(m, model.machine(), default_input_cutoff_hz(m));
    const auto tared = run_pipeline(Pipeline(model, em, true, t.boom_force_offset_N), work);
    const auto raw = run_pipeline(Pipeline(model, em, true), work);
    EXPECT_NEAR(tared.back().payload_kg, 3436.0, 1e-3) << name(m);
    EXPECT_GT(std::abs(raw.back().payload_kg - 3436.0), 10.0) << name(m);
  }
  // The document carries the offset and the design.
  const auto j = to_json(t);
  EXPECT_EQ(j["format"], std::string(kTareFormat));
  EXPECT_EQ(j["machine"]["geometry_hash"], geometry_hash(model.machine()));
}

// The span: with a 2 % gain error on the boom head transducer besides the offsets, the tare
// alone leaves a payload-proportional error; the tare with a span on a known 3000 kg (at
// another pose than the work) brings the estimate of 5000 kg back to within 0.5 kg, and
// the document says so in its own format.
TEST(Tare, SpanWithAKnownWeightMeasuresTheGain) {
  const Model model = default_model();
  const double gain = 1.02;
  const SensorLog empty = offset_log(model, 0.0, 1350.0, 0.0, gain);
  const SensorLog known = offset_log(model, 3000.0, 1400.0, 0.0, gain);
  const Tare tare_only = measure_tare(model, empty, TareOptions{});
  const Tare span = measure_span(model, empty, TareOptions{}, known, TareOptions{}, 3000.0);
  EXPECT_TRUE(span.has_span);
  EXPECT_NEAR(span.span_payload_kg_before, 3000.0 * gain, 0.06 * 3000.0);
  EXPECT_GT(std::abs(span.span_payload_kg_before - 3000.0), 30.0);
  // The head carries nearly all the boom force of a held boom: the lumped gain is near its.
  EXPECT_NEAR(span.boom_force_gain, gain, 0.003);
  const SensorLog work = offset_log(model, 5000.0, 1800.0, 0.0, gain);
  for (Method m : {Method::Static, Method::Dynamic}) {
    const EstimatorModel em = make_parameter_free_model(m, model.machine(), default_input_cutoff_hz(m));
    const auto spanned = run_pipeline(Pipeline(model, em, true, span.boom_force_offset_N, span.boom_force_gain), work);
    const auto tared = run_pipeline(Pipeline(model, em, true, tare_only.boom_force_offset_N), work);
    EXPECT_NEAR(spanned.back().payload_kg, 5000.0, 0.5) << name(m);
    EXPECT_GT(std::abs(tared.back().payload_kg - 5000.0), 50.0) << name(m);
  }
  const auto j = to_json_document(span);
  EXPECT_EQ(j["format"], std::string(kSpanTareFormat));
  EXPECT_EQ(j["boom_force_gain"], span.boom_force_gain);
  EXPECT_EQ(j["span"]["known_payload_kg"], 3000.0);
  EXPECT_EQ(to_json_document(tare_only)["format"], std::string(kTareFormat));
}

// A wrong weight (the loaded hold is empty, or the weight is off by half) is refused with
// the log's name, not turned into a gain.
TEST(Tare, SpanRefusesAWeightTheHoldsDoNotShow) {
  const Model model = default_model();
  const SensorLog empty = offset_log(model, 0.0, 1350.0);
  try {
    measure_span(model, empty, TareOptions{}, offset_log(model, 1500.0, 1350.0), TareOptions{}, 3000.0);
    FAIL() << "a span with half the weight it claims was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("offsets.csv"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("gain"), std::string::npos) << e.what();
  }
  EXPECT_THROW(measure_span(model, empty, TareOptions{}, empty, TareOptions{}, 3000.0), std::invalid_argument);
  EXPECT_THROW(measure_span(model, empty, TareOptions{}, empty, TareOptions{}, 0.0), std::invalid_argument);
}

TEST(Tare, RefusesAHoldWhereTheBoomMoves) {
  const Model model = default_model();
  try {
    measure_tare(model, offset_log(model, 0.0, 1500.0, 80.0), TareOptions{});
    FAIL() << "a swinging boom was accepted as a hold";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("offsets.csv:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("boom moves"), std::string::npos) << e.what();
  }
  TareOptions late;
  late.from_s = 100.0;
  EXPECT_THROW(measure_tare(model, offset_log(model, 0.0, 1500.0), late), std::invalid_argument);
}

// A log of a machine that drives with its boom held (the accelerometer swinging by about
// 1 m/s^2, as driving over rough ground does) is no parked hold: refused, naming the log.
TEST(Tare, RefusesAHoldWhereTheMachineDrives) {
  const Model model = default_model();
  SensorLog log = offset_log(model, 0.0, 1500.0);
  EXPECT_NO_THROW(measure_tare(model, log, TareOptions{}));
  for (std::size_t i = 0; i < log.size(); ++i) log.rows[i].accel_x_mps2 += 1.4 * std::sin(2.0 * log.time_s[i]);
  try {
    measure_tare(model, log, TareOptions{});
    FAIL() << "a driving machine was accepted as a parked hold";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("offsets.csv:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("accel_x_mps2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("parked"), std::string::npos) << e.what();
  }
  TareOptions bad;
  bad.max_accel_std_mps2 = 0.0;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("max_accel_std_mps2"), std::string::npos) << why;
}

}  // namespace
}  // namespace zbar::estimator
