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
SensorLog offset_log(const Model& model, double payload_kg, double boom_mm, double swing_mm = 0.0) {
  std::string csv =
      "time_s,boom_rod_kPa,boom_head_kPa,boom_pos_pct,bucket_rod_kPa,bucket_head_kPa,bucket_pos_pct,accel_x_mps2,"
      "accel_y_mps2\n";
  char line[256];
  for (int i = 0; i < 1000; ++i) {
    const double t = i * 0.015;
    const SensorRow r = zbar::test::held_row(model, boom_mm + swing_mm * std::sin(t), 1500.0, payload_kg);
    std::snprintf(line, sizeof line, "%.3f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", t, r.boom_rod_kPa - 150.0,
                  r.boom_head_kPa + 200.0, r.boom_pos_pct, r.bucket_rod_kPa, r.bucket_head_kPa, r.bucket_pos_pct,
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

}  // namespace
}  // namespace zbar::estimator
