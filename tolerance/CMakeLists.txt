find_package(Boost 1.74 REQUIRED)
find_package(hwy REQUIRED)  # Google Highway (libhwy-dev)
add_library(zbar_tolerance
  src/batch.cpp
  src/batch_simd.cpp
  src/perturbation.cpp
  src/sampler.cpp
  src/study.cpp
  src/study_json.cpp)
add_library(zbar::tolerance ALIAS zbar_tolerance)
target_include_directories(zbar_tolerance PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Boost.Random's Sobol engine appears in sampler.hpp; Random123 and TBB stay inside.
target_link_libraries(zbar_tolerance
  PUBLIC zbar::kinematics Eigen3::Eigen Boost::headers nlohmann_json::nlohmann_json
  PRIVATE Random123::Random123 TBB::tbb hwy::hwy zbar::warnings)
# batch_simd.cpp includes itself once per Highway target (foreach_target.h).
target_include_directories(zbar_tolerance PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# The SIMD lanes must be the scalar reference's bits: no target may fuse a multiply and an
# add (GCC contracts by default outside ISO mode, and Highway's AVX2 / AVX-512 targets have FMA).
target_compile_options(zbar_tolerance PRIVATE -ffp-contract=off)
