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

// The hot helpers are inlined into the update: as out-of-line calls avr-gcc saves and
// restores up to 18 registers around each (flash is plentiful, cycles are not).
#define ZBAR_FX_INLINE inline __attribute__((always_inline))

// x -> round(x * m / 2^s): a real factor m / 2^s with a 32-bit mantissa (|m| < 2^31) and
// s in [0, 62]. The exporter picks s = 1 (mod 8) with |m| in [2^22, 2^30): the factor's
// relative rounding error is then below 2^-23, and the rounding shift goes by whole bytes.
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
// (The host's reference form: the core itself no longer forms 64-bit values, see U64.)
inline int64_t round_shift64(int64_t v, uint8_t s) {
  if (s == 0) return v;
  const int64_t half = int64_t(1) << (s - 1);
  if (v >= 0) return (v + half) >> s;
  return -((-v + half) >> s);
}

// Variable shifts of 32 bits: a whole-byte part the AVR does by moving registers, then at
// most 7 single-bit steps (a plain `v >> s` is a loop of s single-bit steps there). s in [0, 31].
ZBAR_FX_INLINE uint32_t shr32(uint32_t v, uint8_t s) {
  if (s & 16u) v >>= 16;
  if (s & 8u) v >>= 8;
  return v >> (s & 7u);
}
ZBAR_FX_INLINE uint32_t shl32(uint32_t v, uint8_t s) {
  if (s & 16u) v <<= 16;
  if (s & 8u) v <<= 8;
  return v << (s & 7u);
}

// round(m / 2^s) of a magnitude, half up; s in [1, 31].
ZBAR_FX_INLINE uint32_t round_shr32(uint32_t m, uint8_t s) {
  const uint32_t t = shr32(m, uint8_t(s - 1));
  return (t >> 1) + (t & 1u);
}

// round(v / 2^s), half away from zero, on 32 bits; s in [1, 31].
ZBAR_FX_INLINE int32_t round_shift32(int32_t v, uint8_t s) {
  const bool negative = v < 0;
  const uint32_t r = round_shr32(negative ? 0u - uint32_t(v) : uint32_t(v), s);
  return negative ? int32_t(0u - r) : int32_t(r);
}

// An unsigned 64-bit magnitude as two 32-bit halves. avr-gcc 5.4 turns every int64_t
// operation into a library call (a 64 x 64 product, shifts one bit per step, even additions
// and comparisons): these halves keep products on the AVR's hardware multiplier as 16 x 16
// -> 32 widening products and shifts byte-wise. Every result equals the int64_t one bit for
// bit (exact integer arithmetic, the same rounding), so host and AVR still agree.
struct U64 {
  uint32_t hi;
  uint32_t lo;
};

// 16 x 16 -> 32 unsigned. On the AVR four hardware MULs inline: avr-gcc 5.4 keeps the
// widening pattern only where it sees both operands' zero extension, and after inlining it
// often does not (it then calls the 32 x 32 __mulsi3, about three times slower).
#if defined(__AVR__) && defined(__AVR_HAVE_MUL__)
ZBAR_FX_INLINE uint32_t mul16(uint16_t a, uint16_t b) {
  uint32_t r;
  __asm__(
      "mul  %A1, %A2\n\t"
      "mov  %A0, r0\n\t"
      "mov  %B0, r1\n\t"
      "mul  %B1, %B2\n\t"
      "mov  %C0, r0\n\t"
      "mov  %D0, r1\n\t"
      "mul  %B1, %A2\n\t"
      "add  %B0, r0\n\t"
      "adc  %C0, r1\n\t"
      "clr  __zero_reg__\n\t"  // EOR leaves the carry alone
      "adc  %D0, __zero_reg__\n\t"
      "mul  %A1, %B2\n\t"
      "add  %B0, r0\n\t"
      "adc  %C0, r1\n\t"
      "clr  __zero_reg__\n\t"
      "adc  %D0, __zero_reg__"
      : "=&r"(r)
      : "r"(a), "r"(b)
      : "r0");
  return r;
}
#else
inline uint32_t mul16(uint16_t a, uint16_t b) { return uint32_t(a) * uint32_t(b); }
#endif

// r += m * 2^16.
ZBAR_FX_INLINE void add_shifted16(U64& r, uint32_t m) {
  const uint32_t low = m << 16;
  r.lo += low;
  if (r.lo < low) ++r.hi;
  r.hi += m >> 16;
}

