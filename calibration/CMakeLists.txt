find_package(Boost 1.74 REQUIRED)
# libcsv (Debian libcsv-dev) ships neither a CMake package nor a pkg-config file.
find_path(LIBCSV_INCLUDE_DIR csv.h REQUIRED)
find_library(LIBCSV_LIBRARY csv REQUIRED)

add_library(zbar_calibration
  src/prior.cpp
  src/measurements.cpp
  src/simulate.cpp
  src/calibrate.cpp
  src/plan.cpp
  src/calibration_json.cpp)
add_library(zbar::calibration ALIAS zbar_calibration)
target_include_directories(zbar_calibration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(zbar_calibration SYSTEM PRIVATE ${LIBCSV_INCLUDE_DIR})
# zbar, Eigen and nlohmann::json types appear in the public headers; Ceres and libcsv stay inside.
target_link_libraries(zbar_calibration
  PUBLIC zbar::kinematics nlohmann_json::nlohmann_json
  PRIVATE Ceres::ceres Boost::headers ${LIBCSV_LIBRARY} Random123::Random123 zbar::warnings)
