#pragma once
// Saturating fixed-point arithmetic of the freestanding estimator core.
//
// Freestanding C++14: built by the host compiler and by Debian's avr-g++ 5.4 (where int is
// 16 bits), so every operation names its widths explicitly: no heap, no exceptions, no RTTI,
// no standard library, only <stdint.h>. Every result is exact integer arithmetic (products
// formed in int64_t, which no operand here can overflow), rounded half away from zero once,
// then saturated to int32_t; a saturation sets a flag instead of wrapping, so it is never
// silent. Right shifts of negative numbers are arithmetic in GCC on both targets, and
// division truncates toward zero (C++11), so host and AVR give the same bits.

#include <stdint.h>

namespace zbar {
namespace fxcore {

// x -> round(x * m / 2^s): a real factor m / 2^s with a 32-bit mantissa (|m| < 2^31) and
// s in [0, 62]. The exporter picks s so that |m| lies in [2^29, 2^30): the factor's relative
// rounding error is then below 2^-30.
constexpr int32_t kInt32Max = 2147483647;
constexpr int32_t kInt32Min = -kInt32Max - 1;

struct Scale {
  int32_t m;
  uint8_t s;
};

// x -> offset + round(x * m / 2^s).
struct Affine {
  int32_t offset;
  Scale k;
};

// Sticky saturation flag of one update.
struct Saturation {
  bool hit;
};

inline int32_t saturate32(int64_t v, Saturation& sat) {
  if (v > int64_t(kInt32Max)) {
    sat.hit = true;
    return kInt32Max;
  }
  if (v < int64_t(kInt32Min)) {
    sat.hit = true;
    return kInt32Min;
  }
  return int32_t(v);
}

// round(v / 2^s), half away from zero; s in [0, 62]. |v| < 2^62 so the half never overflows.
inline int64_t round_shift64(int64_t v, uint8_t s) {
  if (s == 0) return v;
  const int64_t half = int64_t(1) << (s - 1);
  if (v >= 0) return (v + half) >> s;
  return -((-v + half) >> s);
}

// round(v / 2^s), half away from zero, on 32 bits; s in [1, 31].
inline int32_t round_shift32(int32_t v, uint8_t s) {
  const bool negative = v < 0;
  const uint32_t m = negative ? 0u - uint32_t(v) : uint32_t(v);
  const uint32_t r = (m >> s) + ((m >> (s - 1)) & 1u);
  return negative ? -int32_t(r) : int32_t(r);
}

// round(x * k.m / 2^k.s), half away from zero: |x * m| < 2^62, exact in int64. (A version
// on 16-bit pieces with 32-bit shifts measured slower on the AVR: 35.0k against 31.8k
// cycles per static update, its variable shifts being bit loops there.)
inline int32_t scale(int32_t x, const Scale& k, Saturation& sat) {
  return saturate32(round_shift64(int64_t(x) * int64_t(k.m), k.s), sat);
}

inline int32_t apply(int32_t x, const Affine& a, Saturation& sat) {
  return saturate32(int64_t(a.offset) + int64_t(scale(x, a.k, sat)), sat);
}

inline int32_t add_sat(int32_t a, int32_t b, Saturation& sat) {
  return saturate32(int64_t(a) + int64_t(b), sat);
}
inline int32_t sub_sat(int32_t a, int32_t b, Saturation& sat) {
  return saturate32(int64_t(a) - int64_t(b), sat);
}

inline int32_t clamp32(int32_t v, int32_t lo, int32_t hi, bool& clamped) {
  if (v < lo) {
    clamped = true;
    return lo;
  }
  if (v > hi) {
    clamped = true;
    return hi;
  }
  return v;
}

// round(num * 2^s / den), half away from zero; den > 0, s <= 30. One 32-bit division for
// the integer part, then s bits of restoring long division: no 64-bit division.
inline int32_t divide_shifted(int32_t num, int32_t den, uint8_t s, Saturation& sat) {
  const bool negative = num < 0;
  const uint32_t n = negative ? 0u - uint32_t(num) : uint32_t(num);
  const uint32_t d = uint32_t(den);
  uint32_t q = n / d, r = n % d;
  for (uint8_t i = 0; i < s; ++i) {
    if (q >= (uint32_t(1) << 31)) {  // the next bit would not fit
      sat.hit = true;
      return negative ? kInt32Min : kInt32Max;
    }
    q <<= 1;
    r <<= 1;  // r < d < 2^31: no overflow
    if (r >= d) {
      r -= d;
      q |= 1u;
    }
  }
  if (r >= d - r) ++q;  // the remainder is at least half the divisor: round away from zero
  if (q > uint32_t(kInt32Max)) {
    if (negative && q == uint32_t(1) << 31) return kInt32Min;
    sat.hit = true;
    return negative ? kInt32Min : kInt32Max;
  }
  return negative ? -int32_t(q) : int32_t(q);
}

// First-order low-pass y += round(a * (x - y) / 2^15) with a in Q15 (0..32768 = 0..1).
inline int32_t lowpass(int32_t y, int32_t x, uint16_t a_q15, Saturation& sat) {
  const int32_t d = sub_sat(x, y, sat);
  const Scale a{int32_t(a_q15), 15};
  return add_sat(y, scale(d, a, sat), sat);
}

}  // namespace fxcore
}  // namespace zbar
