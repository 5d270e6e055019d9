// zbar simulate-run through the binary: the log's header, determinism, the summary, and
// every error path's exit code and message.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/run_command.hpp"

namespace zbar::test {
namespace {

const std::string kExamples = ZBAR_EXAMPLES_DIR;

const char* kShort = R"(
[scenario]
name = "short"
[start]
boom_pct = 20.0
[road]
class = "C"
[[segment]]
duration_s = 1.0
[[segment]]
duration_s = 1.5
speed_kmh = 8.0
boom_lever = 0.5
boom_target_pct = 30.0
)";

TEST(CliSimulate, HeaderIsTheIssuesThenTruthAndSameSeedSameBytes) {
  TempDir dir;
  const auto scen = dir.write("short.toml", kShort);
  const auto a = dir.path() / "a.csv", b = dir.path() / "b.csv", j = dir.path() / "a.json";
  const std::string cmd = "simulate-run " + scen.string() + " --payload 3436 --seed 5";
  CommandResult r = run_zbar(cmd + " --out " + a.string() + " --json " + j.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_zbar(cmd + " --out " + b.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string text = read_text(a);
  EXPECT_EQ(text, read_text(b));
  const std::string header = text.substr(0, text.find('\n'));
  const std::string want =
      "time_s,boom_rod_kPa,boom_head_kPa,boom_pos_pct,bucket_rod_kPa,bucket_head_kPa,bucket_pos_pct,accel_x_mps2,"
      "accel_y_mps2,true_payload_kg,true_boom_cyl_mm,true_bucket_cyl_mm,true_ground_speed_mps,true_boom_head_kPa,"
      "true_boom_rod_kPa";
  EXPECT_EQ(header.substr(0, want.size()), want);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1 + 167);  // 0 .. 2.5 s every 15 ms
  EXPECT_EQ(text.find("nan"), std::string::npos);
  const auto s = nlohmann::json::parse(read_text(j));
  EXPECT_EQ(s["rows"], 167);
  EXPECT_GT(s["integrator"]["accepted_steps"].get<long>(), 0);
  EXPECT_GE(s["integrator"]["rejected_steps"].get<long>(), 0);
  EXPECT_GT(s["integrator"]["rhs_evaluations"].get<long>(), s["integrator"]["accepted_steps"].get<long>());
  // Parked at the start: the accelerometer reads +g up, nothing forward.
  const std::string first = text.substr(text.find('\n') + 1, text.find('\n', text.find('\n') + 1));
  EXPECT_NE(first.find("0.000,"), std::string::npos);
}

TEST(CliSimulate, AllFourScenariosParse) {
  for (const char* name : {"static-raise-lower", "transport", "transport-raise-lower", "truck-loading"}) {
    // An unwritable --json stops the run before any work, after the scenario is read: a bad
    // scenario would be reported first, so exit 2 with the --json message proves it parsed.
    TempDir dir;
    const CommandResult r = run_zbar("simulate-run " + kExamples + "/runs/" + name + ".toml --payload 0 --out " +
                                        (dir.path() / "x.csv").string() + " --json /nonexistent-dir/x.json");
    EXPECT_EQ(r.exit_code, 2) << name;
    EXPECT_NE(r.err.find("--json"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir.path() / "x.csv"));
  }
}

TEST(CliSimulate, UnwritableOutIsExit2BeforeAnyWork) {
  TempDir dir;
  const auto scen = dir.write("short.toml", kShort);
  const CommandResult r =
      run_zbar("simulate-run " + scen.string() + " --payload 0 --out /nonexistent-dir/log.csv");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("option --out"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("/nonexistent-dir/log.csv"), std::string::npos) << r.err;
}

// A forgotten scenario says what the command expects, not CLI11's name of the positional.
TEST(CliSimulate, MissingScenarioSaysWhatIsExpected) {
  TempDir dir;
  const CommandResult r = run_zbar("simulate-run --payload 0 --out " + (dir.path() / "x.csv").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("expected [MACHINE] SCENARIO.toml"), std::string::npos) << r.err;
}

TEST(CliSimulate, BadScenarioNamesFileLineFieldAndValue) {
  TempDir dir;
  const auto scen = dir.write("bad.toml", "[scenario]\nname = \"bad\"\n[[segment]]\nduration_s = 2.0\nboom_lever = 1.5\n");
  const CommandResult r =
      run_zbar("simulate-run " + scen.string() + " --payload 0 --out " + (dir.path() / "x.csv").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("bad.toml:5: field 'segment[0].boom_lever'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("1.5"), std::string::npos) << r.err;
}

TEST(CliSimulate, BadOptionsAreExit2) {
  TempDir dir;
  const auto scen = dir.write("short.toml", kShort);
  const std::string base = "simulate-run " + scen.string() + " --out " + (dir.path() / "x.csv").string();
  CommandResult r = run_zbar(base + " --payload -5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--payload"), std::string::npos) << r.err;
  r = run_zbar(base + " --payload 100 --payload-after 50");
  EXPECT_EQ(r.exit_code, 2);
  r = run_zbar(base + " --payload 100 --payload-after 50 --change-at 99");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--change-at"), std::string::npos) << r.err;
}

// A machine whose boom cylinder strokes beyond what the boom can reach: the run stops with
// exit 3 and names the time.
TEST(CliSimulate, NonAssemblingPoseIsExit3NamingTheTime) {
  TempDir dir;
  std::string machine = read_text(kExamples + "/machines/zbar-15t.toml");
  const std::string from = "stroke_mm = 1010.0";
  machine.replace(machine.find(from), from.size(), "stroke_mm = 1400.0");
  const auto m = dir.write("long-stroke.toml", machine);
  const auto scen = dir.write("up.toml", R"(
[scenario]
name = "up"
[start]
boom_pct = 60.0
[[segment]]
duration_s = 8.0
engine_rpm = 2100
boom_lever = 1.0
)");
  const CommandResult r = run_zbar("simulate-run " + m.string() + " " + scen.string() + " --payload 0 --out " +
                                      (dir.path() / "x.csv").string());
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("at t = "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("does not assemble"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "x.csv"));
}

// A payload far beyond the tipping load: the rear axle lifts off, the frame pitches past
// vehicle.pitch_limit_deg, the run stops there: exit 3, a message naming the time, the log
// up to the stop and a summary with status tipped_over.
TEST(CliSimulate, TippingOverStopsTheRunWithExit3AndAStatus) {
  TempDir dir;
  const auto scen = dir.write("tip.toml", R"(
[scenario]
name = "tip"
[start]
boom_pct = 49.0
bucket_pct = 32.0
[road]
class = "level"
[hydraulics]
port_relief_factor = 2.0
[[segment]]
duration_s = 10.0
)");
  const auto out = dir.path() / "t.csv", j = dir.path() / "t.json";
  const CommandResult r =
      run_zbar("simulate-run " + scen.string() + " --payload 20000 --out " + out.string() + " --json " + j.string());
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("tipping over"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("at t = "), std::string::npos) << r.err;
  const auto s = nlohmann::json::parse(read_text(j));
  EXPECT_EQ(s["status"], "tipped_over");
  EXPECT_LT(s["stopped_at_s"].get<double>(), 10.0);
  EXPECT_EQ(s["stability"]["lift_off_axle"], "rear");
  EXPECT_GT(s["stability"]["max_abs_pitch_deg"].get<double>(), 10.0);
  EXPECT_NEAR(s["stability"]["static_tipping_load_kg"].get<double>(), 13500.0, 1.0);
  EXPECT_LT(s["rows"].get<long>(), 667);
  EXPECT_EQ(read_text(out).find("nan"), std::string::npos);
}

// --as-built simulates the individual machine: its stroke-sensor offset moves the true
// cylinder length for the same reading.
TEST(CliSimulate, AsBuiltCarriesItsSensorOffsets) {
  TempDir dir;
  const auto scen = dir.write("short.toml", kShort);
  const std::string drawing = kExamples + "/machines/zbar-15t.toml";
  const auto built = dir.write("built.toml", read_text(drawing) + "\n[sensors]\nboom_stroke_offset_mm = 6.0\n");
  auto first_row = [&](const std::string& extra) {
    const auto out = dir.path() / "x.csv";
    const CommandResult r =
        run_zbar("simulate-run " + drawing + " " + scen.string() + " --payload 0 --out " + out.string() + extra);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    const std::string text = read_text(out);
    const size_t a = text.find('\n') + 1;
    return text.substr(a, text.find('\n', a) - a);
  };
  const std::string plain = first_row(""), as_built = first_row(" --ideal --as-built " + built.string());
  // Start at 20 % of the 1010 mm stroke from 1175 mm retracted: 1377 mm, or 1383 mm with the offset.
  EXPECT_NE(plain.find(",1377.000,"), std::string::npos) << plain;
  EXPECT_NE(as_built.find(",1383.000,"), std::string::npos) << as_built;
  EXPECT_NE(as_built.find(",20.00,"), std::string::npos) << as_built;  // the sensor reads the same 20 %
}

}  // namespace
}  // namespace zbar::test
