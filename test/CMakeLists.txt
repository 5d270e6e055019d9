include(GoogleTest)
add_subdirectory(kinematics)
add_subdirectory(tolerance)
add_subdirectory(reports)
