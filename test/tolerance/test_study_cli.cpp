// The study command's bad options: a clear message naming the option, and exit 2.
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>

namespace {

struct CliRun {
  int exit_code = -1;
  std::string err;
};

CliRun zbar(const std::string& args) {
  const auto dir = std::filesystem::temp_directory_path();
  const std::string err_path = (dir / ("zbar_study_cli_" + std::to_string(::getpid()) + ".err")).string();
  const std::string cmd = std::string("'") + ZBAR_CLI + "' " + args + " > /dev/null 2> '" + err_path + "'";
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(err_path);
  std::stringstream ss;
  ss << in.rdbuf();
  r.err = ss.str();
  std::filesystem::remove(err_path);
  return r;
}

std::string out_json() { return (std::filesystem::temp_directory_path() / "zbar_study_cli.json").string(); }

TEST(StudyCli, ZeroSamplesIsABadOption) {
  const CliRun r = zbar("study --samples 0 --json " + out_json());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--samples"), std::string::npos) << r.err;
}

TEST(StudyCli, UnknownJointIsABadOption) {
  const CliRun r = zbar("study --joint-radius Q=0.3 --json " + out_json());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--joint-radius"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("unknown joint 'Q'"), std::string::npos) << r.err;
}

TEST(StudyCli, PoseOutsideTheStrokeIsABadOption) {
  const CliRun r = zbar("study --pose boom=5000,bucket=1500 --json " + out_json());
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
  const std::string csv = (std::filesystem::temp_directory_path() / "zbar_study_cli.csv").string();
  const CliRun r = zbar("study --samples 200 --grid 2x2 --model joint --json " + out_json() + " --csv " + csv);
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
