include(GoogleTest)
add_subdirectory(kinematics)
add_subdirectory(calibration)
