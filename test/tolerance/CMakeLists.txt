add_executable(test_tolerance
  test_batch.cpp
  test_perturbation.cpp
  test_study.cpp
  test_study_cli.cpp)
find_package(hwy REQUIRED)
# The SIMD Philox test reads the engine's internal batch header.
target_include_directories(test_tolerance PRIVATE ${PROJECT_SOURCE_DIR}/tolerance/src)
target_link_libraries(test_tolerance PRIVATE zbar::tolerance zbar::reports hwy::hwy GTest::gtest_main)
zbar_test_runs_binary(test_tolerance)
gtest_discover_tests(test_tolerance DISCOVERY_TIMEOUT 60)
