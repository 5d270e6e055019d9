add_executable(test_estimator
  test_model.cpp
  test_pipeline.cpp
  test_log.cpp
  test_train.cpp
  test_tare.cpp)
target_link_libraries(test_estimator PRIVATE zbar::estimator GTest::gtest_main zbar::warnings)
target_compile_definitions(test_estimator PRIVATE ZBAR_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
gtest_discover_tests(test_estimator DISCOVERY_TIMEOUT 60)

# The commands through the built binary.
add_executable(test_estimate_cli test_estimate_cli.cpp)
target_link_libraries(test_estimate_cli PRIVATE zbar::estimator GTest::gtest_main zbar::warnings)
zbar_test_runs_binary(test_estimate_cli)
gtest_discover_tests(test_estimate_cli DISCOVERY_TIMEOUT 60)

# The static and dynamic inverses on a plant written apart from simulation/ (examples/estimator/
# foreign_plant.py, numpy): `static` on the parked rows of its --ideal runs within 0.1 % of full scale,
# `dynamic` on its moving boom within 0.2 % (the script says why those bounds). numpy is an install
# dependency (scripts/install-deps: python3-numpy), which the first Python found need not have (a pyenv one
# ahead of the system's on PATH): the first of those candidates that imports numpy runs the test.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(ZBAR_NUMPY_PYTHON "")
find_program(ZBAR_SYSTEM_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
foreach(candidate ${Python3_EXECUTABLE} ${ZBAR_SYSTEM_PYTHON3})
  if(NOT ZBAR_NUMPY_PYTHON AND candidate)
    execute_process(COMMAND ${candidate} -c "import numpy" RESULT_VARIABLE numpy_missing OUTPUT_QUIET ERROR_QUIET)
    if(numpy_missing EQUAL 0)
      set(ZBAR_NUMPY_PYTHON ${candidate})
    endif()
  endif()
endforeach()
if(NOT ZBAR_NUMPY_PYTHON)
  message(WARNING "no Python 3 with numpy (scripts/install-deps installs python3-numpy): "
                  "ForeignPlant.InversesOnItsIdealRuns will fail")
  set(ZBAR_NUMPY_PYTHON ${Python3_EXECUTABLE})
endif()
add_test(NAME ForeignPlant.InversesOnItsIdealRuns
  COMMAND ${ZBAR_NUMPY_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_foreign_plant.py
    --zbar $<TARGET_FILE:zbar> --work ${CMAKE_CURRENT_BINARY_DIR}/foreign)
set_tests_properties(ForeignPlant.InversesOnItsIdealRuns PROPERTIES TIMEOUT 120)
add_test(NAME EstimatorScripts.ProtocolRunsPerMachine
  COMMAND ${ZBAR_NUMPY_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_script_machines.py)
set_tests_properties(EstimatorScripts.ProtocolRunsPerMachine PROPERTIES TIMEOUT 30)
