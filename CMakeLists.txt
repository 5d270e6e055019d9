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

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(ZbarWarnings)
include(ZbarDependencies)
include(ZbarEmbed)

if(ZBAR_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
  # Eigen switches to its own aligned malloc under ASan; the Debian Ceres library is built
  # without it, so a matrix allocated on one side and freed on the other is a bad free.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

add_subdirectory(kinematics)
add_subdirectory(kinematics/calibration)
add_subdirectory(reports)
add_subdirectory(tolerance)
add_subdirectory(simulation)
add_subdirectory(estimator)
add_subdirectory(estimator/core)
add_subdirectory(estimator/firmware/host)
add_subdirectory(cli)

if(ZBAR_BUILD_TESTS)
  enable_testing()
  add_subdirectory(test)
endif()
if(ZBAR_BUILD_BENCH)
  add_subdirectory(bench)
endif()
