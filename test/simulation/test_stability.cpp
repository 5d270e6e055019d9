// The virtual loader's fore-aft stability: the chassis default meets the rating rule, a
// parked raise and lower at the rated payload leaves the frame nearly level, the static
// tipping load the run reports is where the rear axle lifts off in the simulation, and a
// frame pitching past its limit stops the run with a status.
#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "zbar/kinematics/machine_file.hpp"
#include "zbar/simulation/simulate.hpp"
#include "log_column.hpp"

namespace zbar::simulation {
namespace {

using test::column;

SimulationSummary run(const Model& model, const std::string& toml, double payload_kg, std::vector<LogRow>* rows = nullptr) {
  const Scenario s = parse_scenario(toml, "test.toml");
  SimulationOptions o;
  o.payload_kg = payload_kg;
  o.seed = 3;
  return simulate(model, s, o, [&](const LogRow& r) { if (rows) rows->push_back(r); });
}

double max_abs_pitch(const std::vector<LogRow>& rows) {
  double m = 0.0;
  for (const auto& r : rows) m = std::max(m, std::abs(r[column("true_pitch_deg")]));
  return m;
}

// The machine file's reference pose as stroke percentages (its cylinder lengths |D-B|, |H-C|).
std::string reference_start(const Model& model) {
  const Machine& m = model.machine();
  const double boom = (m.joints[index(Joint::D)] - m.joints[index(Joint::B)]).norm();
  const double bucket = (m.joints[index(Joint::H)] - m.joints[index(Joint::C)]).norm();
  const double bp = 100.0 * (boom - m.boom_cylinder.retracted_mm) / m.boom_cylinder.stroke_mm;
  const double kp = 100.0 * (bucket - m.bucket_cylinder.retracted_mm) / m.bucket_cylinder.stroke_mm;
  return "[start]\nboom_pct = " + std::to_string(bp) + "\nbucket_pct = " + std::to_string(kp) + "\n";
}

TEST(Stability, DefaultChassisMeetsTheRatingRule) {
  const Model model = default_model();
  const std::string toml = "[scenario]\nname = \"rule\"\n" + reference_start(model) +
                           "[road]\nclass = \"level\"\n[[segment]]\nduration_s = 0.1\n";
  const SimulationSummary s = run(model, toml, 0.0);
  // Straight-ahead tipping load at the reference pose = 2 x the full-scale (rated) payload.
  EXPECT_NEAR(s.static_tipping_load_kg, 2.0 * model.machine().full_scale_payload_kg, 1e-6);
  std::printf("static tipping load %.1f kg, chassis CG x %.1f mm\n", s.static_tipping_load_kg, s.chassis_cg_x_mm);
}

// Parked, idle, the boom raised at full lever almost to the top and dropped at full lever:
// at the rated payload the frame stays within a few degrees of level and both axles load.
TEST(Stability, ParkedRaiseAndLowerAtRatedPayloadStaysLevel) {
  const Model model = default_model();
  const std::string toml = R"(
[scenario]
name = "rated-raise"
[start]
boom_pct = 5.0
bucket_pct = 45.0
[road]
class = "level"
[[segment]]
duration_s = 1.0
engine_rpm = 850
[[segment]]
duration_s = 15.0
engine_rpm = 850
boom_lever = 1.0
boom_target_pct = 85.0
[[segment]]
duration_s = 2.0
engine_rpm = 850
[[segment]]
duration_s = 6.0
engine_rpm = 850
boom_lever = 1.0
boom_target_pct = 10.0
[[segment]]
duration_s = 2.0
engine_rpm = 850
)";
  std::vector<LogRow> rows;
  const SimulationSummary s = run(model, toml, model.machine().full_scale_payload_kg, &rows);
  EXPECT_EQ(s.status, SimulationStatus::Completed);
  ASSERT_FALSE(rows.empty());
  double top = 0.0;
  for (const auto& r : rows) top = std::max(top, r[column("boom_pos_pct")]);
  EXPECT_GT(top, 80.0);  // it did go up
  EXPECT_LT(rows.back()[column("boom_pos_pct")], 15.0);  // and down
  const double pitch = max_abs_pitch(rows);
  EXPECT_LT(pitch, 3.0);
  EXPECT_NEAR(s.max_abs_pitch_deg, pitch, 0.5);  // the summary's figure is the 1 kHz one
  std::printf("rated payload raise/lower: max |pitch| %.3f deg, lift-off %s\n", pitch,
              s.first_lift_off_s ? "yes" : "no");
}

// Held still at the reference pose (the relief raised so that the boom holds any load):
// 3 % under the reported static tipping load both axles carry load and the frame stays
// level; 3 % over it the rear axle lifts off at once and the frame rotates about the front
// tyres until the pitch limit stops the run.
TEST(Stability, RearLiftsOffAtTheStaticTippingLoad) {
  const Model model = default_model();
  const std::string toml = "[scenario]\nname = \"tip\"\n" + reference_start(model) +
                           "[road]\nclass = \"level\"\n[hydraulics]\nport_relief_factor = 2.0\n"
                           "[vehicle]\npitch_limit_deg = 5.0\n[[segment]]\nduration_s = 6.0\n";
  const double tipping = run(model, toml, 0.0).static_tipping_load_kg;
  ASSERT_GT(tipping, 0.0);
  std::vector<LogRow> under_rows, over_rows;
  const SimulationSummary under = run(model, toml, 0.97 * tipping, &under_rows);
  EXPECT_EQ(under.status, SimulationStatus::Completed);
  EXPECT_FALSE(under.first_lift_off_s.has_value());
  EXPECT_LT(max_abs_pitch(under_rows), 1.0);
  const SimulationSummary over = run(model, toml, 1.03 * tipping, &over_rows);
  ASSERT_TRUE(over.first_lift_off_s.has_value());
  EXPECT_EQ(over.lift_off_axle, "rear");
  EXPECT_LT(*over.first_lift_off_s, 0.5);
  EXPECT_EQ(over.status, SimulationStatus::TippedOver);
  EXPECT_GT(over.stopped_at_s, *over.first_lift_off_s);
  EXPECT_LT(over.stopped_at_s, 6.0);
  ASSERT_FALSE(over_rows.empty());
  EXPECT_LE(over_rows.back()[column("time_s")], over.stopped_at_s);  // the log ends at the stop
  EXPECT_LT(over_rows.back()[column("true_pitch_deg")], 0.0);           // nose down
  bool warned = false;
  for (const auto& w : over.warnings) warned = warned || w.find("tipping over") != std::string::npos;
  EXPECT_TRUE(warned);
  std::printf("tipping load %.0f kg: 0.97x no lift-off, max pitch %.3f deg; 1.03x rear lift-off at %.3f s, "
              "tipped (5 deg) at %.3f s\n",
              tipping, max_abs_pitch(under_rows), *over.first_lift_off_s, over.stopped_at_s);
}

// Parked, the boom raised slowly at idle (the machine's own relief and pump cut-off): at the
// reference pose's static tipping load the rear lifts off where the pose's static tipping
// load has fallen to the payload; 4 % under it the raise goes to the top with the frame level.
TEST(Stability, SlowRaiseLiftsTheRearWhereThePosesTippingLoadMeetsThePayload) {
  const Model model = default_model();
  const std::string toml = R"(
[scenario]
name = "slow-raise"
[start]
boom_pct = 5.0
bucket_pct = 45.0
[road]
class = "level"
[[segment]]
duration_s = 1.0
engine_rpm = 850
[[segment]]
duration_s = 40.0
engine_rpm = 850
boom_lever = 0.3
boom_target_pct = 90.0
)";
  const double tipping = 2.0 * model.machine().full_scale_payload_kg;  // the rule's figure (test above)
  std::vector<LogRow> under_rows;
  const SimulationSummary under = run(model, toml, 0.96 * tipping, &under_rows);
  EXPECT_EQ(under.status, SimulationStatus::Completed);
  EXPECT_FALSE(under.first_lift_off_s.has_value());
  EXPECT_GT(under_rows.back()[column("boom_pos_pct")], 80.0);
  EXPECT_LT(max_abs_pitch(under_rows), 1.0);
  const SimulationSummary at = run(model, toml, tipping);
  ASSERT_TRUE(at.first_lift_off_s.has_value());
  EXPECT_EQ(at.lift_off_axle, "rear");
  EXPECT_NEAR(at.lift_off_pose_tipping_load_kg / tipping, 1.0, 0.02);
  EXPECT_EQ(at.status, SimulationStatus::TippedOver);
  std::printf("slow raise at %.0f kg: rear lift-off at %.3f s, boom %.2f %%, that pose's static tipping load %.0f kg\n",
              tipping, *at.first_lift_off_s, at.lift_off_boom_pct, at.lift_off_pose_tipping_load_kg);
}

TEST(Stability, ChassisThatCannotMeetTheRuleIsABadArgument) {
  const Model model = default_model();
  const std::string toml = "[scenario]\nname = \"x\"\n[road]\nclass = \"level\"\n"
                           "[vehicle]\nstatic_tipping_load_per_payload = 6.0\n[[segment]]\nduration_s = 0.1\n";
  try {
    run(model, toml, 0.0);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("vehicle.static_tipping_load_per_payload: value 6"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace zbar::simulation
