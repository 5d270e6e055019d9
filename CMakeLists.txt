cmake_minimum_required(VERSION 3.25)
project(zbar VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ZBAR_BUILD_TESTS "Build the GoogleTest suite" ON)
option(ZBAR_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(ZBAR_SANITIZE "Build with -fsanitize=address,undefined" OFF)
# A separate clang build of the libraries with the harnesses of test/fuzz (test/fuzz/run).
option(ZBAR_FUZZ "Build the libFuzzer harnesses of test/fuzz (clang, with ASan and UBSan)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(ZbarWarnings)
include(ZbarDependencies)
include(ZbarEmbed)

if(ZBAR_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "ZBAR_FUZZ needs clang (libFuzzer); configure with -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  set(ZBAR_SANITIZE ON)
  # Coverage feedback for libFuzzer in every library; the harnesses link its main.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(ZBAR_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
  # Eigen switches to its own aligned malloc under ASan; the Debian Ceres library is built
  # without it, so a matrix allocated on one side and freed on the other is a bad free.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

add_subdirectory(kinematics)
add_subdirectory(calibration)
add_subdirectory(reports)
add_subdirectory(tolerance)
add_subdirectory(simulation)
add_subdirectory(cli)

if(ZBAR_BUILD_TESTS)
  enable_testing()
  add_subdirectory(test)
endif()
if(ZBAR_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(ZBAR_FUZZ)
  add_subdirectory(test/fuzz)
endif()