// The full product a * b. On the AVR sixteen 8 x 8 hardware products in one block: the
// four on the diagonal land on bytes of their own, each other one is added at its byte
// offset with its carry rippled to the top (about 100 cycles; 16 x 16 pieces composed in C
// took about a third more). Elsewhere (and as the reference) from 16 x 16 -> 32 pieces;
// pieces that are zero (a factor below 2^16: filter gains, cell weights) cost no multiply.
#if defined(__AVR__) && defined(__AVR_HAVE_MUL__)
ZBAR_FX_INLINE U64 mul_u32(uint32_t a, uint32_t b) {
  // As (a1 2^16 + a0)(b1 2^16 + b0): a0 b0 and a1 b1 in bytes 0..3 and 4..7, each of their
  // cross products carried only within its own half (each half's product is below 2^32),
  // then the eight products of a0 b1 + a1 b0 at their byte offsets, carried to the top.
  uint32_t lo, hi;
  uint8_t z;
  __asm__(
      "mul  %A[a], %A[b]\n\t"
      "mov  %A[lo], r0\n\t"
      "mov  %B[lo], r1\n\t"
      "mul  %B[a], %B[b]\n\t"
      "mov  %C[lo], r0\n\t"
      "mov  %D[lo], r1\n\t"
      "mul  %C[a], %C[b]\n\t"
      "mov  %A[hi], r0\n\t"
      "mov  %B[hi], r1\n\t"
      "mul  %D[a], %D[b]\n\t"
      "mov  %C[hi], r0\n\t"
      "mov  %D[hi], r1\n\t"
      "clr  %[z]\n\t"
      "mul  %B[a], %A[b]\n\t"
      "add  %B[lo], r0\n\t"
      "adc  %C[lo], r1\n\t"
      "adc  %D[lo], %[z]\n\t"
      "mul  %A[a], %B[b]\n\t"
      "add  %B[lo], r0\n\t"
      "adc  %C[lo], r1\n\t"
      "adc  %D[lo], %[z]\n\t"
      "mul  %D[a], %C[b]\n\t"
      "add  %B[hi], r0\n\t"
      "adc  %C[hi], r1\n\t"
      "adc  %D[hi], %[z]\n\t"
      "mul  %C[a], %D[b]\n\t"
      "add  %B[hi], r0\n\t"
      "adc  %C[hi], r1\n\t"
      "adc  %D[hi], %[z]\n\t"
      "mul  %A[a], %C[b]\n\t"
      "add  %C[lo], r0\n\t"
      "adc  %D[lo], r1\n\t"
      "adc  %A[hi], %[z]\n\t"
      "adc  %B[hi], %[z]\n\t"
      "adc  %C[hi], %[z]\n\t"
      "adc  %D[hi], %[z]\n\t"
      "mul  %C[a], %A[b]\n\t"
      "add  %C[lo], r0\n\t"
      "adc  %D[lo], r1\n\t"
      "adc  %A[hi], %[z]\n\t"
      "adc  %B[hi], %[z]\n\t"
      "adc  %C[hi], %[z]\n\t"
      "adc  %D[hi], %[z]\n\t"
      "mul  %A[a], %D[b]\n\t"
      "add  %D[lo], r0\n\t"
      "adc  %A[hi], r1\n\t"
      "adc  %B[hi], %[z]\n\t"
      "adc  %C[hi], %[z]\n\t"
      "adc  %D[hi], %[z]\n\t"
      "mul  %B[a], %C[b]\n\t"
      "add  %D[lo], r0\n\t"
      "adc  %A[hi], r1\n\t"
      "adc  %B[hi], %[z]\n\t"
      "adc  %C[hi], %[z]\n\t"
      "adc  %D[hi], %[z]\n\t"
      "mul  %C[a], %B[b]\n\t"
      "add  %D[lo], r0\n\t"
      "adc  %A[hi], r1\n\t"
      "adc  %B[hi], %[z]\n\t"
      "adc  %C[hi], %[z]\n\t"
      "adc  %D[hi], %[z]\n\t"
      "mul  %D[a], %A[b]\n\t"
      "add  %D[lo], r0\n\t"
      "adc  %A[hi], r1\n\t"
      "adc  %B[hi], %[z]\n\t"
      "adc  %C[hi], %[z]\n\t"
      "adc  %D[hi], %[z]\n\t"
      "mul  %B[a], %D[b]\n\t"
      "add  %A[hi], r0\n\t"
      "adc  %B[hi], r1\n\t"
      "adc  %C[hi], %[z]\n\t"
      "adc  %D[hi], %[z]\n\t"
      "mul  %D[a], %B[b]\n\t"
      "add  %A[hi], r0\n\t"
      "adc  %B[hi], r1\n\t"
      "adc  %C[hi], %[z]\n\t"
      "adc  %D[hi], %[z]\n\t"
      "clr  __zero_reg__"
      : [lo] "=&r"(lo), [hi] "=&r"(hi), [z] "=&r"(z)
      : [a] "r"(a), [b] "r"(b)
      : "r0");
  return U64{hi, lo};
}
#else
ZBAR_FX_INLINE U64 mul_u32(uint32_t a, uint32_t b) {
  const uint16_t a1 = uint16_t(a >> 16), a0 = uint16_t(a), b1 = uint16_t(b >> 16), b0 = uint16_t(b);
  U64 r{0u, mul16(a0, b0)};
  if (a1 != 0u) {
    add_shifted16(r, mul16(a1, b0));
    if (b1 != 0u) r.hi += mul16(a1, b1);
  }
  if (b1 != 0u) add_shifted16(r, mul16(a0, b1));
  return r;
}
#endif

