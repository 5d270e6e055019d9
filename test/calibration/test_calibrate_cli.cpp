// The calibration commands end to end, through the built zbar binary: bad input is named
// with its file and line and exits 2; a good run writes files every command accepts.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "support/run_command.hpp"

namespace {

namespace fs = std::filesystem;

struct CommandResult {
  int exit_code;
  std::string output;  // stdout and stderr
};

CommandResult run(const std::string& args) {
  const zbar::test::CommandResult r = zbar::test::run_zbar(args);
  return CommandResult{r.exit_code, r.out + r.err};
}

class CalibrateCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("zbar-calibrate-cli-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path(name)) << text;
    return path(name);
  }
  fs::path dir_;
};

const std::string kHeader = "pose,boom_cyl_mm,bucket_cyl_mm,kind,target,x_mm,y_mm,angle_deg,sigma\n";
const std::string kRow = "p1,1670.748,1449.966,point,F,2874.7,0,,0.02\n";

TEST_F(CalibrateCli, SimulateThenCalibrateWritesAnAsBuiltMachineThatPoses) {
  CommandResult r = run("simulate-measurements --perturb-seed 3 --perturb-scale 3 --poses 12 --offsets 2,-1 --out " +
              path("m.csv") + " --truth " + path("truth.toml"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run("calibrate " + path("m.csv") + " --out " + path("as-built.toml") + " --json " + path("r.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("converged"), std::string::npos);
  std::ifstream json(path("r.json"));
  std::stringstream ss;
  ss << json.rdbuf();
  const std::string j = ss.str();
  for (const char* key : {"\"link_lengths_mm\"", "\"boom:A-F\"", "\"sensor_offsets_mm\"", "\"residual_rms\"",
                          "\"condition_number\"", "\"unidentifiable\"", "\"poses\"", "\"residual_before\""})
    EXPECT_NE(j.find(key), std::string::npos) << key;
  EXPECT_EQ(j.find("NaN"), std::string::npos);
  r = run("pose " + path("as-built.toml"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  // Its own name (the measurement file's stem), never the drawing's, and where it came from.
  EXPECT_NE(r.output.find("machine m\n"), std::string::npos) << r.output;
  const std::string as_built = zbar::test::read_text(path("as-built.toml"));
  EXPECT_NE(as_built.find("written by zbar calibrate from the measurements " + path("m.csv")), std::string::npos)
      << as_built;
  EXPECT_NE(as_built.find("prior machine 'zbar-15t'"), std::string::npos) << as_built;
  EXPECT_NE(as_built.find("containment = 0.95\n"), std::string::npos) << as_built;
  const std::string truth = zbar::test::read_text(path("truth.toml"));
  EXPECT_NE(truth.find("boom_stroke_offset_mm = 2.0\nbucket_stroke_offset_mm = -1.0\n"), std::string::npos) << truth;
  EXPECT_NE(truth.find("written by zbar simulate-measurements"), std::string::npos) << truth;
  r = run("calibrate " + path("m.csv") + " --name serial-4711 --out " + path("named.toml"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(zbar::test::read_text(path("named.toml")).find("name = 'serial-4711'"), std::string::npos);
  r = run("pose " + path("truth.toml") + " --json");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  // A machine given explicitly, and the truth file as the true machine of a new simulation.
  r = run("simulate-measurements --as-built " + path("truth.toml") + " --poses 4 --kinds point,angle --out " +
          path("m2.csv"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  r = run("simulate-measurements --perturb-seed 4 --poses 6 --planned --out " + path("m3.csv"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("at 6 poses"), std::string::npos) << r.output;
}

// One row's target typed A instead of D: exit 4, the line named, the robust loss suggested,
// no as-built file; with --loss huber the fit passes and still names the row.
TEST_F(CalibrateCli, PlantedWrongRowIsAMisfitWithItsOwnExitCode) {
  CommandResult r = run("simulate-measurements --perturb-seed 3 --poses 12 --out " + path("m.csv"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(path("m.csv"));
  std::string header, first, rest, line;
  std::getline(in, header);
  std::getline(in, first);
  while (std::getline(in, line)) rest += line + "\n";
  const std::string planted = ",point,D,";
  ASSERT_NE(first.find(planted), std::string::npos) << first;
  first.replace(first.find(planted), planted.size(), ",point,A,");
  write("bad.csv", header + "\n" + first + "\n" + rest);

  r = run("calibrate " + path("bad.csv") + " --out " + path("as-built.toml") + " --json " + path("r.json"));
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find("misfit"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("line 2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--loss huber"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("as-built.toml")));
  ASSERT_TRUE(fs::exists(path("r.json")));  // the report of what went wrong
  const std::string json = zbar::test::read_text(path("r.json"));
  EXPECT_NE(json.find("\"status\": \"misfit\""), std::string::npos);

  r = run("calibrate " + path("bad.csv") + " --out " + path("as-built.toml") + " --loss huber");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("line 2"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(path("as-built.toml")));
}

// The default output is one line of summary; --verbose gives the tables and the solver's report.
TEST_F(CalibrateCli, BriefByDefaultFullWithVerbose) {
  CommandResult r = run("simulate-measurements --perturb-seed 3 --poses 6 --out " + path("m.csv"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run("calibrate " + path("m.csv") + " --out " + path("a.toml"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("Minimizer iterations"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("link length"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("Calibration: converged after"), std::string::npos) << r.output;
  r = run("calibrate " + path("m.csv") + " --out " + path("a.toml") + " --verbose");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("Minimizer iterations"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("link length"), std::string::npos) << r.output;
}

TEST_F(CalibrateCli, PlanProposesPoses) {
  const CommandResult r = run("calibrate --plan --poses 6 --grid 5 --out " + path("plan.csv"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("planned std"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(path("plan.csv")));
  EXPECT_NE(r.output.find("wrote the planned poses to " + path("plan.csv")), std::string::npos) << r.output;
  EXPECT_EQ(run("calibrate --plan --kind distance").exit_code, 2);
}

struct BadCase {
  const char* name;
  std::string text;
  const char* where;    // "m.csv:LINE"
  const char* message;  // part of the message
};

TEST_F(CalibrateCli, BadMeasurementsExitTwoNamingTheLine) {
  const BadCase cases[] = {
      {"missing column", "pose,boom_cyl_mm,bucket_cyl_mm,kind,target,x_mm,y_mm,sigma\n", "m.csv:1:",
       "missing column 'angle_deg'"},
      {"unknown target", kHeader + kRow + "p1,1670.748,1449.966,point,Z,1,2,,0.02\n", "m.csv:3:", "unknown joint 'Z'"},
      {"unknown kind", kHeader + "p1,1670.748,1449.966,laser,F,1,2,,0.02\n", "m.csv:2:", "unknown kind 'laser'"},
      {"non-positive sigma", kHeader + "p1,1670.748,1449.966,point,F,1,2,,0\n", "m.csv:2:", "must be positive"},
      {"inconsistent readings", kHeader + kRow + "p1,1670.748,1450,point,E,1,2,,0.02\n", "m.csv:3:",
       "every row of a pose carries the same readings"},
      {"does not assemble", kHeader + kRow + "p2,1670.748,5000,point,F,1,2,,0.02\n", "m.csv:3:", "does not assemble"},
  };
  for (const BadCase& c : cases) {
    const std::string file = write("m.csv", c.text);
    const CommandResult r = run("calibrate " + file + " --out " + path("out.toml"));
    EXPECT_EQ(r.exit_code, 2) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find(c.where), std::string::npos) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.name << ": " << r.output;
    EXPECT_FALSE(fs::exists(path("out.toml"))) << c.name;
  }
}

TEST_F(CalibrateCli, TooFewObservationsIsAnExplainedRefusal) {
  const std::string file = write("m.csv", kHeader + "p1,1670.748,1449.966,angle,boom,,,0,0.05\n");
  CommandResult r = run("calibrate " + file + " --out " + path("out.toml"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("calibration refused: too few observations"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("out.toml")));
  r = run("calibrate " + file + " --fix-offsets --out " + path("out.toml"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

TEST_F(CalibrateCli, BadOptions) {
  const std::string file = write("m.csv", kHeader + kRow);
  EXPECT_EQ(run("calibrate " + file).exit_code, 2);  // no --out
  EXPECT_EQ(run("calibrate " + file + " --out " + path("o.toml") + " --loss square").exit_code, 2);
  EXPECT_EQ(run("calibrate " + file + " --out " + path("o.toml") + " --prior-scale -1").exit_code, 2);
  EXPECT_EQ(run("calibrate " + path("missing.csv") + " --out " + path("o.toml")).exit_code, 2);
  EXPECT_EQ(run("simulate-measurements --poses 3 --out " + path("s.csv")).exit_code, 2);  // no truth
  EXPECT_EQ(run("simulate-measurements --perturb-seed 1 --poses 3 --point-targets Q --out " + path("s.csv")).exit_code, 2);
  EXPECT_EQ(run("simulate-measurements --perturb-seed 1 --poses 3 --noise-mm 0 --out " + path("s.csv")).exit_code, 2);
}

}  // namespace
