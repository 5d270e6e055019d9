include(GoogleTest)
add_subdirectory(kinematics)