// a * b for b < 2^16 (filter gains, cell weights): eight 8 x 8 products on the AVR.
#if defined(__AVR__) && defined(__AVR_HAVE_MUL__)
ZBAR_FX_INLINE U64 mul_u32_u16(uint32_t a, uint16_t b) {
  uint32_t lo, hi;
  uint8_t z;
  __asm__(
      "mul  %A[a], %A[b]\n\t"
      "mov  %A[lo], r0\n\t"
      "mov  %B[lo], r1\n\t"
      "mul  %C[a], %A[b]\n\t"
      "mov  %C[lo], r0\n\t"
      "mov  %D[lo], r1\n\t"
      "mul  %D[a], %B[b]\n\t"
      "mov  %A[hi], r0\n\t"
      "mov  %B[hi], r1\n\t"
      "clr  %[z]\n\t"
      "clr  %C[hi]\n\t"
      "clr  %D[hi]\n\t"
      "mul  %B[a], %A[b]\n\t"
      "add  %B[lo], r0\n\t"
      "adc  %C[lo], r1\n\t"
      "adc  %D[lo], %[z]\n\t"
      "adc  %A[hi], %[z]\n\t"
      "adc  %B[hi], %[z]\n\t"
      "mul  %A[a], %B[b]\n\t"
      "add  %B[lo], r0\n\t"
      "adc  %C[lo], r1\n\t"
      "adc  %D[lo], %[z]\n\t"
      "adc  %A[hi], %[z]\n\t"
      "adc  %B[hi], %[z]\n\t"
      "mul  %B[a], %B[b]\n\t"
      "add  %C[lo], r0\n\t"
      "adc  %D[lo], r1\n\t"
      "adc  %A[hi], %[z]\n\t"
      "adc  %B[hi], %[z]\n\t"
      "mul  %C[a], %B[b]\n\t"
      "add  %D[lo], r0\n\t"
      "adc  %A[hi], r1\n\t"
      "adc  %B[hi], %[z]\n\t"
      "mul  %D[a], %A[b]\n\t"
      "add  %D[lo], r0\n\t"
      "adc  %A[hi], r1\n\t"
      "adc  %B[hi], %[z]\n\t"
      "clr  __zero_reg__"
      : [lo] "=&r"(lo), [hi] "=&r"(hi), [z] "=&r"(z)
      : [a] "r"(a), [b] "r"(b)
      : "r0");
  return U64{hi, lo};
}
#else
ZBAR_FX_INLINE U64 mul_u32_u16(uint32_t a, uint16_t b) { return mul_u32(a, b); }
#endif

#if defined(__AVR__)
// a + b and a - b modulo 2^64: on the AVR eight ADD/ADC (SUB/SBC), not a 32-bit comparison
// for the carry.
ZBAR_FX_INLINE U64 add_u64(U64 a, U64 b) {
  __asm__(
      "add  %A[lo], %A[blo]\n\t"
      "adc  %B[lo], %B[blo]\n\t"
      "adc  %C[lo], %C[blo]\n\t"
      "adc  %D[lo], %D[blo]\n\t"
      "adc  %A[hi], %A[bhi]\n\t"
      "adc  %B[hi], %B[bhi]\n\t"
      "adc  %C[hi], %C[bhi]\n\t"
      "adc  %D[hi], %D[bhi]"
      : [lo] "+r"(a.lo), [hi] "+r"(a.hi)
      : [blo] "r"(b.lo), [bhi] "r"(b.hi));
  return a;
}
ZBAR_FX_INLINE U64 sub_u64(U64 a, U64 b) {
  __asm__(
      "sub  %A[lo], %A[blo]\n\t"
      "sbc  %B[lo], %B[blo]\n\t"
      "sbc  %C[lo], %C[blo]\n\t"
      "sbc  %D[lo], %D[blo]\n\t"
      "sbc  %A[hi], %A[bhi]\n\t"
      "sbc  %B[hi], %B[bhi]\n\t"
      "sbc  %C[hi], %C[bhi]\n\t"
      "sbc  %D[hi], %D[bhi]"
      : [lo] "+r"(a.lo), [hi] "+r"(a.hi)
      : [blo] "r"(b.lo), [bhi] "r"(b.hi));
  return a;
}
#else
ZBAR_FX_INLINE U64 add_u64(U64 a, U64 b) {
  U64 r{a.hi + b.hi, a.lo + b.lo};
  if (r.lo < a.lo) ++r.hi;
  return r;
}
// a - b for a >= b (modulo 2^64 otherwise).
ZBAR_FX_INLINE U64 sub_u64(U64 a, U64 b) {
  U64 r{a.hi - b.hi, a.lo - b.lo};
  if (a.lo < b.lo) --r.hi;
  return r;
}
#endif
ZBAR_FX_INLINE bool less_u64(U64 a, U64 b) { return a.hi < b.hi || (a.hi == b.hi && a.lo < b.lo); }

