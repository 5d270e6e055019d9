// End-to-end tests of `zbar pose`: the documented JSON, and every error path's exit code
// and message.
#include <regex>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/run_command.hpp"

namespace zbar::test {
namespace {

const std::string kMachine = std::string(ZBAR_EXAMPLES_DIR) + "/machines/zbar-15t.toml";

nlohmann::ordered_json pose_json(const std::string& args) {
  const CommandResult r = run_zbar("pose --json " + args);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return nlohmann::ordered_json::parse(r.out);
}

TEST(CliPose, DefaultIsTheReferencePoseInTheDocumentedShape) {
  const nlohmann::ordered_json j = pose_json("");
  EXPECT_EQ(j["machine"], "zbar-15t");
  EXPECT_NEAR(j["boom_cyl_mm"].get<double>(), 1670.748, 5e-4);
  EXPECT_NEAR(j["bucket_cyl_mm"].get<double>(), 1449.966, 5e-4);
  EXPECT_EQ(j["payload_kg"].get<double>(), 0.0);
  ASSERT_EQ(j["joints"].size(), 9u);
  for (const char* k : {"A", "B", "C", "D", "E", "F", "G", "H", "I"}) ASSERT_EQ(j["joints"][k].size(), 2u) << k;
  EXPECT_NEAR(j["joints"]["F"][0].get<double>(), 2874.7, 1e-9);
  EXPECT_NEAR(j["joints"]["B"][1].get<double>(), -1460.0, 1e-9);
  for (const char* k : {"boom", "bell_crank", "bucket"}) EXPECT_NEAR(j["angles_deg"][k].get<double>(), 0.0, 1e-9);
  EXPECT_NEAR(j["lift_capacity_kg"].get<double>(), 13790.0, 1.0);
  // Key order as documented.
  std::vector<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
  const std::vector<std::string> want{"machine", "boom_cyl_mm", "bucket_cyl_mm", "payload_kg", "joints",
                                      "angles_deg", "cylinder_force_N", "cylinder_head_pressure_MPa",
                                      "lift_capacity_kg"};
  ASSERT_GE(keys.size(), want.size());
  EXPECT_TRUE(std::equal(want.begin(), want.end(), keys.begin()));
}

TEST(CliPose, ForcesAtFullScalePayload) {
  const nlohmann::ordered_json j = pose_json(kMachine + " --payload 6750");
  EXPECT_NEAR(j["cylinder_force_N"]["boom"].get<double>(), 434.7e3, 50.0);
  EXPECT_NEAR(j["cylinder_force_N"]["bucket"].get<double>(), 82.49e3, 5.0);
}

// Head-side pressure beside each force: force / (count x head area); a payload above the
// lift capacity needs more than relief pressure, and says so.
TEST(CliPose, PressuresBesideForcesAndAWarningAboveRelief) {
  const nlohmann::ordered_json j = pose_json(kMachine + " --payload 6750");
  const double pi = 3.14159265358979323846;
  EXPECT_NEAR(j["cylinder_head_pressure_MPa"]["boom"].get<double>(),
              j["cylinder_force_N"]["boom"].get<double>() / (2 * pi / 4 * 140.0 * 140.0), 1e-9);
  EXPECT_NEAR(j["cylinder_head_pressure_MPa"]["bucket"].get<double>(),
              j["cylinder_force_N"]["bucket"].get<double>() / (pi / 4 * 180.0 * 180.0), 1e-9);
  EXPECT_TRUE(j["warnings"].empty()) << j["warnings"];
  const nlohmann::ordered_json heavy = pose_json(kMachine + " --payload 14000");  // capacity 13790 kg
  ASSERT_EQ(heavy["warnings"].size(), 1u) << heavy["warnings"];
  EXPECT_NE(heavy["warnings"][0].get<std::string>().find("above the lift capacity 13790.2 kg"), std::string::npos);
  EXPECT_GT(heavy["cylinder_head_pressure_MPa"]["boom"].get<double>(), 25.0);
  const CommandResult table = run_zbar("pose --payload 14000");
  EXPECT_EQ(table.exit_code, 0);
  EXPECT_NE(table.out.find("MPa   bucket"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("warning: the payload 14000.0 kg is above the lift capacity"), std::string::npos)
      << table.out;
}

// Help texts and messages a new user reads: a misspelt option names the near one, numbers in
// their natural precision, a wrong type echoes the value, --no-pdf reads as it does.
TEST(CliHelp, MessagesReadWell) {
  CommandResult r = run_zbar("pose --boom 1600");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("(did you mean --boom-cyl?)"), std::string::npos) << r.err;
  r = run_zbar("pose --paylaod 3");
  EXPECT_NE(r.err.find("(did you mean --payload?)"), std::string::npos) << r.err;
  r = run_zbar("pose --payload -1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("option --payload: -1 kg must be zero or positive"), std::string::npos) << r.err;
  r = run_zbar("pose --payload abc");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("abc"), std::string::npos) << r.err;
  for (const char* command : {"study", "calibrate", "report"}) {
    r = run_zbar(std::string(command) + " --help");
    EXPECT_EQ(r.out.find("--pdf,"), std::string::npos) << command;
    EXPECT_NE(r.out.find("--no-pdf"), std::string::npos) << command;
  }
  r = run_zbar("calibrate --help");
  EXPECT_NE(r.out.find("Required: the as-built machine file"), std::string::npos) << r.out;
  r = run_zbar("simulate-measurements --help");
  EXPECT_NE(r.out.find("BOOM_MM,BUCKET_MM"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("default 0,0"), std::string::npos) << r.out;
  r = run_zbar("study --help");
  EXPECT_NE(r.out.find("R boom-cylinder lengths (rows)"), std::string::npos) << r.out;
  r = run_zbar("pose --help");
  EXPECT_NE(r.out.find("measured from the frame"), std::string::npos) << r.out;
}

// Options a choice ignores are said to be ignored.
TEST(CliHelp, IgnoredOptionsAreWarnedAbout) {
  const CommandResult r = run_zbar("study --distribution uniform-disk --truncate --grid 1x1 --samples 50");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("--truncate applies to the normal distribution only"), std::string::npos) << r.err;
  const CommandResult d = run_zbar("study --method dlm --samples 50 --grid 1x1");
  EXPECT_EQ(d.exit_code, 0) << d.err;
  EXPECT_NE(d.err.find("--samples is ignored with --method dlm"), std::string::npos) << d.err;
  const CommandResult quiet = run_zbar("study --method dlm --grid 1x1");
  EXPECT_EQ(quiet.err, "");
}

TEST(CliPose, AnglesGoThroughTheInverse) {
  const nlohmann::ordered_json j = pose_json("--boom-angle 20 --bucket-angle 30");
  EXPECT_NEAR(j["angles_deg"]["boom"].get<double>(), 20.0, 1e-9);
  EXPECT_NEAR(j["angles_deg"]["bucket"].get<double>(), 30.0, 1e-9);
}

TEST(CliPose, NearSingularDyadsAreFlagged) {
  // At the fully retracted corner the bucket four-bar transmits at about 21 degrees.
  const nlohmann::ordered_json flagged = pose_json("--boom-cyl 1175 --bucket-cyl 1200 --min-transmission 30");
  ASSERT_EQ(flagged["warnings"].size(), 1u) << flagged["warnings"];
  EXPECT_NE(flagged["warnings"][0].get<std::string>().find("near-singular bucket dyad"), std::string::npos);
  EXPECT_TRUE(pose_json("--boom-cyl 1175 --bucket-cyl 1200 --min-transmission 10")["warnings"].empty());
}

TEST(CliPose, TableByDefault) {
  const CommandResult r = run_zbar("pose --boom-cyl 1800 --bucket-cyl 1500");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("lift capacity"), std::string::npos);
  EXPECT_NE(r.out.find("1800.000 mm"), std::string::npos);
  EXPECT_EQ(r.out.find("nan"), std::string::npos);
}

void expect_failure(const std::string& args, int code, const std::string& fragment) {
  const CommandResult r = run_zbar(args);
  EXPECT_EQ(r.exit_code, code) << args << "\n" << r.err;
  EXPECT_NE(r.err.find(fragment), std::string::npos) << args << "\n" << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST(CliPose, BadOptionsExitTwoNamingTheOption) {
  expect_failure("pose --boom-cyl 9000", 2, "--boom-cyl: 9000 mm is outside the boom cylinder's stroke");
  expect_failure("pose --bucket-cyl 100", 2, "--bucket-cyl: 100 mm is outside the bucket cylinder's stroke");
  expect_failure("pose --boom-cyl abc", 2, "--boom-cyl");
  expect_failure("pose --payload -5", 2, "--payload");
  expect_failure("pose --boom-cyl 1700 --boom-angle 3", 2, "excludes");
  expect_failure("pose --frobnicate", 2, "--frobnicate");
  expect_failure("pose --bucket-angle -60", 2, "--bucket-angle=-60");
  expect_failure("", 2, "subcommand");
}

TEST(CliPose, BadMachineFilesExitTwoNamingFileLineAndField) {
  TempDir dir;
  std::string text = read_text(kMachine);
  const std::string bad = std::regex_replace(text, std::regex("mass_kg = 1850.0"), "mass_kg = -1850.0");
  const auto path = dir.write("bad.toml", bad);
  const CommandResult r = run_zbar("pose " + path.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(path.string() + ":"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("bodies.boom.mass_kg"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("-1850"), std::string::npos) << r.err;
  expect_failure("pose " + (dir.path() / "missing.toml").string(), 2, "cannot open");
  const auto garbage = dir.write("garbage.toml", "[machine\nname = 1\n");
  expect_failure("pose " + garbage.string(), 2, garbage.string() + ":1:");
}

TEST(CliPose, NonAssemblingPoseExitsThreeWithTheReason) {
  TempDir dir;
  // A bucket link 40 mm long cannot reach the bucket from the bell crank.
  const auto path = dir.write("short-link.toml", read_text(kMachine) + "\n[bores.bucket_link]\nI = [2160.0, -160.0]\n");
  expect_failure("pose " + path.string(), 3, "bucket does not assemble");
}

}  // namespace
}  // namespace zbar::test
