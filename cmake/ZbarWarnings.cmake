# One interface target carries the project's warning set, so every zbar target
# gets the same diagnostics without touching global flags.
add_library(zbar_warnings INTERFACE)
target_compile_options(zbar_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
# GCC 12 reports a false -Wrestrict inside libstdc++'s std::string concatenation at -O3
# (GCC bug 105329); it points at no line of ours.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(zbar_warnings INTERFACE -Wno-restrict)
endif()
add_library(zbar::warnings ALIAS zbar_warnings)
