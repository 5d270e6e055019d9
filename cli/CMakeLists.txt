add_executable(zbar
  main.cpp
  pose_options.cpp
  pose_command.cpp
  json_document.cpp
  report_command.cpp
  study_command.cpp
  calibrate_command.cpp
  estimate_command.cpp
  simulate_command.cpp
  firmware_command.cpp
  compare_command.cpp)
target_link_libraries(zbar PRIVATE zbar::kinematics zbar::tolerance zbar::calibration zbar::reports zbar::simulation zbar::estimator zbar::firmware_host CLI11::CLI11 zbar::warnings)
