#pragma once
// The estimator firmware in simavr, in-process: the ATmega2560 at 16 MHz, the parameter
// set written into its flash region, one update per call with the exact cycle count
// between the firmware's start and done markers (estimator/firmware/firmware_interface.hpp).

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "zbar/estimator_core/estimator.hpp"

namespace zbar::firmware {

struct FirmwareResources {
  std::size_t flash_bytes = 0;  // .text + .data + the parameter set
  std::size_t sram_bytes = 0;   // .data + .bss
  std::size_t stack_bytes = 0;  // deepest stack seen so far (painted SRAM that was written)
};

class FirmwareSimulator {
 public:
  static constexpr std::uint32_t kFrequencyHz = 16000000;
  static constexpr const char* kMcu = "atmega2560";

  // Loads the ELF, writes the parameter set into the flash region and runs the firmware to
  // its ready marker. Throws std::runtime_error (the ELF cannot be read or lacks the
  // interface symbols, the set does not fit, the firmware does not come up).
  FirmwareSimulator(const std::string& elf_path, const std::vector<std::uint8_t>& parameter_set);
  ~FirmwareSimulator();
  FirmwareSimulator(const FirmwareSimulator&) = delete;
  FirmwareSimulator& operator=(const FirmwareSimulator&) = delete;

  // What the firmware's own check of the set said (fxcore::LoadStatus).
  fxcore::LoadStatus load_status() const { return load_status_; }
  // One update; `cycles` receives the cycles from start to done marker.
  fxcore::Estimate update(const std::array<std::uint16_t, 8>& codes, std::uint64_t& cycles);
  FirmwareResources resources() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  fxcore::LoadStatus load_status_ = fxcore::kLoadBadMagic;
};

// Where the build put the firmware ELF (empty when avr-g++ was not found at configure time).
std::string default_firmware_elf();

}  // namespace zbar::firmware
