foreach(name test_cli_pose test_cli_study_report)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/test)
  target_compile_definitions(${name} PRIVATE
    ZBAR_EXE="$<TARGET_FILE:zbar>" ZBAR_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
  add_dependencies(${name} zbar)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endforeach()
