// The chain on every example machine (examples/machines/*.toml), not only the zbar-15t that
// the other tests use: the stroke grid assembles with lift to spare, the virtual loader
// raises each boom at the reference's pace within its relief, and a `default` model trained
// on that machine's runs exports to a parameter set whose fixed-point core follows the double
// pipeline, saturates nowhere in the ADC box and (with avr-gcc) runs bit-identically on the
// simulated AVR. The machines differ in proportions and size (5 t to 30 t class), so a Q
// format, a plant default or a window fitted to zbar-15t shows up here.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "firmware_test_support.hpp"
#include "zbar/estimator/pipeline.hpp"
#include "zbar/estimator/train.hpp"
#include "zbar/estimator_core/estimator.hpp"
#include "zbar/kinematics/statics.hpp"
#include "zbar/simulation/simulate.hpp"
#ifdef ZBAR_FIRMWARE_ELF
#include "zbar/firmware/simulator.hpp"
#endif

namespace zbar::test {
namespace {

constexpr double kPi = 3.14159265358979323846;

Model machine(const std::string& name) {
  return load_model(std::string(ZBAR_EXAMPLES_DIR) + "/machines/" + name + ".toml");
}

struct SimulatedRun {
  estimator::SensorLog log;
  simulation::SimulationSummary summary;
  double max_boom_pct_per_s = 0.0;  // true boom speed, % of stroke per second
  double max_boom_pct = 0.0;        // logged boom position
};

// zbar simulate-run MACHINE examples/runs/SCENARIO.toml --payload KG --seed S, in process.
SimulatedRun simulate(const Model& model, const std::string& scenario, double payload_kg, std::uint64_t seed) {
  const simulation::Scenario sc = simulation::load_scenario(std::string(ZBAR_EXAMPLES_DIR) + "/runs/" + scenario + ".toml");
  simulation::SimulationOptions o;
  o.payload_kg = payload_kg;
  o.seed = seed;
  const auto& columns = simulation::log_columns();
  const auto col = [&](const char* name) {
    return std::size_t(std::find(columns.begin(), columns.end(), name) - columns.begin());
  };
  const std::size_t vel = col("true_boom_vel_mmps"), pos = col("boom_pos_pct");
  EXPECT_LT(vel, columns.size());
  std::string csv;
  for (std::size_t i = 0; i < columns.size(); ++i) csv += (i ? "," : "") + columns[i];
  csv += '\n';
  SimulatedRun r;
  const double stroke = model.machine().boom_cylinder.stroke_mm;
  char buf[40];
  r.summary = simulation::simulate(model, sc, o, [&](const simulation::LogRow& row) {
    for (std::size_t i = 0; i < row.size(); ++i) {
      std::snprintf(buf, sizeof buf, i ? ",%.9g" : "%.9g", row[i]);
      csv += buf;
    }
    csv += '\n';
    r.max_boom_pct_per_s = std::max(r.max_boom_pct_per_s, 100.0 * std::abs(row[vel]) / stroke);
    r.max_boom_pct = std::max(r.max_boom_pct, row[pos]);
  });
  r.log = estimator::parse_log(csv, scenario);
  return r;
}

class MachineChain : public ::testing::TestWithParam<const char*> {};

// Every pose of the 9 x 9 stroke grid assembles, away from singular dyads, with the bucket
// inside a half turn of its reference orientation and a lift capacity at relief of at least
// 1.5 x full scale (the example files are drawn for 1.9 x or more).
TEST_P(MachineChain, StrokeGridAssemblesWithLiftToSpare) {
  const Model model = machine(GetParam());
  const Machine& m = model.machine();
  double least = 1e300, least_sin = 1.0;
  // Each body's rotation from its reference orientation over the grid, deg (README "Other
  // machines" quotes these ranges).
  double boom_lo = 1e300, boom_hi = -1e300, bucket_lo = 1e300, bucket_hi = -1e300;
  for (int i = 0; i < 9; ++i)
    for (int j = 0; j < 9; ++j) {
      const double lb = m.boom_cylinder.retracted_mm + m.boom_cylinder.stroke_mm * i / 8.0;
      const double lk = m.bucket_cylinder.retracted_mm + m.bucket_cylinder.stroke_mm * j / 8.0;
      PoseData<double> d;
      ASSERT_EQ(solve_pose(model.geometry(), lb, lk, d), PoseStatus::Ok) << GetParam() << " " << lb << ", " << lk;
      for (double s : d.transmission_sin) {
        EXPECT_GT(std::abs(s), std::sin(10.0 * kPi / 180.0)) << lb << ", " << lk;
        least_sin = std::min(least_sin, std::abs(s));
      }
      const double boom = body_angle(model.geometry(), d, Body::Boom) * 180.0 / kPi;
      const double bucket = body_angle(model.geometry(), d, Body::Bucket) * 180.0 / kPi;
      boom_lo = std::min(boom_lo, boom), boom_hi = std::max(boom_hi, boom);
      bucket_lo = std::min(bucket_lo, bucket), bucket_hi = std::max(bucket_hi, bucket);
      EXPECT_LT(std::abs(bucket), 135.0) << lb << ", " << lk;
      solve_rates(model.geometry(), lb, lk, d);
      double capacity = 0.0;
      ASSERT_EQ(lift_capacity_kg(model, d, capacity), StaticsStatus::Ok);
      least = std::min(least, capacity);
    }
  std::printf("%s: least lift capacity over the grid %.0f kg (%.2f x full scale); boom %+.0f to %+.0f deg, bucket %+.0f to "
              "%+.0f deg about the reference; least transmission angle %.1f deg\n",
              GetParam(), least, least / m.full_scale_payload_kg, boom_lo, boom_hi, bucket_lo, bucket_hi,
              std::asin(least_sin) * 180.0 / kPi);
  EXPECT_GT(least, 1.5 * m.full_scale_payload_kg);
}

// The plant's flow defaults scale with the machine: a full-lever raise on static-raise-lower
// moves each boom at the reference's pace in % of its stroke (within 30 %), reaches the
// scenario's targets, and stays inside the port reliefs, at 60 % of full scale.
TEST_P(MachineChain, VirtualLoaderRaisesAtTheReferencesPaceWithinRelief) {
  const Model model = machine(GetParam());
  const Model reference = default_model();
  const SimulatedRun ref = simulate(reference, "static-raise-lower", 0.6 * reference.machine().full_scale_payload_kg, 1);
  const SimulatedRun r = simulate(model, "static-raise-lower", 0.6 * model.machine().full_scale_payload_kg, 1);
  EXPECT_EQ(r.summary.status, simulation::SimulationStatus::Completed);
  std::printf("%s: boom up to %.1f %%/s (reference %.1f), position up to %.1f %% (reference %.1f), peak head %.1f MPa\n",
              GetParam(), r.max_boom_pct_per_s, ref.max_boom_pct_per_s, r.max_boom_pct, ref.max_boom_pct,
              r.summary.max_boom_head_MPa);
  EXPECT_NEAR(r.max_boom_pct_per_s / ref.max_boom_pct_per_s, 1.0, 0.3);
  EXPECT_NEAR(r.max_boom_pct, ref.max_boom_pct, 3.0);
  EXPECT_LT(r.summary.max_boom_head_MPa, 1.15 * model.machine().boom_cylinder.relief_MPa);
}

// A small `default` model (one network of 4, 40 iterations) trained on the machine's own
// transport-raise-lower runs at 0 and 60 % of full scale, exported; on a held-out
// truck-loading run at 50 %, the fixed-point core on the decoded codes within 0.1 % of full
// scale of the double pipeline (p95; the weighing window's held rows included), no row
// saturated, and no corner of the ADC box saturating.
TEST_P(MachineChain, TrainedDefaultExportsAndTheCoreFollowsTheDoublePipeline) {
  const Model model = machine(GetParam());
  const double fs = model.machine().full_scale_payload_kg;
  std::vector<estimator::SensorLog> logs;
  logs.push_back(simulate(model, "transport-raise-lower", 0.0, 103).log);
  logs.push_back(simulate(model, "transport-raise-lower", 0.6 * fs, 106).log);
  estimator::TrainingOptions o;
  o.method = estimator::Method::Default;
  o.ensemble = 1;
  o.fit.max_iterations = 40;
  const estimator::EstimatorModel est = estimator::train(model, logs, o);
  const auto bytes = firmware::export_parameter_set(model, est, firmware::ExportOptions{});
  const fxcore::Params p = firmware::read_parameter_header(bytes, "<set>");

  const estimator::SensorLog held = simulate(model, "truck-loading", 0.5 * fs, 225).log;
  const firmware::CodedLog coded = firmware::to_codes(p, held);
  const firmware::LogRun run = firmware::run_on_host(bytes, coded);
  const estimator::Pipeline reference(model, est, true);
  estimator::PipelineState state = reference.make_state();
  const firmware::Transducers t = firmware::transducers_of(p);
  std::vector<double> diff;
  for (std::size_t i = 0; i < coded.codes.size(); ++i) {
    const estimator::Estimate d = reference.update(decoded_row(coded.codes[i], t), state);
    ASSERT_EQ(d.status, estimator::EstimateStatus::Ok) << "row " << i;
    ASSERT_EQ(run.estimates[i].status & fxcore::kStatusSaturated, 0) << "row " << i;
    diff.push_back(std::abs(double(run.estimates[i].payload_kg) - d.payload_kg));
  }
  std::sort(diff.begin(), diff.end());
  const double p95 = diff[std::size_t(0.95 * double(diff.size() - 1))];
  std::printf("%s: trained default, truck-loading %.0f kg: |fixed - double| p95 %.2f kg (%.3f %% FS) over %zu rows\n",
              GetParam(), 0.5 * fs, p95, 100.0 * p95 / fs, diff.size());
  EXPECT_LE(p95, 0.001 * fs);

  // Every corner of the ADC box, held and stepped into from the opposite corner.
  const firmware::ByteSpan span{bytes.data(), bytes.size()};
  fxcore::Estimator<firmware::ByteSpan> e;
  ASSERT_EQ(e.load(span), fxcore::kLoadOk);
  for (int mask = 0; mask < 256; ++mask) {
    std::uint16_t a[8], b[8];
    for (int j = 0; j < 8; ++j) {
      a[j] = (mask >> j) & 1 ? 4095 : 0;
      b[j] = std::uint16_t(4095 - a[j]);
    }
    e.reset();
    e.update(b);
    for (int k = 0; k < 3; ++k) ASSERT_EQ(e.update(a).status & fxcore::kStatusSaturated, 0) << "mask " << mask;
  }

#ifdef ZBAR_FIRMWARE_ELF
  // The AVR: bit-identical to the host build over the held-out run's first 10 s and every
  // extreme input, inside the timing budget.
  firmware::CodedLog short_log = coded;
  short_log.codes.resize(std::min<std::size_t>(short_log.codes.size(), 667));
  for (const auto& c : extreme_codes(p)) short_log.codes.push_back(c);
  const firmware::LogRun avr = firmware::run_in_simavr(firmware::default_firmware_elf(), bytes, short_log);
  const firmware::LogRun host = firmware::run_on_host(bytes, short_log);
  ASSERT_EQ(avr.estimates.size(), host.estimates.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < avr.estimates.size(); ++i)
    differ += avr.estimates[i].payload_kg != host.estimates[i].payload_kg || avr.estimates[i].status != host.estimates[i].status;
  EXPECT_EQ(differ, 0u);
  const firmware::CycleStats st = firmware::cycle_stats(avr.cycles);
  EXPECT_LE(st.max, firmware::kBudgetCycles);
  std::printf("%s: AVR %zu updates, %zu differ from the host, cycles max %llu\n", GetParam(), avr.estimates.size(), differ,
              static_cast<unsigned long long>(st.max));
#endif
}

// The scaled defaults are defaults: a scenario's own values win. zbar-5t given zbar-15t's
// pump and spool (130 cm^3/rev, 100 mm^2: the fixed values before the scaling) raises its
// boom faster than with its own, as it did then (by the ratio of the swept volumes); given
// its own scaled pump explicitly, as by default.
TEST(MachineChainDefaults, ScenarioValuesOverrideTheScaledDefaults) {
  const Model model = machine("zbar-5t");
  const std::string text = "[scenario]\nname = \"raise\"\n[start]\nboom_pct = 5.0\nbucket_pct = 45.0\n"
                           "[road]\nclass = \"level\"\n[[segment]]\nduration_s = 1.0\nengine_rpm = 2000\n"
                           "[[segment]]\nduration_s = 3.0\nengine_rpm = 2000\nboom_lever = 1.0\n";
  const auto max_speed = [&](const std::string& extra) {
    const simulation::Scenario sc = simulation::parse_scenario(text + extra, "<raise>");
    simulation::SimulationOptions o;
    o.payload_kg = 1000.0;
    const auto& columns = simulation::log_columns();
    const std::size_t vel = std::size_t(std::find(columns.begin(), columns.end(), "true_boom_vel_mmps") - columns.begin());
    double top = 0.0;
    simulation::simulate(model, sc, o, [&](const simulation::LogRow& r) {
      top = std::max(top, r[vel]);
    });
    return top;
  };
  const double own = max_speed("");
  const double reference = max_speed("[hydraulics]\npump_displacement_cm3 = 130.0\nspool_area_mm2 = 100.0\n");
  std::printf("zbar-5t, full lever at 2000 rpm: boom up to %.0f mm/s with its own pump and spools, %.0f mm/s with zbar-15t's\n",
              own, reference);
  EXPECT_GT(reference, 1.5 * own);  // 3.5 x: zbar-15t's boom swept volume over zbar-5t's
  // zbar-5t's own: 130 x (2 x 90^2 x 700) / (2 x 140^2 x 1010) cm^3/rev, and its boom spool likewise.
  const double ratio = (2.0 * 90.0 * 90.0 * 700.0) / (2.0 * 140.0 * 140.0 * 1010.0);
  char extra[200];
  std::snprintf(extra, sizeof extra, "[hydraulics]\npump_displacement_cm3 = %.17g\n", 130.0 * ratio);
  EXPECT_NEAR(max_speed(extra), own, 1e-6 * own);
}

INSTANTIATE_TEST_SUITE_P(ExampleMachines, MachineChain, ::testing::Values("zbar-5t", "zbar-15t", "zbar-30t"),
                         [](const ::testing::TestParamInfo<const char*>& info) {
                           std::string s = info.param;
                           std::replace(s.begin(), s.end(), '-', '_');
                           return s;
                         });

}  // namespace
}  // namespace zbar::test
