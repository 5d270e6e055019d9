#pragma once
// The contract between the firmware (estimator/firmware/main.cpp) and the host that runs it
// in simavr (zbar firmware-run). Plain C++14, included by both.
//
// - The parameter set lives in flash at kParamsFlashAddress (section .zbar_params, placed by
//   the linker flag in estimator/firmware/CMakeLists.txt), at most kParamsCapacity bytes.
//   The loader writes it there before the first instruction runs.
// - Each update: the host writes the eight ADC codes into zbar_io.codes and bumps
//   zbar_io.request; the firmware writes kMarkerStart to GPIOR0, runs one update, stores
//   the estimate and status, writes kMarkerDone to GPIOR0 and copies request to done.
//   Cycles per update = avr cycle at the done marker - cycle at the start marker.
// - At reset the firmware loads the parameter set (CRC checked) and reports the outcome in
//   zbar_io.load_status before its first kMarkerReady.

#include <stdint.h>

namespace zbar {
namespace firmware {

constexpr uint32_t kParamsFlashAddress = 0x10000;  // 64 KiB: clear of the code below it
constexpr uint16_t kParamsCapacity = 0x7F00;       // 31.75 KiB (an avr-gcc object stays below 32 KiB)
constexpr uint8_t kGpior0DataAddress = 0x3E;       // GPIOR0 in data space (I/O 0x1E), ATmega2560
constexpr uint8_t kMarkerReady = 0xA0;
constexpr uint8_t kMarkerStart = 0xA1;
constexpr uint8_t kMarkerDone = 0xA2;

// Mirrors the firmware's `zbar_io` object, byte for byte (AVR: no padding; checked by the host
// against the ELF's symbol addresses of the fields it needs).
struct Io {
  uint16_t codes[8];
  uint16_t request;
  uint16_t done;
  int32_t payload_kg;
  uint16_t status;
  uint8_t load_status;
  uint8_t reserved;
};

}  // namespace firmware
}  // namespace zbar
