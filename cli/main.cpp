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
  if (const int code = parse_command_line(app, argc, argv); code >= 0) return code;
  return execute(run);
}
