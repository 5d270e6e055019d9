// `zbar study --report DIR` writes the same page as re-plotting the saved study with
// `zbar report`, and refuses a report path that is a file before doing any work.
#include <filesystem>
#include <sstream>

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include "support/run_command.hpp"

namespace zbar::test {
namespace {


TEST(CliStudyReport, ReportBesideTheStudyEqualsTheReplot) {
  TempDir dir;
  const auto json = dir.path() / "study.json";
  const auto direct = dir.path() / "direct";
  const auto replot = dir.path() / "replot";
  const CommandResult study = run_zbar("study --samples 400 --seed 7 --pose boom=1670.748,bucket=1449.966 "
                                       "--pose boom=1900,bucket=1600 --json " + json.string() + " --report " +
                                       direct.string() + " --no-pdf");
  ASSERT_EQ(study.exit_code, 0) << study.err;
  EXPECT_NE(study.out.find("report written: " + (direct / "index.html").string()), std::string::npos) << study.out;
  ASSERT_TRUE(std::filesystem::exists(direct / "index.html"));
  ASSERT_TRUE(std::filesystem::exists(direct / "figures" / "pose1-joint-F.png"));
  const CommandResult report =
      run_zbar("report " + json.string() + " --out " + replot.string() + " --no-pdf");
  ASSERT_EQ(report.exit_code, 0) << report.err;
  EXPECT_EQ(read_text(direct / "index.html"), read_text(replot / "index.html"));
}

// Outputs that say what they are: the payload of the forces in JSON and CSV, head-side
// pressures beside the forces, the worst joint, every written file named, poses numbered
// from 1 on the terminal, in the CSV and the JSON as on the page.
TEST(CliStudyReport, OutputsSayWhatTheyAre) {
  TempDir dir;
  const auto json = dir.path() / "s.json", csv = dir.path() / "s.csv", dump = dir.path() / "d.csv";
  const CommandResult r = run_zbar("study --samples 100 --grid 1x2 --json " + json.string() + " --csv " +
                                      csv.string() + " --dump-samples " + dump.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const auto& f : {json, csv, dump}) EXPECT_NE(r.out.find("wrote " + f.string()), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("at the full-scale payload, 6750.0 kg"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("worst  a9973_mm"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\n   1 "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\n   2 "), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("\n   0 "), std::string::npos) << r.out;

  const auto j = nlohmann::ordered_json::parse(read_text(json));
  EXPECT_EQ(j["cylinder_forces_payload_kg"].get<double>(), 6750.0);
  const auto& pose = j["poses"][1];
  EXPECT_EQ(pose["pose"].get<int>(), 2);
  const double pi = 3.14159265358979323846;
  EXPECT_NEAR(pose["cylinder_head_pressure_MPa"]["boom"]["mean"].get<double>(),
              pose["cylinder_force_N"]["boom"]["mean"].get<double>() / (2 * pi / 4 * 140.0 * 140.0), 1e-9);

  std::istringstream lines(read_text(csv));
  std::string header, first;
  std::getline(lines, header);
  std::getline(lines, first);
  EXPECT_NE(header.find(",force_payload_kg,"), std::string::npos) << header;
  EXPECT_NE(header.find(",boom_head_pressure_mean_MPa,"), std::string::npos) << header;
  EXPECT_EQ(first.rfind("1,", 0), 0u) << first;
  EXPECT_NE(first.find(",6750,"), std::string::npos) << first;
  std::istringstream dumped(read_text(dump));
  std::getline(dumped, header);
  std::getline(dumped, first);
  EXPECT_EQ(first.rfind("0,1,", 0), 0u) << first;  // sample 0 (samples are indices), pose 1
}

// Without --json the study prints its summary and writes nothing.
TEST(CliStudyReport, WithoutOutputsTheSummaryOnly) {
  TempDir dir;
  const CommandResult r = run_command("cd " + dir.path().string() + " && '" + std::string(ZBAR_EXE) + "' study --samples 100 --grid 1x1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("lift_nominal_kg"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("wrote nothing"), std::string::npos) << r.out;
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(CliStudyReport, ReportPathThatIsAFileIsRefused) {
  TempDir dir;
  const auto file = dir.write("taken", "x");
  const CommandResult r = run_zbar("study --samples 100 --json " + (dir.path() / "s.json").string() +
                                      " --report " + file.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--report"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "s.json"));
}

}  // namespace
}  // namespace zbar::test
