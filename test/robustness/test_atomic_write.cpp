// The atomic writer: whole files only, nothing left beside them, links written through, and
// what a killed writer left removed by the next write.
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "support/run_command.hpp"
#include "zbar/reports/io.hpp"

namespace zbar {
namespace {

namespace fs = std::filesystem;
using reports::write_file_atomically;

std::set<std::string> names_in(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.insert(e.path().filename().string());
  return out;
}

// A pid that ran and no longer does.
pid_t finished_pid() {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return pid;
}

TEST(AtomicWrite, WritesAndReplacesLeavingNothingBeside) {
  test::TempDir t;
  const fs::path f = t.path() / "a.json";
  write_file_atomically(f, "first\n");
  EXPECT_EQ(test::read_text(f), "first\n");
  write_file_atomically(f, std::string(3'000'000, 'x'));
  EXPECT_EQ(fs::file_size(f), 3'000'000u);
  write_file_atomically(f, "");
  EXPECT_EQ(test::read_text(f), "");
  EXPECT_EQ(names_in(t.path()), std::set<std::string>{"a.json"});
}

TEST(AtomicWrite, RemovesTheTemporariesOfDeadWritersOnly) {
  test::TempDir t;
  const fs::path f = t.path() / "s.json";
  const std::string dead = ".s.json.tmp." + std::to_string(finished_pid());
  const std::string alive = ".s.json.tmp." + std::to_string(::getppid());
  const std::string other = ".t.json.tmp." + std::to_string(finished_pid());
  for (const auto& n : {dead, alive, other}) t.write(n, "half a fil");
  write_file_atomically(f, "whole\n");
  EXPECT_EQ(names_in(t.path()), (std::set<std::string>{"s.json", alive, other}));
  // The named temporary of figure writers takes the same care.
  t.write(dead, "half");
  const fs::path tmp = reports::temporary_path_for(f);
  EXPECT_EQ(tmp, t.path() / (".s.json.tmp." + std::to_string(::getpid())));
  EXPECT_FALSE(fs::exists(t.path() / dead));
}

TEST(AtomicWrite, WritesThroughASymbolicLink) {
  test::TempDir t;
  fs::create_directories(t.path() / "real");
  const fs::path target = t.path() / "real" / "study.json";
  write_file_atomically(target, "old\n");
  fs::create_symlink(target, t.path() / "link.json");
  write_file_atomically(t.path() / "link.json", "new\n");
  EXPECT_TRUE(fs::is_symlink(t.path() / "link.json"));
  EXPECT_EQ(test::read_text(target), "new\n");
}

TEST(AtomicWrite, RefusesADirectoryAndAMissingFolderNamingThePath) {
  test::TempDir t;
  EXPECT_THROW(write_file_atomically(t.path(), "x"), std::runtime_error);
  try {
    write_file_atomically(t.path() / "nope" / "x.json", "x");
    ADD_FAILURE() << "wrote into a missing folder";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("x.json"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_empty(t.path()));
}

}  // namespace
}  // namespace zbar
