// Compiles the core as the firmware does (C++14, freestanding, no C++ library headers on
// the include path) so that a hosted dependency is a host build error, not an AVR surprise.
#include "zbar/estimator_core/estimator.hpp"

namespace {
struct NoMemory {
  uint8_t byte(uint32_t) const { return 0; }
};
}  // namespace

int zbar_estimator_core_freestanding_check() {
  static NoMemory mem;
  static zbar::fxcore::Estimator<NoMemory> e;
  const uint16_t codes[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  return e.load(mem) == zbar::fxcore::kLoadOk ? 0 : int(e.update(codes).status);
}
