add_executable(test_firmware_core test_firmware_core.cpp)
target_link_libraries(test_firmware_core PRIVATE zbar::firmware_host zbar::kinematics nlohmann_json::nlohmann_json
  GTest::gtest_main)
gtest_discover_tests(test_firmware_core DISCOVERY_TIMEOUT 60)

add_executable(test_firmware_dynamic test_firmware_dynamic.cpp)
target_link_libraries(test_firmware_dynamic PRIVATE zbar::firmware_host zbar::kinematics zbar::simulation
  nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(test_firmware_dynamic PRIVATE ZBAR_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
gtest_discover_tests(test_firmware_dynamic DISCOVERY_TIMEOUT 60)

# The chain on every example machine; with avr-gcc also the AVR's bit identity per machine.
add_executable(test_firmware_machines test_firmware_machines.cpp)
target_link_libraries(test_firmware_machines PRIVATE zbar::firmware_host zbar::kinematics zbar::simulation
  zbar::estimator nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(test_firmware_machines PRIVATE ZBAR_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
if(ZBAR_HAVE_AVR)
  target_compile_definitions(test_firmware_machines PRIVATE ZBAR_FIRMWARE_ELF="${ZBAR_FIRMWARE_ELF}")
endif()
gtest_discover_tests(test_firmware_machines DISCOVERY_TIMEOUT 60)

if(ZBAR_HAVE_AVR)
  add_executable(test_firmware_avr test_firmware_avr.cpp)
  target_link_libraries(test_firmware_avr PRIVATE zbar::firmware_host zbar::kinematics nlohmann_json::nlohmann_json
    GTest::gtest_main)
  target_compile_definitions(test_firmware_avr PRIVATE ZBAR_FIRMWARE_ELF="${ZBAR_FIRMWARE_ELF}")
  gtest_discover_tests(test_firmware_avr DISCOVERY_TIMEOUT 60)

  add_executable(test_firmware_avr_dynamic test_firmware_avr_dynamic.cpp)
  target_link_libraries(test_firmware_avr_dynamic PRIVATE zbar::firmware_host zbar::kinematics
    nlohmann_json::nlohmann_json GTest::gtest_main)
  target_compile_definitions(test_firmware_avr_dynamic PRIVATE ZBAR_FIRMWARE_ELF="${ZBAR_FIRMWARE_ELF}")
  gtest_discover_tests(test_firmware_avr_dynamic DISCOVERY_TIMEOUT 60)

  add_executable(test_firmware_cli test_firmware_cli.cpp)
  target_link_libraries(test_firmware_cli PRIVATE zbar::firmware_host zbar::kinematics nlohmann_json::nlohmann_json
    GTest::gtest_main)
  target_compile_definitions(test_firmware_cli PRIVATE ZBAR_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
  zbar_test_runs_binary(test_firmware_cli)
  gtest_discover_tests(test_firmware_cli DISCOVERY_TIMEOUT 60)

  add_executable(test_firmware_cli_dynamic test_firmware_cli_dynamic.cpp)
  target_link_libraries(test_firmware_cli_dynamic PRIVATE zbar::firmware_host zbar::kinematics
    nlohmann_json::nlohmann_json GTest::gtest_main)
  target_compile_definitions(test_firmware_cli_dynamic PRIVATE ZBAR_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
  zbar_test_runs_binary(test_firmware_cli_dynamic)
  gtest_discover_tests(test_firmware_cli_dynamic DISCOVERY_TIMEOUT 60)
endif()
