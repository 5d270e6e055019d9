add_executable(test_calibration
  test_measurements.cpp
  test_calibrate.cpp
  test_plan.cpp)
target_link_libraries(test_calibration PRIVATE zbar::calibration GTest::gtest_main zbar::warnings)
gtest_discover_tests(test_calibration DISCOVERY_TIMEOUT 60)

# The commands' error paths, through the built binary.
add_executable(test_calibrate_cli test_calibrate_cli.cpp)
target_link_libraries(test_calibrate_cli PRIVATE GTest::gtest_main zbar::warnings)
zbar_test_runs_binary(test_calibrate_cli)
gtest_discover_tests(test_calibrate_cli DISCOVERY_TIMEOUT 60)
