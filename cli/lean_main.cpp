// zbar: the executable users run. `zbar study` (without --report) and `zbar pose` run here, in a
// process that loads only what they need (toml++, TBB and the C++ runtime: 9 lines of `ldd`
// and libhwy); every other command line, and every help, version or parse-error message, is
// handed to zbar-full beside this file (execv: the same process, arguments and exit code),
// which holds every command and the libraries only they need (Ceres and its solvers, PLplot,
// CGAL, simavr, ...: 46 libraries in all, about 20 ms of CPU to load and relocate).
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <string_view>

#include "app.hpp"
#include "command.hpp"

namespace zbar::cli {

namespace {
char** saved_argv = nullptr;
}  // namespace

int run_full_binary() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::filesystem::path full = (ec ? std::filesystem::path(saved_argv[0]) : self).parent_path() / "zbar-full";
  std::fflush(stdout);
  std::fflush(stderr);
  ::execv(full.c_str(), saved_argv);
  std::cerr << "zbar: internal error: cannot run " << full.string() << ": " << std::strerror(errno) << "\n";
  return kExitFailure;
}

}  // namespace zbar::cli

int main(int argc, char** argv) {
  using namespace zbar::cli;
  saved_argv = argv;
  const std::string_view command = argc > 1 ? argv[1] : "";
  if (command != "study" && command != "pose") return run_full_binary();
  CLI::App app{"zbar: tolerance analysis, statics, calibration and payload estimation of wheel-loader Z-bar linkages"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "zbar 0.1.0");
  Runner run;
  add_pose_command(app, run);
  add_study_command(app, run);
  refuse_negative_unsigned(app);
  // Help and every parse error come from zbar-full, whose messages know every command.
  try {
    app.parse(argc, argv);
  } catch (const CLI::Error&) {
    return run_full_binary();
  }
  return execute(run);
}
