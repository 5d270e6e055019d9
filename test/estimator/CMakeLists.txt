add_executable(test_estimator
  test_model.cpp
  test_pipeline.cpp
  test_log.cpp
  test_train.cpp)
target_link_libraries(test_estimator PRIVATE zbar::estimator GTest::gtest_main zbar::warnings)
target_compile_definitions(test_estimator PRIVATE ZBAR_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
gtest_discover_tests(test_estimator DISCOVERY_TIMEOUT 60)
