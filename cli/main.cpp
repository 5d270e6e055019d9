// zbar-full: every zbar command (the `zbar` executable runs `zbar study` and `zbar pose` itself and
// hands everything else to this one: see lean_main.cpp).
#include "app.hpp"
#include "command.hpp"

int main(int argc, char** argv) {
  using namespace zbar::cli;
  CLI::App app{"zbar: tolerance analysis, statics, calibration and payload estimation of wheel-loader Z-bar linkages"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "zbar 0.1.0");
  Runner run;
  add_pose_command(app, run);
  add_report_command(app, run);
  add_study_command(app, run);
  add_simulate_measurements_command(app, run);
  add_calibrate_command(app, run);
  add_simulate_run_command(app, run);
  add_estimate_commands(app, run);
  add_firmware_commands(app, run);
  add_compare_command(app, run);
  refuse_negative_unsigned(app);
  // What a first-time user looks for in `zbar --help`: where the options are, the order the
  // commands go in, and what the exit codes mean. Set after the commands are added, which would inherit it.
  app.footer(
      "zbar COMMAND --help lists a command's options with their units and defaults. A command that needs a machine\n"
      "takes a machine file (TOML) first, or uses the embedded zbar-15t without one.\n"
      "In order: study -> report, compare (tolerances); calibrate --plan -> calibrate (one machine's as-built\n"
      "geometry; simulate-measurements makes test data); simulate-run -> tare -> train -> estimate ->\n"
      "export-estimator -> firmware-run (the payload estimator, on logs of the virtual loader).\n"
      "Exit codes: 0 done, 2 bad input (the message names the file and line, or the option), 3 a pose that does\n"
      "not assemble, 4 zbar calibrate's misfit, 1 an internal failure.");
  if (const int code = parse_command_line(app, argc, argv); code >= 0) return code;
  return execute(run);
}
