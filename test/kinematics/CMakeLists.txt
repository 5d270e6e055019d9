add_executable(test_kinematics
  test_pose.cpp
  test_statics.cpp
  test_derivatives.cpp
  test_machine_file.cpp)
target_link_libraries(test_kinematics PRIVATE zbar::kinematics GTest::gtest_main)
target_compile_definitions(test_kinematics PRIVATE ZBAR_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
gtest_discover_tests(test_kinematics DISCOVERY_TIMEOUT 60)
