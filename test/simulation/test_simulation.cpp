// The virtual loader against properties that are exact: the static limit, energy
// conservation without losses, end stops, determinism, the viscosity law, scenario errors.
#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "zbar/kinematics/machine_file.hpp"
#include "zbar/kinematics/statics.hpp"
#include "zbar/simulation/simulate.hpp"
#include "log_column.hpp"

namespace zbar::simulation {
namespace {

using test::column;

std::vector<LogRow> run(const Model& model, const std::string& toml, const SimulationOptions& o,
                        SimulationSummary* summary = nullptr) {
  const Scenario s = parse_scenario(toml, "test.toml");
  std::vector<LogRow> rows;
  const SimulationSummary sum = simulate(model, s, o, [&](const LogRow& r) { rows.push_back(r); });
  if (summary) *summary = sum;
  return rows;
}

TEST(Simulation, WaltherThroughTheGradesTwoPoints) {
  EXPECT_NEAR(walther_viscosity_mm2_per_s(46.0, 6.8, 40.0), 46.0, 1e-9);
  EXPECT_NEAR(walther_viscosity_mm2_per_s(46.0, 6.8, 100.0), 6.8, 1e-9);
  const double cold = walther_viscosity_mm2_per_s(46.0, 6.8, 0.0);
  EXPECT_GT(cold, 300.0);  // VG 46 at 0 C: several hundred mm^2/s
  EXPECT_LT(cold, 800.0);
}

// Parked, spool closed after a raise, settled: the boom force from the logged pressures is
// what the statics say for the logged pose and payload.
TEST(Simulation, IdealStaticLimitMatchesTheStatics) {
  const Model model = default_model();
  const std::string toml = R"(
[scenario]
name = "static-limit"
[start]
boom_pct = 30.0
bucket_pct = 45.0
[[segment]]
duration_s = 1.0
[[segment]]
duration_s = 4.0
engine_rpm = 1800
boom_lever = 0.5
boom_target_pct = 55.0
[[segment]]
duration_s = 12.0
)";
  SimulationOptions o;
  o.payload_kg = 3945.0;
  o.ideal = true;
  const auto rows = run(model, toml, o);
  ASSERT_FALSE(rows.empty());
  // The machine rocks on its tyres (about 1 Hz) and the boom on its oil after the stop,
  // decaying slowly with only viscous damping; the mean over the last 5 s (several periods)
  // is the static equilibrium.
  const LogRow& last = rows.back();
  EXPECT_GT(last[column("boom_pos_pct")], 50.0);  // it did move
  double lb = 0, lk = 0, head = 0, rod = 0, n = 0;
  for (const auto& r : rows)
    if (r[column("time_s")] >= last[column("time_s")] - 5.0) {
      lb += r[column("true_boom_cyl_mm")];
      lk += r[column("true_bucket_cyl_mm")];
      head += r[column("boom_head_kPa")] * 1e-3;
      rod += r[column("boom_rod_kPa")] * 1e-3;
      n += 1;
    }
  lb /= n, lk /= n, head /= n, rod /= n;
  PoseData<double> d;
  ASSERT_EQ(solve_pose(model.geometry(), lb, lk, d), PoseStatus::Ok);
  solve_rates(model.geometry(), lb, lk, d);
  const double statics = cylinder_forces(model.machine(), d, o.payload_kg).boom_N;
  const double logged = boom_cylinder_force_N(model.boom_cylinder(), head, rod);
  EXPECT_NEAR(logged / statics, 1.0, 0.005) << "logged " << logged << " N, statics " << statics << " N";
  std::printf("static limit: logged %.0f N, statics %.0f N, ratio %.5f\n", logged, statics, logged / statics);
  // And the payload the static inverse reads from the log.
  double kg = 0.0;
  ASSERT_EQ(payload_from_boom_pressures(model, d, head, rod, kg), StaticsStatus::Ok);
  EXPECT_NEAR(kg, o.payload_kg, 0.005 * model.machine().full_scale_payload_kg);
}

// Every loss off, spools closed: a payload change sets the machine bouncing on its tyres
// and oil; kinetic + gravity + tyre + oil/hose energy stays constant.
TEST(Simulation, EnergyIsConservedWithoutLosses) {
  const Model model = default_model();
  const std::string toml = R"(
[scenario]
name = "lossless"
[start]
boom_pct = 40.0
bucket_pct = 45.0
[road]
class = "level"
[[segment]]
duration_s = 6.0
)";
  SimulationOptions o;
  o.payload_kg = 3945.0;
  o.payload_after_kg = 1000.0;
  o.change_at_s = 0.5;
  o.lossless = true;
  o.record_energy = true;
  SimulationSummary s;
  const auto rows = run(model, toml, o, &s);
  // It does move: the boom head pressure swings after the change.
  double lo = 1e30, hi = -1e30;
  for (const auto& r : rows) {
    lo = std::min(lo, r[column("true_boom_head_kPa")]);
    hi = std::max(hi, r[column("true_boom_head_kPa")]);
  }
  EXPECT_GT(hi - lo, 1000.0);
  ASSERT_GT(s.energy_initial_J, 0.0);
  EXPECT_LT(s.energy_max_drift_J / s.energy_initial_J, 1e-3);
  EXPECT_LT(s.energy_max_drift_J, 10.0) << "of " << s.energy_initial_J << " J";
}

