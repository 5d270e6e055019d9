#pragma once
// The key of calibration's draws (synthetic machines and measurements) in the project's one
// Philox generator (zbar/kinematics/counter_random.hpp): stream 1 draws machines, stream 2
// poses and noise.
#include <cstdint>

#include "zbar/kinematics/counter_random.hpp"

namespace zbar::calibration::detail {

inline constexpr std::uint64_t kCalibrationKey = 0x7a626172ULL;  // "zbar"

}  // namespace zbar::calibration::detail
