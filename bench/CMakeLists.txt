add_executable(bench_kinematics bench_kinematics.cpp)
target_link_libraries(bench_kinematics PRIVATE zbar::kinematics benchmark::benchmark)
add_executable(bench_tolerance bench_tolerance.cpp)
target_link_libraries(bench_tolerance PRIVATE zbar::tolerance benchmark::benchmark)