// v / 2 truncated: on the AVR one LSR and seven ROR.
#if defined(__AVR__)
ZBAR_FX_INLINE U64 shr64_1(U64 v) {
  __asm__(
      "lsr  %D[hi]\n\t"
      "ror  %C[hi]\n\t"
      "ror  %B[hi]\n\t"
      "ror  %A[hi]\n\t"
      "ror  %D[lo]\n\t"
      "ror  %C[lo]\n\t"
      "ror  %B[lo]\n\t"
      "ror  %A[lo]"
      : [hi] "+r"(v.hi), [lo] "+r"(v.lo));
  return v;
}
#else
ZBAR_FX_INLINE U64 shr64_1(U64 v) { return U64{v.hi >> 1, (v.lo >> 1) | (v.hi << 31)}; }
#endif

// v / 2^(8 n) truncated, n in [0, 7]: register moves only (every shift here is by a
// constant multiple of 8).
ZBAR_FX_INLINE U64 shr64_bytes(U64 v, uint8_t n) {
  // By its bits (4, 2, 1 bytes), not a switch: avr-gcc makes a jump table of that, whose
  // indirect jump (__tablejump2__) costs about as much as the moves.
  if (n & 4u) v = U64{0u, v.hi};
  if (n & 2u) v = U64{v.hi >> 16, (v.lo >> 16) | (v.hi << 16)};
  if (n & 1u) v = U64{v.hi >> 8, (v.lo >> 8) | (v.hi << 24)};
  return v;
}

// v / 2^s truncated; s in [0, 63]: whole bytes by register moves, then at most seven
// one-bit steps of all 64 bits (three 32-bit shifts with a bit loop each before).
ZBAR_FX_INLINE U64 shr64(U64 v, uint8_t s) {
  U64 t = shr64_bytes(v, uint8_t(s >> 3));
  for (uint8_t r = uint8_t(s & 7u); r != 0u; --r) t = shr64_1(t);
  return t;
}

// round(v / 2^s), half up on the magnitude (so half away from zero once the sign is put
// back); s in [0, 62], v < 2^62. The exporter's factors have s = 1 (mod 8): their first
// shift is by whole bytes.
ZBAR_FX_INLINE U64 round_shr64(U64 v, uint8_t s) {
  if (s == 0u) return v;
  const uint8_t s1 = uint8_t(s - 1u);
  const U64 t = (s1 & 7u) == 0u ? shr64_bytes(v, uint8_t(s1 >> 3)) : shr64(v, s1);  // the rounding bit lowest
  U64 r = shr64_1(t);
  if (t.lo & 1u) r = add_u64(r, U64{0u, 1u});
  return r;
}

#if defined(__AVR__)
// |v| as uint32 in one block: the sign bit tested, then ~v + 1 (COM, SEC, ADC of the zero
// register: any register pair, no upper registers needed for SBCI).
ZBAR_FX_INLINE uint32_t magnitude(int32_t v) {
  uint32_t m = uint32_t(v);
  __asm__(
      "sbrs %D[m], 7\n\t"
      "rjmp 1f\n\t"
      "com  %A[m]\n\t"
      "com  %B[m]\n\t"
      "com  %C[m]\n\t"
      "com  %D[m]\n\t"
      "sec\n\t"
      "adc  %A[m], __zero_reg__\n\t"
      "adc  %B[m], __zero_reg__\n\t"
      "adc  %C[m], __zero_reg__\n\t"
      "adc  %D[m], __zero_reg__\n"
      "1:"
      : [m] "+r"(m));
  return m;
}
#else
ZBAR_FX_INLINE uint32_t magnitude(int32_t v) { return v < 0 ? 0u - uint32_t(v) : uint32_t(v); }
#endif

// The signed value -mag (negative) or mag, saturated to int32.
ZBAR_FX_INLINE int32_t signed_saturated(U64 mag, bool negative, Saturation& sat) {
  const uint32_t limit = negative ? uint32_t(1) << 31 : uint32_t(kInt32Max);
  if (mag.hi != 0u || mag.lo > limit) {
    sat.hit = true;
    return negative ? kInt32Min : kInt32Max;
  }
  return negative ? int32_t(0u - mag.lo) : int32_t(mag.lo);
}

// The exporter's s = 8 n + 1 from t = p >> 8 n: round(p / 2^s) = (t >> 1) + (t & 1) -- the
// value of round_shr64 and signed_saturated, on 32 bits: t >= 2^32 rounds to at least 2^31,
// which saturates but for t = 2^32 exactly with a negative sign (-2^31 fits).
ZBAR_FX_INLINE int32_t scale_bytes_shifted(U64 t, bool negative, Saturation& sat) {
  if (t.hi == 0u) {
    const uint32_t r = (t.lo >> 1) + (t.lo & 1u);  // <= 2^31
    if (negative) return int32_t(0u - r);
    if (r <= uint32_t(kInt32Max)) return int32_t(r);
  } else if (negative && t.hi == 1u && t.lo == 0u) {
    return kInt32Min;
  }
  sat.hit = true;
  return negative ? kInt32Min : kInt32Max;
}

