// zbar: Monte Carlo tolerance analysis of wheel-loader Z-bar linkages.
#include <iostream>

#include "command.hpp"
#include "zbar/kinematics/machine_file.hpp"
#include "zbar/kinematics/validation.hpp"

int main(int argc, char** argv) {
  using namespace zbar::cli;
  CLI::App app{"zbar: tolerance analysis, statics and calibration of wheel-loader Z-bar linkages"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "zbar 0.1.0");
  Runner run;
  add_pose_command(app, run);
  add_report_command(app, run);
  add_study_command(app, run);
  add_simulate_measurements_command(app, run);
  add_calibrate_command(app, run);
  add_compare_command(app, run);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "zbar: error: " << e.what() << "\n(run 'zbar --help' or 'zbar COMMAND --help')\n";
    return kExitBadInput;
  }
  try {
    return run ? run() : kExitOk;
  } catch (const zbar::MachineFileError& e) {
    std::cerr << "zbar: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const zbar::MachineInvalid& e) {
    std::cerr << "zbar: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const UsageError& e) {
    std::cerr << "zbar: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const AssemblyError& e) {
    std::cerr << "zbar: error: " << e.what() << "\n";
    return kExitDoesNotAssemble;
  } catch (const std::exception& e) {
    std::cerr << "zbar: internal error: " << e.what() << "\n";
    return kExitFailure;
  }
}
