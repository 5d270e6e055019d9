// The two functions of libhwy.so that zbar's dynamic dispatch calls (HWY_DYNAMIC_DISPATCH in
// tolerance/src/batch_simd.cpp), defined here so that the zbar executable does not load
// libhwy.so: its static initialiser calibrates a benchmark timer (hwy::platform::
// TimerResolution), about 3 ms of CPU at every start, which zbar never uses. zbar-full, the
// tests and the benchmarks keep libhwy.so (and its SetSupportedTargetsForTest).
#include <hwy/targets.h>

#include "simd_targets.hpp"

namespace hwy {

int64_t SupportedTargets() {
  static const int64_t targets = zbar::cli::detect_simd_targets();
  return targets;
}

ChosenTarget& GetChosenTarget() {
  static ChosenTarget chosen;
  return chosen;
}

}  // namespace hwy
