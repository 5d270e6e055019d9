#include "simd_targets.hpp"

#include <hwy/detect_targets.h>

#if defined(__x86_64__) || defined(__i386__)
#include <cpuid.h>
#endif

namespace zbar::cli {

namespace {
#if defined(__x86_64__) || defined(__i386__)
struct Regs {
  unsigned a = 0, b = 0, c = 0, d = 0;
};
Regs cpuid(unsigned leaf, unsigned sub) {
  Regs r;
  if (!__get_cpuid_count(leaf, sub, &r.a, &r.b, &r.c, &r.d)) r = Regs{};
  return r;
}
bool bit(unsigned reg, int i) { return ((reg >> i) & 1U) != 0; }
#endif
}  // namespace

std::int64_t detect_simd_targets() {
  std::int64_t targets = HWY_SCALAR | HWY_EMU128;
#if defined(__x86_64__) || defined(__i386__)
  const unsigned max_leaf = __get_cpuid_max(0, nullptr);
  const unsigned max_ext = __get_cpuid_max(0x80000000U, nullptr);
  if (max_leaf < 1) return targets;
  const Regs l1 = cpuid(1, 0);
  const Regs l7 = max_leaf >= 7 ? cpuid(7, 0) : Regs{};
  const Regs e1 = max_ext >= 0x80000001U ? cpuid(0x80000001U, 0) : Regs{};
  // Intel SDM vol. 2A, CPUID: leaf 1 EDX 25 SSE, 26 SSE2; ECX 0 SSE3, 1 PCLMULQDQ, 9 SSSE3,
  // 12 FMA, 19 SSE4.1, 20 SSE4.2, 22 MOVBE, 23 POPCNT, 25 AES, 27 OSXSAVE, 28 AVX, 29 F16C;
  // leaf 7 EBX 3 BMI1, 5 AVX2, 8 BMI2, 16 AVX512F, 17 DQ, 28 CD, 30 BW, 31 VL;
  // leaf 0x80000001 ECX 5 LZCNT.
  const bool ssse3 = bit(l1.d, 25) && bit(l1.d, 26) && bit(l1.c, 0) && bit(l1.c, 9);
  const bool sse4 = ssse3 && bit(l1.c, 19) && bit(l1.c, 20) && bit(l1.c, 1) && bit(l1.c, 25);
  bool avx2 = sse4 && bit(l1.c, 28) && bit(l7.b, 5) && bit(e1.c, 5) && bit(l7.b, 3) && bit(l7.b, 8) &&
              bit(l1.c, 12) && bit(l1.c, 29);
  bool avx3 = avx2 && bit(l7.b, 16) && bit(l7.b, 31) && bit(l7.b, 17) && bit(l7.b, 30) && bit(l7.b, 28);
  // The OS must save what the wider targets use: XCR0 bits 1 (SSE), 2 (AVX) and 5..7 (opmask,
  // ZMM0-15 upper halves, ZMM16-31). Without OSXSAVE no AVX target can run.
  if (!bit(l1.c, 27)) {
    avx2 = avx3 = false;
  } else {
    unsigned lo = 0, hi = 0;
    __asm__ volatile("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
    if (!bit(lo, 1) || !bit(lo, 2)) avx2 = avx3 = false;
    if (!bit(lo, 5) || !bit(lo, 6) || !bit(lo, 7)) avx3 = false;
  }
  if (ssse3) targets |= HWY_SSSE3;
  if (sse4) targets |= HWY_SSE4;
  if (avx2) targets |= HWY_AVX2;
  if (avx3) targets |= HWY_AVX3;
#endif
  return targets;
}

}  // namespace zbar::cli
