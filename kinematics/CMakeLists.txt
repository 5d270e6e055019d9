find_package(Boost 1.74 REQUIRED)
add_library(zbar_kinematics
  src/topology.cpp
  src/machine.cpp
  src/machine_file.cpp
  src/toml_reader.cpp
  src/inverse.cpp
  src/derivatives.cpp
  src/dynamics.cpp
  src/tolerance_zone.cpp
  src/linearised.cpp)
add_library(zbar::kinematics ALIAS zbar_kinematics)
target_include_directories(zbar_kinematics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Eigen types appear in the public headers, and Random123 in counter_random.hpp (header only);
# toml++, Ceres (jets) and Boost.Math (the normal inverse CDF) stay implementation details.
target_link_libraries(zbar_kinematics
  PUBLIC Eigen3::Eigen Random123::Random123
  PRIVATE Ceres::ceres tomlplusplus::tomlplusplus Boost::headers zbar::warnings)
zbar_embed_text(zbar_kinematics ${PROJECT_SOURCE_DIR}/examples/machines/zbar-15t.toml default_machine_toml)
