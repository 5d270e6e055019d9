add_executable(test_cli_pose test_cli_pose.cpp)
target_link_libraries(test_cli_pose PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main)
target_include_directories(test_cli_pose PRIVATE ${PROJECT_SOURCE_DIR}/test)
target_compile_definitions(test_cli_pose PRIVATE
  ZBAR_EXE="$<TARGET_FILE:zbar>" ZBAR_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
add_dependencies(test_cli_pose zbar)
gtest_discover_tests(test_cli_pose DISCOVERY_TIMEOUT 60)