// round(p / 2^s) with the sign put back, saturated: scale's second half, p = |x m|.
ZBAR_FX_INLINE int32_t scale_product(U64 p, bool negative, const Scale& k, Saturation& sat) {
  // The exporter's factors have s = 25, 33 or 41 (n = 3, 4, 5): their byte shifts as fixed
  // register moves, not three bit tests of n.
  if (k.s == 33u) return scale_bytes_shifted(U64{0u, p.hi}, negative, sat);
  if (k.s == 25u) return scale_bytes_shifted(U64{p.hi >> 24, (p.lo >> 24) | (p.hi << 8)}, negative, sat);
  if (k.s == 41u) return scale_bytes_shifted(U64{0u, p.hi >> 8}, negative, sat);
  // The other s = 8 n + 1 the same way: t = p >> 8 n by whole bytes.
  if ((k.s & 7u) == 1u) return scale_bytes_shifted(shr64_bytes(p, uint8_t(k.s >> 3)), negative, sat);
  return signed_saturated(round_shr64(p, k.s), negative, sat);
}
// round(x * k.m / 2^k.s), half away from zero, saturated: |x * m| < 2^62 is exact in U64.
// (Before U64 this was an int64_t product and shift: 31.8k cycles per static update on the
// AVR, of which the 64-bit library calls were about two thirds.)
ZBAR_FX_INLINE int32_t scale(int32_t x, const Scale& k, Saturation& sat) {
  return scale_product(mul_u32(magnitude(x), magnitude(k.m)), (x < 0) != (k.m < 0), k, sat);
}
// scale(x, k) for |x| < 2^16 (a Q12 network output): a 32 x 16 product, the same bits.
ZBAR_FX_INLINE int32_t scale_small(int32_t x, const Scale& k, Saturation& sat) {
  return scale_product(mul_u32_u16(magnitude(k.m), uint16_t(magnitude(x))), (x < 0) != (k.m < 0), k, sat);
}

// round((a * b + c * d) / 2^s), half away from zero, saturated to int32; |a b + c d| < 2^62.
inline int32_t dot2_shifted(int32_t a, int32_t b, int32_t c, int32_t d, uint8_t s, Saturation& sat) {
  const bool n1 = (a < 0) != (b < 0), n2 = (c < 0) != (d < 0);
  const U64 p1 = mul_u32(magnitude(a), magnitude(b)), p2 = mul_u32(magnitude(c), magnitude(d));
  U64 sum;
  bool negative;
  if (n1 == n2) {
    sum = add_u64(p1, p2);
    negative = n1;
  } else if (less_u64(p1, p2)) {
    sum = sub_u64(p2, p1);
    negative = n2;
  } else {
    sum = sub_u64(p1, p2);
    negative = n1;
  }
  return signed_saturated(round_shr64(sum, s), negative, sat);
}

#if defined(__AVR__)
// a + b and a - b with the overflow read from the V flag of the last ADC / SBC (one block;
// the builtins compared the operands' and the result's signs).
ZBAR_FX_INLINE int32_t add_sat(int32_t a, int32_t b, Saturation& sat) {
  uint32_t r = uint32_t(a);
  uint8_t o;
  __asm__(
      "clr  %[o]\n\t"
      "add  %A[r], %A[b]\n\t"
      "adc  %B[r], %B[b]\n\t"
      "adc  %C[r], %C[b]\n\t"
      "adc  %D[r], %D[b]\n\t"
      "brvc 1f\n\t"
      "inc  %[o]\n"
      "1:"
      : [r] "+r"(r), [o] "=&r"(o)
      : [b] "r"(b));
  if (o != 0u) {
    sat.hit = true;
    return b > 0 ? kInt32Max : kInt32Min;
  }
  return int32_t(r);
}
ZBAR_FX_INLINE int32_t sub_sat(int32_t a, int32_t b, Saturation& sat) {
  uint32_t r = uint32_t(a);
  uint8_t o;
  __asm__(
      "clr  %[o]\n\t"
      "sub  %A[r], %A[b]\n\t"
      "sbc  %B[r], %B[b]\n\t"
      "sbc  %C[r], %C[b]\n\t"
      "sbc  %D[r], %D[b]\n\t"
      "brvc 1f\n\t"
      "inc  %[o]\n"
      "1:"
      : [r] "+r"(r), [o] "=&r"(o)
      : [b] "r"(b));
  if (o != 0u) {
    sat.hit = true;
    return b < 0 ? kInt32Max : kInt32Min;
  }
  return int32_t(r);
}
#else
ZBAR_FX_INLINE int32_t add_sat(int32_t a, int32_t b, Saturation& sat) {
  int32_t r;
  if (__builtin_add_overflow(a, b, &r)) {
    sat.hit = true;
    return b > 0 ? kInt32Max : kInt32Min;
  }
  return r;
}
ZBAR_FX_INLINE int32_t sub_sat(int32_t a, int32_t b, Saturation& sat) {
  int32_t r;
  if (__builtin_sub_overflow(a, b, &r)) {
    sat.hit = true;
    return b < 0 ? kInt32Max : kInt32Min;
  }
  return r;
}
#endif

