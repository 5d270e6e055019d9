# Figures are drawn with PLplot's cairo drivers; the sample envelope comes from CGAL.
# PLplot through pkg-config: Debian's CMake package for it requires every language binding
# (Tcl, Ada, ...) to be installed.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)
find_package(CGAL REQUIRED)
# libpng encodes the PNG figures PLplot draws into memory (cairo links it already).
find_package(PNG REQUIRED)
add_library(zbar_reports
  src/io.cpp
  src/report_folder.cpp
  src/envelope.cpp
  src/figures.cpp
  src/page.cpp
  src/study_document.cpp
  src/study_tables.cpp
  src/study_panels.cpp
  src/study_report.cpp
  src/calibration_report.cpp
  src/compare_report.cpp
  src/estimate_report.cpp)
add_library(zbar::reports ALIAS zbar_reports)
target_include_directories(zbar_reports PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Eigen, the Model and the study result appear in the public headers; PLplot and CGAL stay implementation details.
target_link_libraries(zbar_reports
  PUBLIC nlohmann_json::nlohmann_json Eigen3::Eigen zbar::kinematics zbar::tolerance
  PRIVATE PkgConfig::PLPLOT CGAL::CGAL PNG::PNG TBB::tbb zbar::warnings)
