# The issue-13 regressions: outputs checked before any work, the atomic writer under SIGKILL,
# absurd machine geometry refused when read, the thread cap.
add_executable(test_robustness
  test_output_paths.cpp
  test_atomic_write.cpp
  test_machine_bounds.cpp
  test_sigkill.cpp
  test_report_folder.cpp
  test_sigkill_report.cpp
  test_fuzz_regressions.cpp)
target_link_libraries(test_robustness PRIVATE zbar::reports zbar::kinematics zbar::tolerance zbar::estimator_core
  zbar::simulation
  GTest::gtest_main)
target_include_directories(test_robustness PRIVATE ${PROJECT_SOURCE_DIR}/test)
target_compile_definitions(test_robustness PRIVATE
  ZBAR_EXE="$<TARGET_FILE:zbar>" ZBAR_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples" ZBAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_robustness zbar)
gtest_discover_tests(test_robustness DISCOVERY_TIMEOUT 60)