ZBAR_FX_INLINE int32_t apply(int32_t x, const Affine& a, Saturation& sat) { return add_sat(a.offset, scale(x, a.k, sat), sat); }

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

// `steps` >= 1 steps of restoring long division: r = 2 r + (the next bit of `low`, highest
// first: low <<= 1), q = 2 q + (r >= d), r -= d if so; r < d < 2^31 throughout, q may not
// overflow (the caller's bound). On the AVR one asm loop, the quotient bit shifted in inverted
// (the compare's carry is r < d) into ~q; steps_low0 for low = 0.
#if defined(__AVR__)
ZBAR_FX_INLINE void division_steps(uint32_t& q, uint32_t& r, uint32_t d, uint32_t low, uint8_t steps) {
  uint32_t nq = ~q;
  __asm__(
      "1:\n\t"
      "lsl  %A[low]\n\trol  %B[low]\n\trol  %C[low]\n\trol  %D[low]\n\t"
      "rol  %A[r]\n\trol  %B[r]\n\trol  %C[r]\n\trol  %D[r]\n\t"
      "cp   %A[r], %A[d]\n\tcpc  %B[r], %B[d]\n\tcpc  %C[r], %C[d]\n\tcpc  %D[r], %D[d]\n\t"
      "brcs 2f\n\t"
      "sub  %A[r], %A[d]\n\tsbc  %B[r], %B[d]\n\tsbc  %C[r], %C[d]\n\tsbc  %D[r], %D[d]\n"
      "2:\n\t"
      "rol  %A[q]\n\trol  %B[q]\n\trol  %C[q]\n\trol  %D[q]\n\t"
      "dec  %[n]\n\t"
      "brne 1b"
      : [q] "+r"(nq), [r] "+r"(r), [low] "+r"(low), [n] "+r"(steps)
      : [d] "r"(d));
  q = ~nq;
}
ZBAR_FX_INLINE void division_steps_low0(uint32_t& q, uint32_t& r, uint32_t d, uint8_t steps) {
  uint32_t nq = ~q;
  __asm__(
      "1:\n\t"
      "lsl  %A[r]\n\trol  %B[r]\n\trol  %C[r]\n\trol  %D[r]\n\t"
      "cp   %A[r], %A[d]\n\tcpc  %B[r], %B[d]\n\tcpc  %C[r], %C[d]\n\tcpc  %D[r], %D[d]\n\t"
      "brcs 2f\n\t"
      "sub  %A[r], %A[d]\n\tsbc  %B[r], %B[d]\n\tsbc  %C[r], %C[d]\n\tsbc  %D[r], %D[d]\n"
      "2:\n\t"
      "rol  %A[q]\n\trol  %B[q]\n\trol  %C[q]\n\trol  %D[q]\n\t"
      "dec  %[n]\n\t"
      "brne 1b"
      : [q] "+r"(nq), [r] "+r"(r), [n] "+r"(steps)
      : [d] "r"(d));
  q = ~nq;
}
#else
inline void division_steps(uint32_t& q, uint32_t& r, uint32_t d, uint32_t low, uint8_t steps) {
  for (; steps != 0u; --steps) {
    r = (r << 1) | (low >> 31);
    low <<= 1;
    q <<= 1;
    if (r >= d) {
      r -= d;
      q |= 1u;
    }
  }
}
inline void division_steps_low0(uint32_t& q, uint32_t& r, uint32_t d, uint8_t steps) {
  division_steps(q, r, d, 0u, steps);
}
#endif

// round(num * 2^s / den), half away from zero; den > 0, s <= 30: restoring long division,
// no 64-bit division. Saturated (flagged) where the rounded quotient is outside int32.
inline int32_t divide_shifted(int32_t num, int32_t den, uint8_t s, Saturation& sat) {
  const bool negative = num < 0;
  const uint32_t n = negative ? 0u - uint32_t(num) : uint32_t(num);
  const uint32_t d = uint32_t(den);
  // The integer part is 0 or 1 for every payload below 2 x 4096 kg (kg Q4 over m/s^2 Q16):
  // those by one comparison each, then s steps. d < 2^31, so 2 d fits. After i of the s steps
  // q = floor(n 2^i / d) < 2^(i + 1): no step can overflow (s <= 30).
  uint32_t q, r;
  if (n < d) {
    q = 0u;
    r = n;
    if (s != 0u) division_steps_low0(q, r, d, s);
  } else if (n - d < d) {
    q = 1u;
    r = n - d;
    if (s != 0u) division_steps_low0(q, r, d, s);
  } else if (s == 0u) {
    q = n / d;
    r = n % d;
  } else {
    // floor(n 2^s / d) >= 2^32 (n >= d 2^(32 - s)) saturates: at once, without the quotient
    // (the rails' updates). Else the quotient fits 32 bits and r = n >> (32 - s) < d: 32 steps
    // bring down n's low 32 - s bits, then s zeros (instead of the library's 32-bit division
    // and s steps more).
    if (shr32(n, uint8_t(32u - s)) >= d) {
      sat.hit = true;
      return negative ? kInt32Min : kInt32Max;
    }
    r = shr32(n, uint8_t(32u - s));
    q = 0u;
    division_steps(q, r, d, shl32(n, s), 32u);
  }
  if (r >= d - r) ++q;  // the remainder is at least half the divisor: round away from zero
  if (q > uint32_t(kInt32Max)) {
    if (negative && q == uint32_t(1) << 31) return kInt32Min;
    sat.hit = true;
    return negative ? kInt32Min : kInt32Max;
  }
  return negative ? -int32_t(q) : int32_t(q);
}

