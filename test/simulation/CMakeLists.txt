add_executable(test_simulation test_simulation.cpp)
target_link_libraries(test_simulation PRIVATE zbar::simulation GTest::gtest_main zbar::warnings)
target_compile_definitions(test_simulation PRIVATE ZBAR_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
gtest_discover_tests(test_simulation DISCOVERY_TIMEOUT 60)

# The command's output and error paths, through the built binary.
add_executable(test_simulate_cli test_simulate_cli.cpp)
target_link_libraries(test_simulate_cli PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json zbar::warnings)
target_compile_definitions(test_simulate_cli PRIVATE ZBAR_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
zbar_test_runs_binary(test_simulate_cli)
gtest_discover_tests(test_simulate_cli DISCOVERY_TIMEOUT 60)

# Fore-aft stability: rating rule, rated-payload raise, tipping load against lift-off.
add_executable(test_sim_stability test_stability.cpp)
target_link_libraries(test_sim_stability PRIVATE zbar::simulation GTest::gtest_main zbar::warnings)
gtest_discover_tests(test_sim_stability DISCOVERY_TIMEOUT 60)
