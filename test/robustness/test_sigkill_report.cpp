// zbar study --report R killed (SIGKILL) at several moments, over a larger study's report
// and over none: afterwards R is the previous report whole (the same files, byte for byte),
// or absent when there was none, or the whole new one; never a page beside another study's
// figures. A report folder with a user's file keeps it through kills, and whatever a killed
// writer left is cleared by the next whole run.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "support/child_process.hpp"
#include "support/run_command.hpp"
#include "zbar/reports/report_folder.hpp"

namespace zbar {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using Snapshot = std::map<std::string, std::string>;  // relative path -> content ("/" for a folder)

// --no-pdf: cairo stamps PDFs with the time, and the comparison is byte for byte.
std::vector<std::string> report_args(const fs::path& dir, const std::string& grid) {
  return {ZBAR_EXE, "study", "--samples", "2000", "--grid", grid, "--threads", "1", "--no-pdf", "--report", dir.string()};
}

using test::exited;
using test::spawn;
using test::wait_for;
using test::writing_into;

Snapshot snapshot(const fs::path& root) {
  Snapshot out;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    const std::string rel = e.path().lexically_relative(root).generic_string();
    out[rel] = e.is_directory() ? "/" : test::read_text(e.path());
  }
  return out;
}

std::set<std::string> names_in(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.insert(e.path().filename().string());
  return out;
}

class SigKillReport : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(wait_for(spawn(report_args(tmp_.path() / "old-ref", "5x5"))), 0);
    const auto t0 = Clock::now();
    ASSERT_EQ(wait_for(spawn(report_args(tmp_.path() / "new-ref", "1x1"))), 0);
    run_time_ = Clock::now() - t0;
    old_ = snapshot(tmp_.path() / "old-ref");
    new_ = snapshot(tmp_.path() / "new-ref");
    ASSERT_NE(old_, new_);
    ASSERT_EQ(old_.count("figures/grid-largest-ellipse.png"), 1u);
    ASSERT_EQ(new_.count("figures/grid-largest-ellipse.png"), 0u);
    out_ = tmp_.path() / "out";
    fs::create_directories(out_);
    r_ = out_ / "r";
  }

  void put_previous(bool had_previous) {
    fs::remove_all(r_);
    if (had_previous) fs::copy(tmp_.path() / "old-ref", r_, fs::copy_options::recursive);
  }

  // R is the previous report or the new one, whole; beside it, at most the staging
  // folders of killed processes (their names are collected: the final run must clear them).
  void check_after_kill(pid_t killed, bool had_previous, int* kept_previous) {
    killed_.insert(".r.report.tmp." + std::to_string(killed));
    if (fs::exists(r_)) {
      const Snapshot now = snapshot(r_);
      const bool is_old = had_previous && now == old_;
      EXPECT_TRUE(is_old || now == new_) << "R holds " << now.size() << " entries: neither the previous report (" << old_.size()
                                         << ") nor the new one (" << new_.size() << ")";
      if (is_old) ++*kept_previous;
    } else {
      EXPECT_FALSE(had_previous) << "the previous report vanished";
      ++*kept_previous;
    }
    for (const std::string& name : names_in(out_))
      if (name != "r") EXPECT_EQ(killed_.count(name), 1u) << "left behind: " << name;
  }

  void expect_a_whole_run_leaves_only_the_new_report() {
    ASSERT_EQ(wait_for(spawn(report_args(r_, "1x1"))), 0);
    EXPECT_EQ(snapshot(r_), new_);
    EXPECT_EQ(names_in(out_), std::set<std::string>{"r"});
  }

  test::TempDir tmp_;
  fs::path out_, r_;
  Clock::duration run_time_{};
  Snapshot old_, new_;
  std::set<std::string> killed_;
};

TEST_F(SigKillReport, TheFolderIsThePreviousReportOrTheNewOneWhole) {
  for (const bool had_previous : {true, false}) {
    SCOPED_TRACE(had_previous ? "over a 5x5 study's report" : "with no previous report");
    int kept = 0;
    for (double fraction : {0.2, 0.5, 0.7, 0.85, 0.95}) {
      SCOPED_TRACE("killed at " + std::to_string(fraction) + " of the run time");
      put_previous(had_previous);
      const pid_t pid = spawn(report_args(r_, "1x1"));
      std::this_thread::sleep_for(std::chrono::duration_cast<Clock::duration>(run_time_ * fraction));
      ::kill(pid, SIGKILL);
      wait_for(pid);
      check_after_kill(pid, had_previous, &kept);
    }
    // And killed while it has a figure open: the report is being built.
    int caught = 0;
    for (int attempt = 0; attempt < 8 && caught == 0; ++attempt) {
      put_previous(had_previous);
      const pid_t pid = spawn(report_args(r_, "1x1"));
      bool seen = false;
      while (!(seen = writing_into(pid, out_)))
        if (exited(pid)) break;
      if (!seen) continue;
      ::kill(pid, SIGKILL);
      wait_for(pid);
      int kept_here = 0;
      check_after_kill(pid, had_previous, &kept_here);
      caught += kept_here;
    }
    EXPECT_GT(caught, 0) << "no kill landed inside the report's writing in 8 attempts";
  }
  expect_a_whole_run_leaves_only_the_new_report();
}

TEST_F(SigKillReport, AUsersFileSurvivesKillsAndEveryReportFileIsInTheManifest) {
  put_previous(true);
  std::ofstream(r_ / "notes.txt", std::ios::binary) << "mine";
  for (double fraction : {0.5, 0.8, 0.9, 0.95}) {
    SCOPED_TRACE("killed at " + std::to_string(fraction) + " of the run time");
    const pid_t pid = spawn(report_args(r_, "1x1"));
    std::this_thread::sleep_for(std::chrono::duration_cast<Clock::duration>(run_time_ * fraction));
    ::kill(pid, SIGKILL);
    wait_for(pid);
    EXPECT_EQ(test::read_text(r_ / "notes.txt"), "mine");
    // Whatever is there besides the user's file is named by the manifest (so the next report
    // can replace it) or is the killed writer's staging folder.
    const std::set<std::string> listed = reports::report_files(r_);
    for (const auto& e : fs::recursive_directory_iterator(r_)) {
      const std::string rel = e.path().lexically_relative(r_).generic_string();
      if (e.is_directory() || rel == "notes.txt" || rel == std::string(reports::kReportManifest)) continue;
      if (rel.rfind(".zbar-report.tmp." + std::to_string(pid) + "/", 0) == 0) continue;
      EXPECT_EQ(listed.count(rel), 1u) << rel << " is in no manifest";
    }
  }
  ASSERT_EQ(wait_for(spawn(report_args(r_, "1x1"))), 0);
  Snapshot expected = new_;
  expected["notes.txt"] = "mine";
  EXPECT_EQ(snapshot(r_), expected);
}

}  // namespace
}  // namespace zbar
