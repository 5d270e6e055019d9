# One interface target carries the project's warning set, so every zbar target
# gets the same diagnostics without touching global flags.
add_library(zbar_warnings INTERFACE)
target_compile_options(zbar_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
add_library(zbar::warnings ALIAS zbar_warnings)
