# libFuzzer harnesses, one per reader of outside data. Built only with -DZBAR_FUZZ=ON by
# clang (test/fuzz/run configures build-fuzz so), never by the main GCC build.
#
# To fuzz a new reader, add one line NAME=LIBRARIES (comma-separated) below, a fuzz_NAME.cpp defining
# LLVMFuzzerTestOneInput, and seed inputs under corpus/NAME/. The readers of the virtual
# loader and the estimator (scenario TOML, sensor logs, estimator models, parameter sets)
# go here once their branches have landed.
# The measurement reader alone: the rest of zbar::calibration (the Ceres fit) takes many
# minutes to build under the sanitizers and reads nothing from outside.
add_library(zbar_fuzz_measurements STATIC ${PROJECT_SOURCE_DIR}/calibration/src/measurements.cpp)
target_include_directories(zbar_fuzz_measurements PUBLIC ${PROJECT_SOURCE_DIR}/calibration/include)
target_include_directories(zbar_fuzz_measurements SYSTEM PRIVATE ${LIBCSV_INCLUDE_DIR})
target_link_libraries(zbar_fuzz_measurements PUBLIC zbar::kinematics PRIVATE ${LIBCSV_LIBRARY})

set(ZBAR_FUZZ_READERS
  "machine_toml=zbar::kinematics"
  "measurements_csv=zbar_fuzz_measurements"
  "study_json=zbar::reports"
  "calibration_json=zbar::reports"
  "estimate_summary_json=zbar::reports"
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
