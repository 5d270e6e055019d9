add_executable(test_estimator
  test_model.cpp
  test_pipeline.cpp)
target_link_libraries(test_estimator PRIVATE zbar::estimator GTest::gtest_main zbar::warnings)
gtest_discover_tests(test_estimator DISCOVERY_TIMEOUT 60)
