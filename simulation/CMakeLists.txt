# The virtual loader. Depends on the kinematics only (posing, rates, statics), so that the
# estimator is judged against a plant it shares nothing with.
find_package(Boost 1.71 REQUIRED)
# Boost 1.74's uBLAS (rosenbrock4's state and matrix types) does not compile as C++20, so
# the one file that instantiates Odeint is built as C++17 behind a plain interface.
add_library(zbar_simulation_odeint OBJECT src/stiff_integrator.cpp)
set_target_properties(zbar_simulation_odeint PROPERTIES CXX_STANDARD 17 POSITION_INDEPENDENT_CODE ON)
target_link_libraries(zbar_simulation_odeint PRIVATE Boost::headers)
add_library(zbar_simulation
  src/scenario.cpp
  src/plant.cpp
  src/simulate.cpp
  $<TARGET_OBJECTS:zbar_simulation_odeint>)
add_library(zbar::simulation ALIAS zbar_simulation)
target_include_directories(zbar_simulation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(zbar_simulation
  PUBLIC zbar::kinematics
  PRIVATE Ceres::ceres tomlplusplus::tomlplusplus zbar::warnings)

# examples/simulation/realism.cpp: the README's realism table.
add_executable(zbar_sim_realism ${PROJECT_SOURCE_DIR}/examples/simulation/realism.cpp)
target_link_libraries(zbar_sim_realism PRIVATE zbar::simulation)
target_compile_definitions(zbar_sim_realism PRIVATE ZBAR_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
