// write_report_folder: a report folder holds one whole report, the previous or the new one,
// keeps every file the reports did not write, and clears what dead writers left.
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/run_command.hpp"
#include "zbar/reports/report_folder.hpp"

namespace zbar {
namespace {

namespace fs = std::filesystem;

void put(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

// Every file and folder under `root`, relative ('/'-separated; folders end with '/').
std::set<std::string> tree(const fs::path& root) {
  std::set<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root))
    out.insert(e.path().lexically_relative(root).generic_string() + (e.is_directory() ? "/" : ""));
  return out;
}

// A report with a page naming `figures`, each file holding `tag`.
void report(const fs::path& dir, const std::string& tag, const std::vector<std::string>& figures) {
  reports::write_report_folder(dir, [&](const fs::path& staging) {
    std::string page = tag;
    for (const std::string& f : figures) {
      put(staging / "figures" / f, tag + " " + f);
      page += " " + f;
    }
    put(staging / "index.html", page);
  });
}

// A pid no process has: a child's that has been waited for.
pid_t dead_pid() {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return pid;
}

const std::string kManifest(reports::kReportManifest);

TEST(ReportFolder, ASmallerReportLeavesOnlyItsOwnFigures) {
  test::TempDir tmp;
  const fs::path r = tmp.path() / "r";
  report(r, "big", {"grid-a.png", "grid-b.png", "grid-c.svg"});
  EXPECT_EQ(tree(r), (std::set<std::string>{"figures/", "figures/grid-a.png", "figures/grid-b.png", "figures/grid-c.svg",
                                            "index.html", kManifest}));
  report(r, "small", {"grid-a.png"});
  EXPECT_EQ(tree(r), (std::set<std::string>{"figures/", "figures/grid-a.png", "index.html", kManifest}));
  EXPECT_EQ(test::read_text(r / "index.html"), "small grid-a.png");
  EXPECT_EQ(test::read_text(r / "figures/grid-a.png"), "small grid-a.png");
  EXPECT_EQ(reports::report_files(r), (std::set<std::string>{"figures/grid-a.png", "index.html"}));
  // Nothing is left beside the folder either.
  EXPECT_EQ(tree(tmp.path()), (std::set<std::string>{"r/", "r/figures/", "r/figures/grid-a.png", "r/index.html", "r/" + kManifest}));
}

TEST(ReportFolder, AUsersFilesAreKeptAndOnlyTheReportsOwnAreReplaced) {
  test::TempDir tmp;
  const fs::path r = tmp.path() / "r";
  put(r / "notes.txt", "mine");
  put(r / "figures" / "my-sketch.png", "mine too");
  fs::create_directories(r / "empty-folder-of-mine");
  report(r, "big", {"grid-a.png", "grid-b.png"});
  report(r, "small", {"grid-a.png"});
  EXPECT_EQ(tree(r), (std::set<std::string>{"empty-folder-of-mine/", "figures/", "figures/grid-a.png", "figures/my-sketch.png",
                                            "index.html", "notes.txt", kManifest}));
  EXPECT_EQ(test::read_text(r / "notes.txt"), "mine");
  EXPECT_EQ(test::read_text(r / "figures/my-sketch.png"), "mine too");
  EXPECT_EQ(test::read_text(r / "index.html"), "small grid-a.png");
  // A report without figures takes its figures/ folder away only when nothing else is in it.
  report(r, "none", {});
  EXPECT_TRUE(fs::exists(r / "figures/my-sketch.png"));
  EXPECT_FALSE(fs::exists(r / "figures/grid-a.png"));
}

// The folder held only a report when the drawing began, and the user put a file in it while
// the report was drawn: the swap must not take that file away with the previous report.
TEST(ReportFolder, AFileAddedWhileTheReportIsDrawnIsKept) {
  test::TempDir tmp;
  const fs::path r = tmp.path() / "r";
  report(r, "big", {"grid-a.png", "grid-b.png"});
  reports::write_report_folder(r, [&](const fs::path& staging) {
    put(r / "notes.txt", "mine");
    put(staging / "figures" / "grid-a.png", "small grid-a.png");
    put(staging / "index.html", "small grid-a.png");
  });
  EXPECT_EQ(tree(r), (std::set<std::string>{"figures/", "figures/grid-a.png", "index.html", "notes.txt", kManifest}));
  EXPECT_EQ(test::read_text(r / "notes.txt"), "mine");
  EXPECT_EQ(test::read_text(r / "index.html"), "small grid-a.png");
  EXPECT_EQ(tree(tmp.path()).count("r/"), 1u);
  EXPECT_EQ(tree(tmp.path()).size(), tree(r).size() + 1);  // nothing beside the folder
}

TEST(ReportFolder, TheWorkingDirectoryIsWrittenInPlaceAndKeepsItsFiles) {
  test::TempDir tmp;
  const fs::path here = tmp.path() / "here";
  fs::create_directories(here);
  const fs::path before = fs::current_path();
  fs::current_path(here);
  report(".", "big", {"a.png", "b.png"});
  report(".", "small", {"b.png"});
  fs::current_path(before);
  EXPECT_EQ(tree(here), (std::set<std::string>{"figures/", "figures/b.png", "index.html", kManifest}));
  EXPECT_EQ(tree(tmp.path()).count("here/"), 1u);
  EXPECT_EQ(tree(tmp.path()).size(), 5u) << "something was left beside the working directory";
}

TEST(ReportFolder, AFailedBuildLeavesThePreviousReportAndNoStaging) {
  test::TempDir tmp;
  const fs::path r = tmp.path() / "r";
  report(r, "old", {"a.png"});
  const std::set<std::string> old = tree(tmp.path());
  EXPECT_THROW(reports::write_report_folder(r,
                                            [](const fs::path& staging) {
                                              put(staging / "figures/x.png", "half");
                                              throw std::runtime_error("PLplot failed");
                                            }),
               std::runtime_error);
  EXPECT_EQ(tree(tmp.path()), old);
  EXPECT_EQ(test::read_text(r / "index.html"), "old a.png");
  put(r / "notes.txt", "mine");  // in place from now on
  EXPECT_THROW(reports::write_report_folder(r, [](const fs::path&) { throw std::runtime_error("no"); }), std::runtime_error);
  EXPECT_EQ(tree(r), (std::set<std::string>{"figures/", "figures/a.png", "index.html", "notes.txt", kManifest}));
}

TEST(ReportFolder, WhatDeadWritersLeftIsClearedByTheNextReport) {
  test::TempDir tmp;
  const fs::path r = tmp.path() / "r";
  report(r, "old", {"a.png"});
  const std::string dead = std::to_string(dead_pid());
  // A writer killed while building beside the folder, one killed while building inside it,
  // and a figure's named temporary (PLplot writes its own files).
  put(tmp.path() / (".r.report.tmp." + dead) / "figures/a.png", "half");
  put(r / (".zbar-report.tmp." + dead) / "index.html", "half");
  put(r / "figures" / (".a.svg.tmp." + dead), "half");
  // A live writer's staging is not touched (this process's parent is alive).
  const std::string live = std::to_string(::getppid());
  put(tmp.path() / (".r.report.tmp." + live) / "index.html", "busy");
  report(r, "new", {"b.png"});
  EXPECT_EQ(tree(r), (std::set<std::string>{"figures/", "figures/b.png", "index.html", kManifest}));
  std::set<std::string> beside;
  for (const auto& e : fs::directory_iterator(tmp.path())) beside.insert(e.path().filename().string());
  EXPECT_EQ(beside, (std::set<std::string>{"r", ".r.report.tmp." + live}));
}

TEST(ReportFolder, AManifestNamingFilesOutsideTheFolderIsIgnored) {
  test::TempDir tmp;
  const fs::path r = tmp.path() / "r";
  put(tmp.path() / "precious.txt", "mine");
  put(r / "index.html", "somebody's page");
  put(r / kManifest, "# zbar report: the files it wrote; the next report into this folder replaces them\n../precious.txt\nindex.html\n");
  EXPECT_TRUE(reports::report_files(r).empty());
  report(r, "new", {"a.png"});
  EXPECT_EQ(test::read_text(tmp.path() / "precious.txt"), "mine");
  EXPECT_EQ(test::read_text(r / "index.html"), "new a.png");
}

TEST(ReportFolder, ASymbolicLinkToTheFolderStaysALink) {
  test::TempDir tmp;
  const fs::path real = tmp.path() / "real";
  const fs::path link = tmp.path() / "link";
  report(real, "old", {"a.png", "b.png"});
  fs::create_directory_symlink("real", link);
  report(link, "new", {"a.png"});
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(tree(real), (std::set<std::string>{"figures/", "figures/a.png", "index.html", kManifest}));
  EXPECT_EQ(test::read_text(link / "index.html"), "new a.png");
}

// The scenario of the next test, as whichever user runs it: "" when the folder, in a parent
// that cannot be written, got the new report in place, else what went wrong.
std::string report_in_a_locked_parent(const fs::path& root) {
  const fs::path parent = root / "locked";
  const fs::path r = parent / "r";
  report(r, "old", {"a.png", "b.png"});
  fs::permissions(parent, fs::perms::owner_read | fs::perms::owner_exec);
  if (::access(parent.c_str(), W_OK) == 0) return "the parent is still writable: permission bits do not bind this user";
  try {
    report(r, "new", {"a.png"});
  } catch (const std::exception& e) {
    fs::permissions(parent, fs::perms::owner_all);
    return std::string("refused: ") + e.what();
  }
  fs::permissions(parent, fs::perms::owner_all);
  if (tree(r) != std::set<std::string>{"figures/", "figures/a.png", "index.html", kManifest}) return "other files than the new report's";
  if (test::read_text(r / "index.html") != "new a.png") return "not the new page";
  return "";
}

// Permission bits do not bind root, as the suite runs in CI: there the scenario runs in a child
// that has become `nobody` (uid and gid 65534), so that the parent really cannot be written.
TEST(ReportFolder, AWritableFolderInAParentThatIsNotIsWrittenInPlace) {
  test::TempDir tmp;
  if (::geteuid() != 0) {
    EXPECT_EQ(report_in_a_locked_parent(tmp.path()), "");
    return;
  }
  const fs::path root = tmp.path() / "nobody";
  fs::create_directories(root);
  fs::permissions(tmp.path(), fs::perms::all);  // nobody must reach `root` through it
  ASSERT_EQ(::chown(root.c_str(), 65534, 65534), 0);
  int pipe_fds[2];
  ASSERT_EQ(::pipe(pipe_fds), 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(pipe_fds[0]);
    std::string why = ::setgid(65534) == 0 && ::setuid(65534) == 0 ? "" : "cannot become nobody";
    if (why.empty()) {
      try {
        why = report_in_a_locked_parent(root);
      } catch (const std::exception& e) {
        why = e.what();
      }
    }
    if (!why.empty() && ::write(pipe_fds[1], why.data(), why.size()) < 0) ::_exit(2);
    ::_exit(why.empty() ? 0 : 1);
  }
  ::close(pipe_fds[1]);
  std::string why;
  char buffer[256];
  for (ssize_t n; (n = ::read(pipe_fds[0], buffer, sizeof buffer)) > 0;) why.append(buffer, static_cast<std::size_t>(n));
  ::close(pipe_fds[0]);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << why;
  EXPECT_EQ(why, "");
}

TEST(ReportFolder, AFileReachedThroughALinkedFolderIsNotRemoved) {
  test::TempDir tmp;
  const fs::path r = tmp.path() / "r";
  report(r, "old", {"a.png", "b.png"});
  // The user moved the figures elsewhere and left a link in their place.
  fs::rename(r / "figures", tmp.path() / "elsewhere");
  fs::create_directory_symlink("../elsewhere", r / "figures");
  report(r, "new", {"a.png"});
  EXPECT_TRUE(fs::is_symlink(r / "figures"));
  EXPECT_EQ(test::read_text(tmp.path() / "elsewhere/b.png"), "old b.png");
  EXPECT_EQ(test::read_text(r / "figures/a.png"), "new a.png");
}

}  // namespace
}  // namespace zbar
