# Two executables (see lean_main.cpp): zbar runs `zbar study` without --report and `zbar pose`
# itself, linked with --as-needed so that it loads only the shared libraries those need;
# zbar-full holds every command and is what zbar hands every other command line to.
add_library(zbar_cli_common OBJECT app.cpp pose_options.cpp pose_command.cpp)
target_link_libraries(zbar_cli_common PRIVATE zbar::kinematics zbar::reports CLI11::CLI11 nlohmann_json::nlohmann_json zbar::warnings)

add_executable(zbar_full
  main.cpp
  json_document.cpp
  report_command.cpp
  study_command.cpp
  calibrate_command.cpp
  estimate_command.cpp
  simulate_command.cpp
  firmware_command.cpp
  compare_command.cpp)
set_target_properties(zbar_full PROPERTIES OUTPUT_NAME zbar-full)
target_link_libraries(zbar_full PRIVATE zbar_cli_common zbar::kinematics zbar::tolerance zbar::calibration zbar::reports zbar::simulation zbar::estimator zbar::firmware_host CLI11::CLI11 zbar::warnings)

add_executable(zbar lean_main.cpp study_command.cpp)
target_compile_definitions(zbar PRIVATE ZBAR_CLI_LEAN=1)
target_link_libraries(zbar PRIVATE zbar_cli_common zbar::kinematics zbar::tolerance zbar::reports CLI11::CLI11 zbar::warnings)
# The static libraries bring their private link dependencies (Ceres's solvers, PLplot, CGAL's
# GMP) onto the link line; only those whose symbols zbar uses become DT_NEEDED.
target_link_options(zbar PRIVATE -Wl,--as-needed)
# zbar hands most command lines to zbar-full: building zbar builds both.
add_dependencies(zbar zbar_full)
