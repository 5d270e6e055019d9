# The double-precision payload estimator with training (Ceres) and the ambiguity detector
# (CGAL's k-d tree). It shares nothing with simulation/: only zbar::kinematics.
find_package(CGAL REQUIRED)
find_path(LIBCSV_INCLUDE_DIR csv.h REQUIRED)
find_library(LIBCSV_LIBRARY csv REQUIRED)
add_library(zbar_estimator
  src/model.cpp
  src/pipeline.cpp
  src/log.cpp
  src/evaluate.cpp
  src/summary.cpp
  src/train.cpp
  src/ambiguity.cpp
  src/tare.cpp)
add_library(zbar::estimator ALIAS zbar_estimator)
target_include_directories(zbar_estimator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(zbar_estimator SYSTEM PRIVATE ${LIBCSV_INCLUDE_DIR})
# Eigen, nlohmann::json and the kinematics Model appear in the public headers.
target_link_libraries(zbar_estimator
  PUBLIC zbar::kinematics nlohmann_json::nlohmann_json Eigen3::Eigen
  PRIVATE zbar::reports Ceres::ceres CGAL::CGAL ${LIBCSV_LIBRARY} Random123::Random123 zbar::warnings)
