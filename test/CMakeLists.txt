include(GoogleTest)
add_subdirectory(kinematics)
add_subdirectory(cli)
add_subdirectory(tolerance)
