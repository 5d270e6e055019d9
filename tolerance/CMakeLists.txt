find_package(Boost 1.74 REQUIRED)
add_library(zbar_tolerance
  src/perturbation.cpp
  src/sampler.cpp
  src/study.cpp
  src/study_json.cpp)
add_library(zbar::tolerance ALIAS zbar_tolerance)
target_include_directories(zbar_tolerance PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Boost.Random's Sobol engine appears in sampler.hpp; Random123 and TBB stay inside.
target_link_libraries(zbar_tolerance
  PUBLIC zbar::kinematics Eigen3::Eigen Boost::headers nlohmann_json::nlohmann_json
  PRIVATE Random123::Random123 TBB::tbb zbar::warnings)
