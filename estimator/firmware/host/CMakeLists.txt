# Host side of the fixed-point estimator: parameter-set export, transducer conversion, the
# double-precision yardstick, and the simavr bench that runs the AVR firmware in-process.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SIMAVR REQUIRED IMPORTED_TARGET simavr)

add_library(zbar_firmware_host src/export.cpp src/run.cpp src/simulator.cpp)
add_library(zbar::firmware_host ALIAS zbar_firmware_host)
target_include_directories(zbar_firmware_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(zbar_firmware_host PUBLIC zbar::estimator_core zbar::estimator zbar::kinematics
  PRIVATE PkgConfig::SIMAVR nlohmann_json::nlohmann_json zbar::warnings)
# simavr's headers are C with GNU extensions: include them as system headers.
get_target_property(_simavr_inc PkgConfig::SIMAVR INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(zbar_firmware_host SYSTEM PRIVATE ${_simavr_inc})

# The firmware, built by avr-g++ through its own configure when the toolchain is installed.
find_program(ZBAR_AVR_GXX avr-g++)
if(ZBAR_AVR_GXX)
  include(ExternalProject)
  set(ZBAR_FIRMWARE_BINARY_DIR ${PROJECT_BINARY_DIR}/estimator/firmware-avr)
  set(ZBAR_FIRMWARE_ELF ${ZBAR_FIRMWARE_BINARY_DIR}/zbar-estimator-fw.elf CACHE INTERNAL "")
  ExternalProject_Add(zbar_firmware_avr
    SOURCE_DIR ${PROJECT_SOURCE_DIR}/estimator/firmware
    BINARY_DIR ${ZBAR_FIRMWARE_BINARY_DIR}
    CMAKE_ARGS -DCMAKE_TOOLCHAIN_FILE=${PROJECT_SOURCE_DIR}/cmake/avr-gcc.cmake -DCMAKE_BUILD_TYPE=MinSizeRel
    INSTALL_COMMAND ""
    BUILD_ALWAYS ON
    BUILD_BYPRODUCTS ${ZBAR_FIRMWARE_ELF})
  add_dependencies(zbar_firmware_host zbar_firmware_avr)
  target_compile_definitions(zbar_firmware_host PRIVATE ZBAR_FIRMWARE_ELF="${ZBAR_FIRMWARE_ELF}")
  set(ZBAR_HAVE_AVR ON CACHE INTERNAL "")
else()
  message(STATUS "avr-g++ not found: the estimator firmware is not built (zbar firmware-run needs --elf)")
  set(ZBAR_HAVE_AVR OFF CACHE INTERNAL "")
endif()
