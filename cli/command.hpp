#pragma once
// The pieces every `zbar` subcommand shares: exit codes and the errors that map to them.

#include <charconv>
#include <functional>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

namespace zbar::cli {

enum ExitCode : int {
  kExitOk = 0,
  kExitFailure = 1,         // an internal failure (a bug, an unwritable disk)
  kExitBadInput = 2,        // bad option, bad machine or measurement file
  kExitDoesNotAssemble = 3, // the requested pose does not assemble
  kExitMisfit = 4,          // zbar calibrate: the fit converged but does not fit the data
};

// Bad options or values: exit 2. The message names the option and the value.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// A requested pose does not assemble: exit 3.
struct AssemblyError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A number in messages in its natural precision: "-1", "0.25", not "-1.000000".
inline std::string number_text(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// Each subcommand registers itself on the app and sets `run` to the work it does once
// parsing succeeded; main() maps exceptions to exit codes in one place.
using Runner = std::function<int()>;
void add_pose_command(CLI::App& app, Runner& run);
void add_report_command(CLI::App& app, Runner& run);
void add_study_command(CLI::App& app, Runner& run);
void add_simulate_measurements_command(CLI::App& app, Runner& run);
void add_calibrate_command(CLI::App& app, Runner& run);
void add_simulate_run_command(CLI::App& app, Runner& run);
void add_estimate_commands(CLI::App& app, Runner& run);  // estimate, train, ambiguity
void add_firmware_commands(CLI::App& app, Runner& run);  // export-estimator, firmware-run
void add_compare_command(CLI::App& app, Runner& run);

// zbar (lean_main.cpp) only: replaces this process by zbar-full beside it with the same arguments
// (for what zbar does not link, e.g. `zbar study --report`); returns only if that fails (exit 1).
int run_full_binary();

// After a parse error naming an unknown option of `sub`: " (did you mean --boom-cyl?)" for the
// option of `sub` nearest to it, or empty.
std::string suggest_option(const CLI::App& sub, const std::string& unknown);

}  // namespace zbar::cli