// Whether divide_shifted(num, den, 16, sat) saturates (sets sat.hit), without dividing: it
// does iff its rounded magnitude R = floor(n 2^16 / d + 1/2) reaches K = 2^31 (2^31 + 1 for
// a negative num, whose -2^31 fits), i.e. iff n 2^17 >= (2K - 1) d (exact on 64 bits; its
// loop's early exit implies R >= 2^32). For a quotient nobody reads: ~40 cycles on the AVR
// instead of the division's ~1,000.
ZBAR_FX_INLINE bool divide_shifted16_saturates(int32_t num, int32_t den) {
  const uint32_t n = magnitude(num), d = uint32_t(den);
  // n 2^17 by whole-byte moves and one bit.
  const U64 lhs{(uint32_t(uint16_t(n >> 16)) << 1) | uint32_t(uint16_t(n) >> 15), uint32_t(uint16_t(n << 1)) << 16};
  // (2^32 - 1) d = d 2^32 - d, or (2^32 + 1) d; d in (0, 2^31).
  const U64 rhs = num < 0 ? U64{d, d} : U64{d - 1u, 0u - d};
  return !less_u64(lhs, rhs);
}

// round(x * w / 2^15), half away from zero, saturated; w in [0, 2^16). scale() with the
// shift a constant: p / 2^15 rounded = 2 (p >> 16) + bit 15 + bit 14, taken by whole-byte
// moves (avr-gcc 5.4 makes a bit loop of any other 32-bit shift, even by a constant).
ZBAR_FX_INLINE int32_t mul_q15(int32_t x, uint16_t w, Saturation& sat) {
  const U64 p = mul_u32_u16(magnitude(x), w);  // < 2^48
  const uint32_t q16 = (p.hi << 16) | (p.lo >> 16);
  const uint8_t b = uint8_t(p.lo >> 8);
  return signed_saturated(U64{q16 >> 31, (q16 << 1) + uint32_t(b >> 7) + uint32_t((b >> 6) & 1u)}, x < 0, sat);
}

