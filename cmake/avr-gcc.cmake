# Toolchain file: Debian's gcc-avr (avr-g++ 5.4) and avr-libc for the ATmega2560.
# Used by the firmware's own configure (estimator/firmware/CMakeLists.txt), which the main
# build runs as an ExternalProject so that the host build stays a normal host build.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR avr)
find_program(AVR_GXX avr-g++ REQUIRED)
find_program(AVR_GCC avr-gcc REQUIRED)
find_program(AVR_SIZE avr-size)
set(CMAKE_C_COMPILER ${AVR_GCC})
set(CMAKE_CXX_COMPILER ${AVR_GXX})
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)
set(ZBAR_AVR_MCU atmega2560 CACHE STRING "AVR part")
set(ZBAR_AVR_F_CPU 16000000 CACHE STRING "CPU clock, Hz")
set(CMAKE_C_FLAGS_INIT "-mmcu=${ZBAR_AVR_MCU}")
set(CMAKE_CXX_FLAGS_INIT "-mmcu=${ZBAR_AVR_MCU}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "-mmcu=${ZBAR_AVR_MCU}")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
