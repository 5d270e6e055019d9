// The bilinear tables of the parameter set (the static inverse's, eq1's and the dynamic
// inverse's), read the same way by every method: a length to a Q15 table coordinate held
// inside the table, the coordinate split into a cell and its weight, one entry bilinearly.
// Freestanding like the rest of the core.
#pragma once

#include <stdint.h>

#include "zbar/estimator_core/fixed.hpp"
#include "zbar/estimator_core/params.hpp"

namespace zbar {
namespace fxcore {

// Table coordinate of one length (mm Q16) in Q15 cells, held within [0, nodes - 1];
// `clamped` says whether it had to be held (the static table reports it in the status).
ZBAR_FX_INLINE int32_t table_coordinate(int32_t length_q16, const Axis& axis, bool& clamped, Saturation& sat) {
  const int32_t u = scale(sub_sat(length_q16, axis.origin, sat), axis.inv_step, sat);
  clamped = false;
  // (nodes - 1) << kCellFrac as a 16-bit move and one shift (a product by 2^15 or a shift by 15
  // is a loop of 15 one-bit steps on the AVR); nodes <= 256.
  const int32_t top = int32_t((uint32_t(uint16_t(axis.nodes - 1u)) << 16) >> 1);
  return clamp32(u, 0, top, clamped);
}

// A coordinate's cell and weight: index = u >> 15 and weight = u - (index << 15) in
// [0, 32768], by whole-byte moves and one bit (u < 2^23; a 15-bit shift of 32 bits is a loop
// of 15 single-bit steps on the AVR); the last node is the previous cell at weight 1.
struct TableCell {
  uint16_t index;
  uint16_t weight;
};
ZBAR_FX_INLINE TableCell table_cell(int32_t u, uint16_t nodes) {
  static_assert(kCellFrac == 15, "the cell index below is u >> 15");
  TableCell c{uint16_t((uint16_t(uint32_t(u) >> 16) << 1) | (uint8_t(uint32_t(u) >> 8) >> 7)),
              uint16_t(uint16_t(u) & 0x7FFFu)};
  if (c.index > nodes - 2) {
    c.index = uint16_t(nodes - 2);
    c.weight = 32768u;
  }
  return c;
}

// q0 (2^15 - t) + q1 t, t in [0, 2^15], exactly, as q0 2^15 + (q1 - q0) t: one unsigned
// 16 x 16 -> 32 product (|q1 - q0| <= 65535, the product below 2^31) instead of two.
#if defined(__AVR__) && defined(__AVR_HAVE_MUL__)
// On the AVR in one block: d = q1 - q0 (its sign from S = N xor V: 17 bits), |d| < 2^16 in
// its two bytes, four 8 x 8 products, q0 2^15 by byte moves and one shift, then +- the product.
ZBAR_FX_INLINE int32_t lerp_q15(int16_t q0, int16_t q1, uint16_t t) {
  int16_t d = q1;
  int32_t r;
  uint8_t z;
  __asm__(
      "sub  %A[d], %A[q0]\n\t"
      "sbc  %B[d], %B[q0]\n\t"
      "clt\n\t"
      "brge 1f\n\t"
      "set\n\t"
      "com  %B[d]\n\t"
      "neg  %A[d]\n\t"
      "sbci %B[d], 0xFF\n"
      "1:\n\t"
      "clr  %[z]\n\t"
      "mov  %D[r], %B[q0]\n\t"  // q0 2^16 >> 1
      "mov  %C[r], %A[q0]\n\t"
      "clr  %B[r]\n\t"
      "clr  %A[r]\n\t"
      "asr  %D[r]\n\t"
      "ror  %C[r]\n\t"
      "ror  %B[r]\n\t"
      "brts 2f\n\t"
      "mul  %A[d], %A[t]\n\t"
      "add  %A[r], r0\n\t"
      "adc  %B[r], r1\n\t"
      "adc  %C[r], %[z]\n\t"
      "adc  %D[r], %[z]\n\t"
      "mul  %B[d], %B[t]\n\t"
      "add  %C[r], r0\n\t"
      "adc  %D[r], r1\n\t"
      "mul  %A[d], %B[t]\n\t"
      "add  %B[r], r0\n\t"
      "adc  %C[r], r1\n\t"
      "adc  %D[r], %[z]\n\t"
      "mul  %B[d], %A[t]\n\t"
      "add  %B[r], r0\n\t"
      "adc  %C[r], r1\n\t"
      "adc  %D[r], %[z]\n\t"
      "rjmp 3f\n"
      "2:\n\t"
      "mul  %A[d], %A[t]\n\t"
      "sub  %A[r], r0\n\t"
      "sbc  %B[r], r1\n\t"
      "sbc  %C[r], %[z]\n\t"
      "sbc  %D[r], %[z]\n\t"
      "mul  %B[d], %B[t]\n\t"
      "sub  %C[r], r0\n\t"
      "sbc  %D[r], r1\n\t"
      "mul  %A[d], %B[t]\n\t"
      "sub  %B[r], r0\n\t"
      "sbc  %C[r], r1\n\t"
      "sbc  %D[r], %[z]\n\t"
      "mul  %B[d], %A[t]\n\t"
      "sub  %B[r], r0\n\t"
      "sbc  %C[r], r1\n\t"
      "sbc  %D[r], %[z]\n"
      "3:\n\t"
      "clr  __zero_reg__"
      : [r] "=&r"(r), [d] "+d"(d), [z] "=&r"(z)
      : [q0] "r"(q0), [t] "r"(t)
      : "r0");
  return r;
}
#else
ZBAR_FX_INLINE int32_t lerp_q15(int16_t q0, int16_t q1, uint16_t t) {
  const int32_t d = int32_t(q1) - int32_t(q0);
  const uint32_t p = mul16(uint16_t(d < 0 ? -d : d), t);
  const int32_t base = int32_t(uint32_t(uint16_t(q0)) << 16) >> 1;  // q0 2^15 by byte moves
  return d < 0 ? base - int32_t(p) : base + int32_t(p);
}
#endif

// One table quantity at the cell: entries q (int16) at `at` (node ib, ik), `next` bytes to
// node (ib, ik + 1), `row` bytes to (ib + 1, ik); weights tk, tb in [0, 2^15]. Returns the
// bilinear value times 2^15: |q| <= 32767 so each first-direction lerp is below 2^30
// (exact in int32), then a0 + round((a1 - a0) tb / 2^15).
template <class Mem>
ZBAR_FX_INLINE int32_t bilinear(const Mem& mem, uint32_t at, uint32_t next, uint32_t row, uint16_t tk, uint16_t tb, Saturation& sat) {
  const int32_t a0 = lerp_q15(read_i16(mem, at), read_i16(mem, at + next), tk);
  const int32_t a1 = lerp_q15(read_i16(mem, at + row), read_i16(mem, at + row + next), tk);
  (void)sat;  // |a1 - a0| < 2^31 and the result lies between a0 and a1: nothing saturates
  return towards_q15(a0, a1, tb);
}

// Every quantity q in [first, n) of a table with n int16 quantities per node (node (ib, ik)
// at `at`, (ib, ik + 1) 2n bytes on, (ib + 1, ik) `row` bytes on), bilinearly as bilinear()
// (the same bits): the two pairs of neighbouring nodes are read in two runs of 2n words
// (read_words) into `scratch` (4n entries) instead of four reads, each with its own offset,
// per quantity. out[q] is quantity q's value times 2^15; n <= 32.
template <class Mem>
ZBAR_FX_INLINE void bilinear_all(const Mem& mem, uint32_t at, uint8_t n, uint8_t first, uint32_t row, uint16_t tk,
                                 uint16_t tb, int16_t* scratch, int32_t* out) {
  const uint8_t n2 = uint8_t(2u * n);
  read_words(mem, at, scratch, n2);
  read_words(mem, at + row, scratch + n2, n2);
  for (uint8_t q = first; q < n; ++q) {
    const int16_t* e = scratch + q;
    const int32_t a0 = lerp_q15(e[0], e[n], tk);
    const int32_t a1 = lerp_q15(e[n2], e[n2 + n], tk);
    out[q] = towards_q15(a0, a1, tb);
  }
}

}  // namespace fxcore
}  // namespace zbar
