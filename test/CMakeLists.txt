include(GoogleTest)
# A test that runs the built binary: ZBAR_EXE for test/support/run_command.hpp's run_zbar(),
# the test/ include directory, and the binary built first.
function(zbar_test_runs_binary target)
  target_compile_definitions(${target} PRIVATE ZBAR_EXE="$<TARGET_FILE:zbar>")
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/test)
  add_dependencies(${target} zbar)
endfunction()
add_subdirectory(kinematics)
add_subdirectory(cli)
add_subdirectory(tolerance)
add_subdirectory(reports)
add_subdirectory(calibration)
