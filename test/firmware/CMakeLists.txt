add_executable(test_firmware_core test_firmware_core.cpp)
target_link_libraries(test_firmware_core PRIVATE zbar::firmware_host zbar::kinematics nlohmann_json::nlohmann_json
  GTest::gtest_main)
gtest_discover_tests(test_firmware_core DISCOVERY_TIMEOUT 60)

if(ZBAR_HAVE_AVR)
  add_executable(test_firmware_avr test_firmware_avr.cpp)
  target_link_libraries(test_firmware_avr PRIVATE zbar::firmware_host zbar::kinematics nlohmann_json::nlohmann_json
    GTest::gtest_main)
  target_compile_definitions(test_firmware_avr PRIVATE ZBAR_FIRMWARE_ELF="${ZBAR_FIRMWARE_ELF}")
  gtest_discover_tests(test_firmware_avr DISCOVERY_TIMEOUT 60)

  add_executable(test_firmware_cli test_firmware_cli.cpp)
  target_link_libraries(test_firmware_cli PRIVATE zbar::firmware_host zbar::kinematics nlohmann_json::nlohmann_json
    GTest::gtest_main)
  target_include_directories(test_firmware_cli PRIVATE ${PROJECT_SOURCE_DIR}/test/support)
  target_compile_definitions(test_firmware_cli PRIVATE ZBAR_BINARY="$<TARGET_FILE:zbar>")
  add_dependencies(test_firmware_cli zbar)
  gtest_discover_tests(test_firmware_cli DISCOVERY_TIMEOUT 60)
endif()
