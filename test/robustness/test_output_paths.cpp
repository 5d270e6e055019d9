// Every output path of every command is checked before any work: exit 2 naming the option
// and the path, and nothing else written. Also the thread cap of zbar study.
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/run_command.hpp"
#include "zbar/reports/io.hpp"

namespace zbar {
namespace {

namespace fs = std::filesystem;
using test::run_command;
using test::TempDir;

const std::string kZbar = ZBAR_EXE;

struct Command {
  std::string name;
  // The command line with every output given as {OPTION} placeholders filled below.
  std::string line;
  std::vector<std::string> file_options;
  std::vector<std::string> dir_options;
};

// A command line whose outputs are all good paths in `dir`, except `bad_option` given `bad`.
std::string fill(const Command& c, const fs::path& dir, const std::string& bad_option, const std::string& bad) {
  std::string s = c.line;
  for (const auto& o : c.file_options) s += " " + o + " " + (o == bad_option ? bad : (dir / ("good" + o + ".out")).string());
  for (const auto& o : c.dir_options) s += " " + o + " " + (o == bad_option ? bad : (dir / ("good" + o + ".d")).string());
  return s;
}

std::vector<Command> commands(const fs::path& measurements) {
  const std::string study_json = std::string(ZBAR_EXAMPLES_DIR) + "/studies/reference-joint-10k.json";
  return {
      {"study", kZbar + " study --samples 20 --grid 1x1 --plot-samples 0", {"--json", "--csv", "--dump-samples"}, {"--report"}},
      {"report", kZbar + " report " + study_json + " --no-pdf", {}, {"--out"}},
      {"simulate-measurements", kZbar + " simulate-measurements --perturb-seed 1 --poses 3", {"--out", "--truth"}, {}},
      {"calibrate", kZbar + " calibrate " + measurements.string() + " --no-pdf", {"--out", "--json"}, {"--report"}},
      {"calibrate --plan", kZbar + " calibrate --plan --poses 2 --grid 3", {"--out", "--json"}, {}},
  };
}

void expect_refused_before_work(const Command& c, const TempDir& tmp, const std::string& option, const std::string& bad,
                                const std::string& why) {
  const fs::path dir = tmp.path() / ("run-" + std::to_string(std::hash<std::string>{}(c.name + option + bad)));
  fs::create_directories(dir);
  const auto r = run_command(fill(c, dir, option, bad));
  SCOPED_TRACE(c.name + " " + option + " " + bad + " (" + why + ")");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("option " + option + ": " + bad + ": "), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
  // Nothing was done: no output printed, no other output written.
  EXPECT_EQ(r.out, "");
  for (const auto& e : fs::directory_iterator(dir)) ADD_FAILURE() << "wrote " << e.path();
}

class OutputPaths : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = new TempDir;
    const auto r = run_command(kZbar + " simulate-measurements --perturb-seed 3 --poses 4 --out " +
                               (tmp_->path() / "m.csv").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    fs::create_directories(tmp_->path() / "existing-dir");
    tmp_->write("plain-file", "x");
  }
  static void TearDownTestSuite() {
    delete tmp_;
    tmp_ = nullptr;
  }
  static TempDir* tmp_;
};
TempDir* OutputPaths::tmp_ = nullptr;

TEST_F(OutputPaths, EveryFileOutputOfEveryCommandIsCheckedFirst) {
  const fs::path t = tmp_->path();
  for (const Command& c : commands(t / "m.csv"))
    for (const std::string& o : c.file_options) {
      expect_refused_before_work(c, *tmp_, o, (t / "existing-dir").string(), "a directory");
      expect_refused_before_work(c, *tmp_, o, (t / "no-such-folder" / "x.out").string(), "a missing folder");
      expect_refused_before_work(c, *tmp_, o, "/proc/x.out", "a folder nothing can be created in");
    }
  // The same helper checks every option, so the rarer cases once.
  const Command study = commands(t / "m.csv").front();
  expect_refused_before_work(study, *tmp_, "--json", (t / "plain-file" / "x.out").string(), "a folder that is a file");
  expect_refused_before_work(study, *tmp_, "--dump-samples", "/dev/null", "a device, which the rename would replace");
}

TEST_F(OutputPaths, EveryDirectoryOutputOfEveryCommandIsCheckedFirst) {
  const fs::path t = tmp_->path();
  for (const Command& c : commands(t / "m.csv"))
    for (const std::string& o : c.dir_options) {
      expect_refused_before_work(c, *tmp_, o, (t / "plain-file").string(), "a file");
      expect_refused_before_work(c, *tmp_, o, (t / "plain-file" / "sub").string(), "under a file");
      expect_refused_before_work(c, *tmp_, o, "/proc/zbar-report", "under a folder nothing can be created in");
    }
}

TEST_F(OutputPaths, TwoOutputsOnOneFileAndAnOutputOverTheInputAreRefused) {
  const fs::path t = tmp_->path();
  auto r = run_command(kZbar + " study --samples 20 --grid 1x1 --json " + (t / "same.json").string() + " --csv " +
                       (t / "." / "same.json").string());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("option --csv: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("is also the --json file"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(t / "same.json"));
  const std::string before = test::read_text(t / "m.csv");
  r = run_command(kZbar + " calibrate " + (t / "m.csv").string() + " --out " + (t / "m.csv").string());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("option --out: "), std::string::npos) << r.err;
  EXPECT_EQ(test::read_text(t / "m.csv"), before);
}

TEST_F(OutputPaths, GoodPathsStillWorkAndAMissingReportFolderIsCreated) {
  const fs::path t = tmp_->path() / "good";
  fs::create_directories(t);
  const auto r = run_command(kZbar + " study --samples 20 --grid 1x1 --plot-samples 0 --no-pdf --json " +
                             (t / "s.json").string() + " --csv " + (t / "s.csv").string() + " --report " +
                             (t / "new" / "report").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::is_regular_file(t / "s.json"));
  EXPECT_TRUE(fs::is_regular_file(t / "s.csv"));
  EXPECT_TRUE(fs::is_regular_file(t / "new" / "report" / "index.html"));
}

TEST(StudyThreads, AHundredThousandThreadsIsABadOptionNotACrash) {
  // Was a segmentation fault (exit 139): TBB could not create the threads.
  TempDir t;
  const auto r = run_command(kZbar + " study --threads 100000 --samples 100 --json " + (t.path() / "x.json").string());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("option --threads: threads = 100000: must be at most 1024"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(t.path() / "x.json"));
}

TEST(StudyThreads, MoreThreadsThanCoresUpToTheCapStillGiveTheSameStudy) {
  TempDir t;
  const std::string base = kZbar + " study --samples 300 --grid 1x1 --plot-samples 0 --json ";
  ASSERT_EQ(run_command(base + (t.path() / "a.json").string() + " --threads 1").exit_code, 0);
  const auto r = run_command(base + (t.path() / "b.json").string() + " --threads 64");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The JSON carries no thread count or timing: it is byte-identical for any --threads.
  EXPECT_EQ(test::read_text(t.path() / "a.json"), test::read_text(t.path() / "b.json"));
}

TEST(CheckOutputs, NamesOptionAndPathAndSkipsOptionsNotGiven) {
  TempDir t;
  using reports::OutputPath;
  EXPECT_NO_THROW(reports::check_outputs({{"--json", ""}, {"--report", "", OutputPath::Kind::Directory}}));
  EXPECT_NO_THROW(reports::check_outputs({{"--json", t.path() / "x.json"}, {"--report", t.path() / "a/b/c", OutputPath::Kind::Directory}}));
  try {
    reports::check_outputs({{"--csv", t.path()}});
    ADD_FAILURE() << "accepted a directory as a file";
  } catch (const reports::OutputPathError& e) {
    EXPECT_EQ(std::string(e.what()), "option --csv: " + t.path().string() + ": is a directory, not a file");
  }
  // Nothing is left behind by the probe.
  EXPECT_TRUE(fs::is_empty(t.path()));
}

}  // namespace
}  // namespace zbar
