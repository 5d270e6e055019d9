# libxml2 parses the SVG figures and the page (strictly, as XML) in the tests only.
find_package(LibXml2 REQUIRED)
# libpng reads the figures back (Figures.PngCompressionChangesTheBytesNotThePixels).
find_package(PNG REQUIRED)
add_executable(test_reports
  test_reports.cpp
  test_calibration_report.cpp
  test_compare_report.cpp
  test_estimate_report.cpp
  synthetic_study.cpp)
# The study, calibration and estimate documents come from the libraries that own them.
target_link_libraries(test_reports PRIVATE zbar::reports zbar::tolerance zbar::calibration zbar::estimator zbar::kinematics
                                           LibXml2::LibXml2 PNG::PNG GTest::gtest_main zbar::warnings)
target_compile_definitions(test_reports PRIVATE ZBAR_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
zbar_test_runs_binary(test_reports)
# PLplot draws text through cairo and fontconfig, whose font cache LeakSanitizer reports.
gtest_discover_tests(test_reports DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/.ci/lsan.supp")
