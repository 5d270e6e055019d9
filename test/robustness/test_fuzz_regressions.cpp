// Every input the fuzzers found (test/fuzz/corpus/<reader>/regression-*) run through the
// command that reads such files: refused with exit 2 or accepted, never an internal error
// (exit 1) or a crash. The harnesses replay them too; this holds the binary to it in the
// ordinary GCC build and under ASan in .ci/run.
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/run_command.hpp"

namespace zbar {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> regressions(const std::string& reader) {
  std::vector<fs::path> out;
  const fs::path dir = fs::path(ZBAR_SOURCE_DIR) / "test" / "fuzz" / "corpus" / reader;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().rfind("regression-", 0) == 0) out.push_back(e.path());
  return out;
}

void expect_clean_exit(const std::string& command, std::initializer_list<int> allowed) {
  const auto r = test::run_command(command);
  bool ok = false;
  for (int code : allowed) ok = ok || r.exit_code == code;
  EXPECT_TRUE(ok) << command << "\nexit " << r.exit_code << "\n" << r.err;
  EXPECT_EQ(r.err.find("internal error"), std::string::npos) << command << "\n" << r.err;
}

TEST(FuzzRegressions, ReportJsonIsRefusedOrPlottedNeverAnInternalError) {
  test::TempDir t;
  int n = 0;
  for (const std::string reader : {"study_json", "calibration_json"})
    for (const fs::path& f : regressions(reader))
      expect_clean_exit(std::string(ZBAR_EXE) + " report " + f.string() + " --no-pdf --out " +
                            (t.path() / std::to_string(n++)).string(),
                        {0, 2});
  EXPECT_GT(n, 0);
}

TEST(FuzzRegressions, MachineFilesAndMeasurementsAreRefusedOrUsed) {
  for (const fs::path& f : regressions("machine_toml"))
    expect_clean_exit(std::string(ZBAR_EXE) + " pose " + f.string(), {0, 2, 3});
  test::TempDir t;
  for (const fs::path& f : regressions("measurements_csv"))
    expect_clean_exit(std::string(ZBAR_EXE) + " calibrate " + f.string() + " --out " + (t.path() / "m.toml").string(),
                      {0, 1 /* a fit that does not converge says so */, 2});
}

}  // namespace
}  // namespace zbar
