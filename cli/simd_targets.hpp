#pragma once
// Which of Highway's x86 targets this processor and its operating system can run, for the zbar
// executable, which does not load libhwy.so (see hwy_runtime.cpp).

#include <cstdint>

namespace zbar::cli {

// Highway's target bits (hwy/detect_targets.h) for SSSE3, SSE4, AVX2 and AVX3 (AVX-512 F, VL,
// DQ, BW, CD), each only when every instruction-set extension Highway's target uses is reported by
// CPUID and the OS saves the registers it needs (XCR0); always HWY_SCALAR and HWY_EMU128.
// AVX3_DL and later are never reported (zbar does not compile them).
std::int64_t detect_simd_targets();

}  // namespace zbar::cli
