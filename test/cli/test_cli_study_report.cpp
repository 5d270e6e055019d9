// `zbar study --report DIR` writes the same page as re-plotting the saved study with
// `zbar report`, and refuses a report path that is a file before doing any work.
#include <filesystem>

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