// First-order low-pass y += round(a * (x - y) / 2^15) with a in Q15 (0..32768 = 0..1).
ZBAR_FX_INLINE int32_t lowpass_reference(int32_t y, int32_t x, uint16_t a_q15, Saturation& sat) {
  return add_sat(y, mul_q15(sub_sat(x, y, sat), a_q15, sat), sat);
}
#if defined(__AVR__) && defined(__AVR_HAVE_MUL__)
// y + round(w (x - y) / 2^15), half away from zero, w in [0, 2^15], for x - y inside int32 and
// below 2^31 in magnitude: the value of add_sat(y, mul_q15(sub_sat(x, y), w)) whenever those
// cannot saturate (the result lies between y and x), in one block of about 85 cycles instead
// of about 250. |d| = |x - y| < 2^31 and w <= 2^15, so |d| w < 2^46 in six bytes (the lowest,
// which nothing else is added to, is never formed); round(|d| w / 2^15) half up is bytes 2..5
// of (|d| w + 2^14) << 1; y then moves by it towards x.
ZBAR_FX_INLINE int32_t towards_q15(int32_t y, int32_t x, uint16_t w) {
  int32_t d = x;
  uint8_t p1, p2, p3, p4, p5, z;
  __asm__(
      "sub  %A[d], %A[y]\n\t"
      "sbc  %B[d], %B[y]\n\t"
      "sbc  %C[d], %C[y]\n\t"
      "sbc  %D[d], %D[y]\n\t"
      "clt\n\t"
      "brpl 1f\n\t"  // x >= y
      "set\n\t"
      "com  %D[d]\n\t"
      "com  %C[d]\n\t"
      "com  %B[d]\n\t"
      "neg  %A[d]\n\t"
      "sbci %B[d], 0xFF\n\t"
      "sbci %C[d], 0xFF\n\t"
      "sbci %D[d], 0xFF\n"
      "1:\n\t"
      "mul  %A[d], %A[a]\n\t"  // offset 0: only its high byte is kept
      "mov  %[p1], r1\n\t"
      "mul  %B[d], %B[a]\n\t"  // offset 2
      "mov  %[p2], r0\n\t"
      "mov  %[p3], r1\n\t"
      "mul  %D[d], %B[a]\n\t"  // offset 4
      "mov  %[p4], r0\n\t"
      "mov  %[p5], r1\n\t"
      "clr  %[z]\n\t"
      "mul  %C[d], %A[a]\n\t"  // offset 2
      "add  %[p2], r0\n\t"
      "adc  %[p3], r1\n\t"
      "adc  %[p4], %[z]\n\t"
      "adc  %[p5], %[z]\n\t"
      "mul  %A[d], %B[a]\n\t"  // offset 1
      "add  %[p1], r0\n\t"
      "adc  %[p2], r1\n\t"
      "adc  %[p3], %[z]\n\t"
      "adc  %[p4], %[z]\n\t"
      "adc  %[p5], %[z]\n\t"
      "mul  %B[d], %A[a]\n\t"  // offset 1
      "add  %[p1], r0\n\t"
      "adc  %[p2], r1\n\t"
      "adc  %[p3], %[z]\n\t"
      "adc  %[p4], %[z]\n\t"
      "adc  %[p5], %[z]\n\t"
      "mul  %C[d], %B[a]\n\t"  // offset 3
      "add  %[p3], r0\n\t"
      "adc  %[p4], r1\n\t"
      "adc  %[p5], %[z]\n\t"
      "mul  %D[d], %A[a]\n\t"  // offset 3
      "add  %[p3], r0\n\t"
      "adc  %[p4], r1\n\t"
      "adc  %[p5], %[z]\n\t"
      "clr  __zero_reg__\n\t"
      "ldi  %A[d], 0x40\n\t"  // + 2^14
      "add  %[p1], %A[d]\n\t"
      "adc  %[p2], %[z]\n\t"
      "adc  %[p3], %[z]\n\t"
      "adc  %[p4], %[z]\n\t"
      "adc  %[p5], %[z]\n\t"
      "lsl  %[p1]\n\t"  // << 1: the result in p5..p2
      "rol  %[p2]\n\t"
      "rol  %[p3]\n\t"
      "rol  %[p4]\n\t"
      "rol  %[p5]\n\t"
      "brts 2f\n\t"
      "add  %A[y], %[p2]\n\t"
      "adc  %B[y], %[p3]\n\t"
      "adc  %C[y], %[p4]\n\t"
      "adc  %D[y], %[p5]\n\t"
      "rjmp 3f\n"
      "2:\n\t"
      "sub  %A[y], %[p2]\n\t"
      "sbc  %B[y], %[p3]\n\t"
      "sbc  %C[y], %[p4]\n\t"
      "sbc  %D[y], %[p5]\n"
      "3:"
      : [y] "+r"(y), [d] "+d"(d), [p1] "=&r"(p1), [p2] "=&r"(p2), [p3] "=&r"(p3), [p4] "=&r"(p4), [p5] "=&r"(p5),
        [z] "=&r"(z)
      : [a] "r"(w)
      : "r0");
  return y;
}
// The core's filter states lie in (-2^28, 2^28): codes Q16 are below 4096 x 2^16, a velocity
// (Q12 mm/s, of either sign) far inside, and a stage's output stays between its input and its
// last value. There |x - y| < 2^29 and nothing saturates: towards_q15. Elsewhere (never
// reached by the core's filters) the saturating reference. The test: both top bytes in
// 0xF0..0x0F, i.e. top byte + 0x10 (mod 256) below 0x20 for both.
// The saturating reference out of line: the cold path, not inlined at each call site.
__attribute__((noinline)) inline int32_t lowpass_cold(int32_t y, int32_t x, uint16_t a_q15, Saturation& sat) {
  return lowpass_reference(y, x, a_q15, sat);
}
ZBAR_FX_INLINE int32_t lowpass(int32_t y, int32_t x, uint16_t a_q15, Saturation& sat) {
  const uint8_t tx = uint8_t(uint8_t(uint32_t(x) >> 24) + 0x10u), ty = uint8_t(uint8_t(uint32_t(y) >> 24) + 0x10u);
  if (uint8_t(tx | ty) >= 0x20u) return lowpass_cold(y, x, a_q15, sat);
  return towards_q15(y, x, a_q15);
}
// A stage of the input low-pass of 12-bit codes Q16: its input and every state lie in
// [0, 4095 x 2^16] (a stage starts at its input and each step moves by round(w d / 2^15),
// w <= 2^15, at most |d|, towards it), so lowpass()'s range test always passes: towards_q15
// at once, the same value (nothing can saturate).
ZBAR_FX_INLINE int32_t lowpass_code(int32_t y, int32_t x, uint16_t a_q15, Saturation& sat) {
  (void)sat;
  return towards_q15(y, x, a_q15);
}
#else
ZBAR_FX_INLINE int32_t towards_q15(int32_t y, int32_t x, uint16_t w) {
  Saturation unused{false};
  return y + mul_q15(x - y, w, unused);
}
ZBAR_FX_INLINE int32_t lowpass(int32_t y, int32_t x, uint16_t a_q15, Saturation& sat) {
  return lowpass_reference(y, x, a_q15, sat);
}
// The host keeps the saturating reference (the same value inside the range).
ZBAR_FX_INLINE int32_t lowpass_code(int32_t y, int32_t x, uint16_t a_q15, Saturation& sat) {
  return lowpass_reference(y, x, a_q15, sat);
}
#endif

}  // namespace fxcore
}  // namespace zbar
