// The study command's bad options: a clear message naming the option, and exit 2.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "zbar/kinematics/machine_file.hpp"
#include "zbar/reports/io.hpp"
#include "zbar/tolerance/study.hpp"
#include "zbar/tolerance/study_json.hpp"
#include "support/run_command.hpp"

namespace {

using zbar::test::CommandResult;

CommandResult zbar(const std::string& args) { return zbar::test::run_zbar(args); }

// CTest runs each test as its own process, several at once: every process gets its own
// scratch folder so that one test never reads the file another has just written.
const zbar::test::TempDir& scratch() {
  static const zbar::test::TempDir dir;
  return dir;
}

std::string out_json() { return (scratch().path() / "study.json").string(); }

std::string read_file(const std::string& path) { return zbar::test::read_text(path); }

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t k = text.find(what); k != std::string::npos; k = text.find(what, k + 1)) ++n;
  return n;
}

// Plot samples for the first pose only unless --plot-poses all; a bad value exits 2.
TEST(StudyCli, PlotPosesFirstOrAll) {
  ASSERT_EQ(zbar("study --samples 64 --plot-samples 8 --grid 2x2 --json " + out_json()).exit_code, 0);
  EXPECT_EQ(count_of(read_file(out_json()), "\"plot_samples\""), 1u);
  ASSERT_EQ(zbar("study --samples 64 --plot-samples 8 --grid 2x2 --plot-poses all --json " + out_json()).exit_code, 0);
  EXPECT_EQ(count_of(read_file(out_json()), "\"plot_samples\""), 4u);
  const CommandResult r = zbar("study --plot-poses some --json " + out_json());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--plot-poses"), std::string::npos) << r.err;
}

// Without --report the study is written pose by pose: the same bytes as the whole
// document, indented (no plot samples) and on one line (plot samples).
TEST(StudyCli, StreamedStudyEqualsTheWholeDocument) {
  using namespace zbar;
  const Model model = default_model();
  const std::vector<tolerance::StudyPose> poses = {{1175.0, 1590.0}, {2185.0, 1590.0}};  // --grid 2x1
  for (const int plot : {0, 4}) {
    ASSERT_EQ(zbar("study --samples 40 --grid 2x1 --plot-samples " + std::to_string(plot) + " --json " + out_json()).exit_code, 0);
    tolerance::StudyOptions o;
    o.samples = 40;
    o.plot_samples = plot;
    const tolerance::StudyResult r = tolerance::run_study(model, model.machine().tolerance, poses, o);
    EXPECT_EQ(read_file(out_json()), reports::to_json_text(tolerance::to_json(r), plot > 0 ? -1 : 2)) << "--plot-samples " << plot;
  }
}

// The JSON's poses are formatted in blocks of 32 on --threads threads: a grid of 49 poses (two
// blocks) gives the same file on 1, 2 and 3 threads, beside a report or not.
TEST(StudyCli, JsonIsTheSameOnAnyThreads) {
  std::string first;
  for (const char* threads : {"1", "2", "3"})
    for (const bool report : {false, true}) {
      const std::string args = std::string("study --samples 30 --grid 7x7 --plot-samples 5 --threads ") + threads + " --json " + out_json() +
                               (report ? " --report " + (scratch().path() / "report").string() + " --no-pdf" : std::string());
      const CommandResult r = zbar(args);
      ASSERT_EQ(r.exit_code, 0) << args << "\n" << r.err;
      const std::string text = read_file(out_json());
      EXPECT_EQ(count_of(text, "\"pose\":"), 49u);
      if (first.empty()) first = text;
      else EXPECT_EQ(text, first) << args;
    }
}

TEST(StudyCli, ZeroSamplesIsABadOption) {
  const CommandResult r = zbar("study --samples 0 --json " + out_json());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--samples"), std::string::npos) << r.err;
}

// --regression-samples: every sample is allowed (the default regresses the first 20,000); a
// negative count is refused naming the option, and 0 leaves the regression block empty.
TEST(StudyCli, RegressionSamplesIsBoundAndChecked) {
  const CommandResult bad = zbar("study --samples 100 --regression-samples -1 --json " + out_json());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--regression-samples"), std::string::npos) << bad.err;
  ASSERT_EQ(zbar("study --samples 100 --pose boom=1700,bucket=1500 --regression-samples 0 --json " + out_json()).exit_code, 0);
  EXPECT_NE(read_file(out_json()).find("\"contributions_regression\":{}"), std::string::npos);
  ASSERT_EQ(zbar("study --samples 100 --pose boom=1700,bucket=1500 --regression-samples 100 --json " + out_json()).exit_code, 0);
  EXPECT_NE(read_file(out_json()).find("\"contributions_regression\":{\""), std::string::npos);
}

TEST(StudyCli, UnknownJointIsABadOption) {
  const CommandResult r = zbar("study --joint-radius Q=0.3 --json " + out_json());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--joint-radius"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("unknown joint 'Q'"), std::string::npos) << r.err;
}

TEST(StudyCli, PoseOutsideTheStrokeIsABadOption) {
  const CommandResult r = zbar("study --pose boom=5000,bucket=1500 --json " + out_json());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--pose"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("stroke"), std::string::npos) << r.err;
}

TEST(StudyCli, MalformedPoseGridAndMethodAreBadOptions) {
  EXPECT_EQ(zbar("study --pose boom=abc --json " + out_json()).exit_code, 2);
  EXPECT_EQ(zbar("study --pose lift=3 --json " + out_json()).exit_code, 2);
  EXPECT_EQ(zbar("study --grid 5by5 --json " + out_json()).exit_code, 2);
  EXPECT_EQ(zbar("study --method bogus --json " + out_json()).exit_code, 2);
}

TEST(StudyCli, SmallStudyWritesJsonAndCsv) {
  const std::string csv = (scratch().path() / "study.csv").string();
  const CommandResult r = zbar("study --samples 200 --grid 2x2 --model joint --json " + out_json() + " --csv " + csv);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(out_json()));
  std::ifstream in(csv);
  int lines = 0;
  for (std::string line; std::getline(in, line);) ++lines;
  EXPECT_EQ(lines, 1 + 4);
  std::filesystem::remove(out_json());
  std::filesystem::remove(csv);
}

}  // namespace
