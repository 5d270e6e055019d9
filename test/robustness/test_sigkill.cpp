// zbar study --json F killed (SIGKILL) at several moments, the write itself among them:
// afterwards F is the previous file, or absent when there was none, or the whole new one;
// never a truncated one, and nothing is left beside it that a later run would trip over.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "support/child_process.hpp"
#include "support/run_command.hpp"
#include "zbar/reports/io.hpp"

namespace zbar {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Big enough that writing takes a few milliseconds (3.6 MB of JSON), small enough to be quick.
std::vector<std::string> study_args(const fs::path& json, int seed) {
  return {ZBAR_EXE,          "study",   "--samples", "5000", "--grid", "1x2", "--plot-samples", "5000", "--threads",
          "1",               "--seed",  std::to_string(seed), "--json", json.string()};
}

using test::exited;
using test::spawn;
using test::wait_for;
using test::writing_into;

class SigKill : public ::testing::Test {
 protected:
  void SetUp() override {
    out_ = tmp_.path() / "out";
    fs::create_directories(out_);
    json_ = out_ / "study.json";
    // What an uninterrupted run with the new seed writes (the JSON is deterministic).
    const auto t0 = Clock::now();
    ASSERT_EQ(wait_for(spawn(study_args(tmp_.path() / "new.json", 2))), 0);
    run_time_ = Clock::now() - t0;
    new_ = test::read_text(tmp_.path() / "new.json");
    ASSERT_GT(new_.size(), 1'000'000u);
  }

  // After a kill: F is `previous` (empty: absent) or the whole new file, and the folder holds
  // nothing else but, at most, the named temporaries of killed processes (each killed in the
  // instant between naming and renaming). The next completed write removes them; until then a
  // temporary of an earlier kill may still be there when a later process is killed before it
  // writes, so every killed process's name is allowed here and the tests end with a whole run
  // that must leave the folder clean.
  void check_after_kill(pid_t killed, const std::string& previous, bool* kept_previous) {
    killed_.insert(".study.json.tmp." + std::to_string(killed));
    if (fs::exists(json_)) {
      const std::string now = test::read_text(json_);
      EXPECT_TRUE(now == new_ || (!previous.empty() && now == previous))
          << "F has " << now.size() << " bytes: neither the previous file (" << previous.size()
          << ") nor the whole new one (" << new_.size() << ")";
      *kept_previous = !previous.empty() && now == previous;
    } else {
      EXPECT_TRUE(previous.empty()) << "the previous file vanished";
      *kept_previous = previous.empty();
    }
    for (const auto& e : fs::directory_iterator(out_)) {
      const std::string name = e.path().filename().string();
      if (name == "study.json") continue;
      EXPECT_EQ(killed_.count(name), 1u) << "left behind: " << name;
      leftover_ = true;
    }
  }

  void restore(const std::string& previous) {
    if (previous.empty()) fs::remove(json_);
    else if (test::read_text(json_) != previous) reports::write_file_atomically(json_, previous);
  }

  test::TempDir tmp_;
  fs::path out_, json_;
  Clock::duration run_time_{};
  std::string new_;
  bool leftover_ = false;
  std::set<std::string> killed_;  // the named temporaries killed processes may have left

  // A later run is not tripped up by anything a killed one left, and leaves nothing itself.
  void expect_a_whole_run_leaves_the_folder_clean() {
    ASSERT_EQ(wait_for(spawn(study_args(json_, 2))), 0);
    EXPECT_EQ(test::read_text(json_), new_);
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(out_)) names.insert(e.path().filename().string());
    EXPECT_EQ(names, std::set<std::string>{"study.json"});
  }
};

TEST_F(SigKill, AtFixedMomentsTheStudyJsonIsNeverHalfWritten) {
  ASSERT_EQ(wait_for(spawn(study_args(json_, 1))), 0);
  const std::string previous = test::read_text(json_);
  ASSERT_NE(previous, new_);
  for (double fraction : {0.0, 0.2, 0.5, 0.8, 0.95}) {
    SCOPED_TRACE("killed at " + std::to_string(fraction) + " of the run time");
    const pid_t pid = spawn(study_args(json_, 2));
    std::this_thread::sleep_for(std::chrono::duration_cast<Clock::duration>(run_time_ * fraction));
    ::kill(pid, SIGKILL);
    wait_for(pid);
    bool kept = false;
    check_after_kill(pid, previous, &kept);
    restore(previous);
  }
  expect_a_whole_run_leaves_the_folder_clean();
}

TEST_F(SigKill, DuringTheWriteItselfTheStudyJsonIsThePreviousOneOrAbsent) {
  for (const bool had_previous : {true, false}) {
    SCOPED_TRACE(had_previous ? "over a previous file" : "with no previous file");
    std::string previous;
    if (had_previous) {
      ASSERT_EQ(wait_for(spawn(study_args(json_, 1))), 0);
      previous = test::read_text(json_);
    } else {
      fs::remove(json_);
    }
    // Killed the moment it opens its file; tried a few times, as the write lasts milliseconds.
    int caught = 0;
    for (int attempt = 0; attempt < 8 && caught == 0; ++attempt) {
      const pid_t pid = spawn(study_args(json_, 2));
      bool seen = false;
      while (!(seen = writing_into(pid, out_)))
        if (exited(pid)) break;
      if (!seen) {
        restore(previous);
        continue;
      }
      ::kill(pid, SIGKILL);
      wait_for(pid);
      bool kept = false;
      check_after_kill(pid, previous, &kept);
      if (kept) ++caught;
      restore(previous);
    }
    EXPECT_GT(caught, 0) << "no kill landed inside the write in 8 attempts";
  }
  expect_a_whole_run_leaves_the_folder_clean();
}

}  // namespace
}  // namespace zbar
