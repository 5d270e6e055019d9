add_executable(bench_kinematics bench_kinematics.cpp)
target_link_libraries(bench_kinematics PRIVATE zbar::kinematics benchmark::benchmark)
add_executable(bench_calibration bench_calibration.cpp)
target_link_libraries(bench_calibration PRIVATE zbar::calibration benchmark::benchmark)
