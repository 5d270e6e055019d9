add_executable(zbar
  main.cpp
  pose_options.cpp
  pose_command.cpp
  report_command.cpp
  study_command.cpp
  calibrate_command.cpp
  compare_command.cpp)
target_link_libraries(zbar PRIVATE zbar::kinematics zbar::tolerance zbar::calibration zbar::reports CLI11::CLI11 zbar::warnings)