// A lever held open drives the cylinder into its cushion and stop: it stays there, finite.
TEST(Simulation, EndStopsHoldWithoutNaN) {
  const Model model = default_model();
  const std::string toml = R"(
[scenario]
name = "end-stop"
[start]
boom_pct = 85.0
bucket_pct = 90.0
[[segment]]
duration_s = 6.0
engine_rpm = 2000
boom_lever = 1.0
bucket_lever = 1.0
)";
  SimulationOptions o;
  o.payload_kg = 2000.0;
  SimulationSummary s;
  const auto rows = run(model, toml, o, &s);
  for (const auto& r : rows)
    for (double v : r) ASSERT_TRUE(std::isfinite(v));
  const CylinderSpec& c = model.boom_cylinder();
  const double L = rows.back()[column("true_boom_cyl_mm")];
  EXPECT_NEAR(L, c.extended_mm(), 2.0);
  EXPECT_LT(L, c.extended_mm() + 1.0);
  EXPECT_GT(s.end_stop_contact_s, 1.0);
  EXPECT_FALSE(s.warnings.empty());
  // Relief: the pump cuts off at the machine's relief pressure, the port reliefs above it.
  EXPECT_LT(s.max_boom_head_MPa, 1.15 * c.relief_MPa + 2.0);
}

TEST(Simulation, SameSeedSameRowsAndTheSeedMatters) {
  const Model model = default_model();
  const std::string toml = R"(
[scenario]
name = "rough"
[road]
class = "D"
[[segment]]
duration_s = 3.0
speed_kmh = 10.0
)";
  SimulationOptions o;
  o.payload_kg = 3000.0;
  o.seed = 7;
  const auto a = run(model, toml, o), b = run(model, toml, o);
  o.seed = 8;
  const auto c = run(model, toml, o);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  EXPECT_EQ(a.size(), 201u);  // 0 .. 3 s every 15 ms
}

TEST(Simulation, BadScenarioNamesFileLineAndField) {
  try {
    parse_scenario("[scenario]\nname = \"x\"\n[[segment]]\nduration_s = -2.0\n", "bad.toml");
    FAIL();
  } catch (const ScenarioFileError& e) {
    EXPECT_EQ(e.line(), 4);
    EXPECT_EQ(e.field(), "segment[0].duration_s");
    EXPECT_NE(std::string(e.what()).find("bad.toml:4: field 'segment[0].duration_s'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("-2"), std::string::npos) << e.what();
  }
  try {
    parse_scenario("[scenario]\nname = \"x\"\n[[segment]]\nduration_s = 2.0\n[hydraulics]\nspool_aera_mm2 = 3\n", "bad.toml");
    FAIL();
  } catch (const ScenarioFileError& e) {
    EXPECT_EQ(e.line(), 6);
    EXPECT_EQ(e.field(), "hydraulics.spool_aera_mm2");
  }
}

}  // namespace
}  // namespace zbar::simulation
