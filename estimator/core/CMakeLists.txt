# The freestanding fixed-point estimator core: header-only, C++14, no standard library.
add_library(zbar_estimator_core INTERFACE)
add_library(zbar::estimator_core ALIAS zbar_estimator_core)
target_include_directories(zbar_estimator_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

# Proof that the core stays freestanding C++14 on the host too: built with the AVR's
# language level and without exceptions, RTTI or hosted headers.
add_library(zbar_estimator_core_check OBJECT freestanding_check.cpp)
target_link_libraries(zbar_estimator_core_check PRIVATE zbar_estimator_core zbar::warnings)
set_target_properties(zbar_estimator_core_check PROPERTIES CXX_STANDARD 14)
target_compile_options(zbar_estimator_core_check PRIVATE -ffreestanding -fno-exceptions -fno-rtti -nostdinc++ -Werror)
