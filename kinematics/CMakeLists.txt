add_library(zbar_kinematics
  src/topology.cpp
  src/machine.cpp
  src/machine_file.cpp
  src/inverse.cpp
  src/derivatives.cpp)
add_library(zbar::kinematics ALIAS zbar_kinematics)
target_include_directories(zbar_kinematics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Eigen types appear in the public headers; toml++ and Ceres (jets) stay implementation details.
target_link_libraries(zbar_kinematics
  PUBLIC Eigen3::Eigen
  PRIVATE Ceres::ceres tomlplusplus::tomlplusplus zbar::warnings)
zbar_embed_text(zbar_kinematics ${PROJECT_SOURCE_DIR}/examples/machines/zbar-15t.toml default_machine_toml)
