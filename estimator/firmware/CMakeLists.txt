# The estimator firmware for the ATmega2560, a project of its own: configure it with the
# toolchain file cmake/avr-gcc.cmake (the main build does that as an ExternalProject when
# avr-g++ is installed):
#   cmake -S estimator/firmware -B build-avr -DCMAKE_TOOLCHAIN_FILE=cmake/avr-gcc.cmake
cmake_minimum_required(VERSION 3.25)
project(zbar_firmware LANGUAGES CXX)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE MinSizeRel)
endif()

add_executable(zbar-estimator-fw main.cpp)
set_target_properties(zbar-estimator-fw PROPERTIES SUFFIX ".elf")
target_include_directories(zbar-estimator-fw PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/../core/include)
# Freestanding C++14: the core uses no heap, exceptions, RTTI or standard library.
target_compile_options(zbar-estimator-fw PRIVATE -std=c++14 -O2 -ffreestanding -fno-exceptions -fno-rtti
  -fno-threadsafe-statics -Wall -Wextra -Werror)
target_compile_definitions(zbar-estimator-fw PRIVATE F_CPU=${ZBAR_AVR_F_CPU}UL)
# The parameter set's flash region: section .zbar_params at 0x10000 (64 KiB), 32,512 bytes long
# (kParamsFlashAddress / kParamsCapacity in firmware_interface.hpp). The code sits below it;
# the linker refuses an overlap. The loader (zbar firmware-run) writes the set there.
target_link_options(zbar-estimator-fw PRIVATE -Wl,--section-start=.zbar_params=0x10000)
if(AVR_SIZE)
  add_custom_command(TARGET zbar-estimator-fw POST_BUILD COMMAND ${AVR_SIZE} -A $<TARGET_FILE:zbar-estimator-fw>
    VERBATIM)
endif()
