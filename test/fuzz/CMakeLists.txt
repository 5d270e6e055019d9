# libFuzzer harnesses, one per reader of outside data. Built only with -DZBAR_FUZZ=ON by
# clang (test/fuzz/run configures build-fuzz so), never by the main GCC build.
#
# To fuzz a new reader, add one line NAME=LIBRARIES (comma-separated) below, a fuzz_NAME.cpp defining
# LLVMFuzzerTestOneInput, and seed inputs under corpus/NAME/.
# The measurement reader alone: the rest of zbar::calibration (the Ceres fit) takes many
# minutes to build under the sanitizers and reads nothing from outside.
add_library(zbar_fuzz_measurements STATIC ${PROJECT_SOURCE_DIR}/calibration/src/measurements.cpp)
target_include_directories(zbar_fuzz_measurements PUBLIC ${PROJECT_SOURCE_DIR}/calibration/include)
target_include_directories(zbar_fuzz_measurements SYSTEM PRIVATE ${LIBCSV_INCLUDE_DIR})
target_link_libraries(zbar_fuzz_measurements PUBLIC zbar::kinematics PRIVATE ${LIBCSV_LIBRARY})

# The scenario reader alone: the rest of zbar::simulation (the plant, Odeint, Ceres) reads
# nothing from outside.
add_library(zbar_fuzz_scenario STATIC ${PROJECT_SOURCE_DIR}/simulation/src/scenario.cpp)
target_include_directories(zbar_fuzz_scenario PUBLIC ${PROJECT_SOURCE_DIR}/simulation/include)
target_link_libraries(zbar_fuzz_scenario PUBLIC zbar::kinematics PRIVATE tomlplusplus::tomlplusplus)

# The estimator's readers (logs, tables, models) and the pipeline that runs a parsed model,
# without training (Ceres) or the ambiguity search (CGAL); reports/src/io.cpp is the model
# writer's number formatting, without the figures of zbar::reports.
add_library(zbar_fuzz_estimator STATIC
  ${PROJECT_SOURCE_DIR}/estimator/src/log.cpp
  ${PROJECT_SOURCE_DIR}/estimator/src/model.cpp
  ${PROJECT_SOURCE_DIR}/estimator/src/pipeline.cpp
  ${PROJECT_SOURCE_DIR}/reports/src/io.cpp)
target_include_directories(zbar_fuzz_estimator
  PUBLIC ${PROJECT_SOURCE_DIR}/estimator/include ${PROJECT_SOURCE_DIR}/reports/include)
target_include_directories(zbar_fuzz_estimator SYSTEM PRIVATE ${LIBCSV_INCLUDE_DIR})
target_link_libraries(zbar_fuzz_estimator
  PUBLIC zbar::kinematics nlohmann_json::nlohmann_json Eigen3::Eigen PRIVATE ${LIBCSV_LIBRARY})

set(ZBAR_FUZZ_READERS
  "machine_toml=zbar::kinematics"
  "measurements_csv=zbar_fuzz_measurements"
  "study_json=zbar::reports"
  "calibration_json=zbar::reports"
  "estimate_summary_json=zbar::reports"
  "scenario_toml=zbar_fuzz_scenario"
  "sensor_log=zbar_fuzz_estimator"
  "estimator_model=zbar_fuzz_estimator"
  "parameter_set=zbar::estimator_core"
)

foreach(entry ${ZBAR_FUZZ_READERS})
  string(REPLACE "=" ";" parts "${entry}")
  list(POP_FRONT parts reader)
  string(REPLACE "," ";" libraries "${parts}")
  add_executable(fuzz_${reader} fuzz_${reader}.cpp)
  target_link_libraries(fuzz_${reader} PRIVATE ${libraries})
  target_link_options(fuzz_${reader} PRIVATE -fsanitize=fuzzer)
  set_property(GLOBAL APPEND PROPERTY ZBAR_FUZZ_TARGETS fuzz_${reader})
endforeach()
get_property(targets GLOBAL PROPERTY ZBAR_FUZZ_TARGETS)
add_custom_target(fuzzers DEPENDS ${targets})
