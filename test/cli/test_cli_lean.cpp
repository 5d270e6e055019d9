// zbar (study and pose in a process without the heavy libraries) against zbar-full.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "support/run_command.hpp"

namespace {
using zbar::test::read_text;
using zbar::test::run_command;
using zbar::test::run_zbar;
using zbar::test::TempDir;

const std::string kFull = (std::filesystem::path(ZBAR_EXE).parent_path() / "zbar-full").string();

TEST(LeanCli, StudyAndPoseWriteZbarFullsBytes) {
  TempDir dir;
  const std::string a = (dir.path() / "a.json").string(), b = (dir.path() / "b.json").string();
  const std::string args = " study --samples 300 --grid 2x2 --threads 2 --plot-samples 20 --json ";
  const auto lean = run_zbar(args + a), full = run_command("'" + kFull + "'" + args + b);
  ASSERT_EQ(lean.exit_code, 0) << lean.err;
  ASSERT_EQ(full.exit_code, 0) << full.err;
  EXPECT_EQ(read_text(a), read_text(b));
  const std::string pose = " pose --boom-cyl 1700 --bucket-cyl 1500 --payload 3000";
  EXPECT_EQ(run_zbar(pose).out, run_command("'" + kFull + "'" + pose).out);
}

TEST(LeanCli, EveryOtherCommandLineIsZbarFulls) {
  for (const std::string args : {"--help", "--version", "study --help", "study --samplez 3", "frob",
                                 "compare --help", "pose --payload -1"}) {
    const auto lean = run_zbar(args);
    auto full = run_command("'" + kFull + "' " + args);
    // Help names the program as it was run (argv[0], which zbar passes on).
    for (std::size_t k; (k = full.out.find(kFull)) != std::string::npos;) full.out.replace(k, kFull.size(), ZBAR_EXE);
    EXPECT_EQ(lean.exit_code, full.exit_code) << args;
    EXPECT_EQ(lean.out, full.out) << args;
    EXPECT_EQ(lean.err, full.err) << args;
  }
}

}  // namespace
