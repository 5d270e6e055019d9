#pragma once
// A whole log through the fixed-point estimator: the transducers' codes, then every update
// on the AVR in simavr (with its cycles) or on the host build of the same core.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "zbar/estimator_core/params.hpp"
#include "zbar/estimator/log.hpp"
#include "zbar/firmware/simulator.hpp"

namespace zbar::firmware {

inline constexpr std::uint64_t kBudgetCycles = 2400000;  // 150 ms at 16 MHz

struct CodedLog {
  std::vector<std::array<std::uint16_t, 8>> codes;
  std::array<std::size_t, 8> saturated_rows{};  // rows whose channel j hit a converter end
};

// Parses the header of a parameter set (fxcore's own reader); throws std::invalid_argument
// naming `source` and the fault when the set is not valid.
fxcore::Params read_parameter_header(const std::vector<std::uint8_t>& bytes, const std::string& source);
std::vector<std::uint8_t> read_parameter_file(const std::string& path);

// The log's engineering values as the parameter set's transducers convert them.
CodedLog to_codes(const fxcore::Params& params, const estimator::SensorLog& log);
// One row in fxcore::Channel order (kPa, %, m/s^2).
std::array<double, 8> channels(const estimator::SensorRow& row);

struct LogRun {
  std::vector<fxcore::Estimate> estimates;
  std::vector<std::uint64_t> cycles;  // empty on the host
  std::vector<double> boom_velocity_mmps;  // the core's filtered boom velocity (host runs only)
  FirmwareResources resources;        // zero on the host
};

LogRun run_in_simavr(const std::string& elf, const std::vector<std::uint8_t>& params, const CodedLog& log);
LogRun run_on_host(const std::vector<std::uint8_t>& params, const CodedLog& log);

struct CycleStats {
  std::uint64_t max = 0;
  double mean = 0.0;
  std::uint64_t p99 = 0;  // nearest rank
};
CycleStats cycle_stats(const std::vector<std::uint64_t>& cycles);

// "ok", or the status bits' names joined by '|'.
std::string describe_status(std::uint16_t status);

}  // namespace zbar::firmware
