#pragma once
// The core's multi-stage input low-pass and its dynamic inverse (estimator/README.md step
// 5b), freestanding C++14 like the rest of the core.
//
// The dynamic inverse in closed form: with q = (boom, bucket cylinder lengths),
//   linkage_dyn = M_j(q) q''_j + C_jk(q) q'_j q'_k            (N)
//   payload_dyn = P_j(q) q''_j + Q_jk(q) q'_j q'_k            (m/s^2 per kg)
//   dynamic_kg  = (F - f . linkage_kg - linkage_dyn) / (f . payload_rate + payload_dyn)
// (zbar/kinematics/dynamics.hpp). The exporter tabulates M, C, P, Q over (boom, bucket)
// nodes of their own axes, with the filtered stroke codes' first and second differences
// folded in: a table entry is the coefficient times (mm per code)^n / dt^2, so the core
// multiplies the entries by code differences and never divides by dt.
//
// Q formats (estimator/firmware/README.md, "The dynamic inverse"):
//   d1_j = y_t - y_{t-1}, d2_j = d1_t - d1_{t-1}: filtered codes Q16 (per sample, per sample^2)
//   pair = round(d1_j d1_k / 2^26): code^2 Q6 (bb, bk, kk)
//   entries int16 q, value q 2^-dyn_exp[g], interpolated times 2^15 as the static table's
//   linkage_dyn N Q4 = round(sum M d2 / 2^(27 + e0)) + round(sum C pair / 2^(17 + e1))
//   payload_dyn m/s^2 Q16 = round(sum P d2 / 2^(15 + e2)) + round(sum Q pair / 2^(5 + e3))
// The terms are zero until two differences exist (the third update after a reset), as the
// double pipeline's accelerations are.

#include <stdint.h>

#include "zbar/estimator_core/fixed.hpp"
#include "zbar/estimator_core/params.hpp"
#include "zbar/estimator_core/table.hpp"

namespace zbar {
namespace fxcore {

constexpr uint8_t kDynEntries = 10;  // link_m[2], link_c[3], pay_m[2], pay_c[3] per node
constexpr uint8_t kPairShift = 26;   // d1 d1 (Q32 code^2) -> Q6
// Shifts of each group's sum to its result (N Q4 or m/s^2 Q16), less dyn_exp[g].
constexpr uint8_t kDynShiftBase[4] = {27, 17, 15, 5};

// The stages before the last of a multi-stage input low-pass: input_filter_order - 1
// sections y += a (x - y) in series, each fed by the one before.
struct InputStages {
  // Channel by channel, its stages next to each other: one pointer per channel, no 2-D index
  // per stage (on the AVR that indexing and its spills cost as much as the stage itself).
  int32_t s[kChannelCount][kMaxInputFilterOrder - 1];
  // x through the first order - 1 stages: the last stage's input. The first row sets every
  // stage to x (as the double pipeline).
  ZBAR_FX_INLINE int32_t feed(uint8_t j, int32_t x, bool first, uint8_t order, uint16_t a_q15, Saturation& sat) {
    int32_t* st = s[j];
    const uint8_t n = uint8_t(order - 1u);
    if (first) {
      for (uint8_t k = 0; k < n; ++k) st[k] = x;
      return x;
    }
    for (uint8_t k = 0; k < n; ++k) {
      x = lowpass_code(st[k], x, a_q15, sat);  // codes Q16: fixed.hpp
      st[k] = x;
    }
    return x;
  }
};

// sum of signed 32 x 32 products, exact, in two's complement on 64 bits: each product's
// magnitude is at most 2^30 2^31 (an entry times 2^15, a difference or pair), so a group of at
// most three stays below 2^63 in magnitude and its sign is the top bit. (The same value as a
// sum of positive and one of negative products, the same rounding of its magnitude.)
struct SignedSum {
  U64 v;
};
// a: an interpolated entry (up to 2^30); b: a code difference or pair, most often below 2^16
// (about one code per sample), then eight 8 x 8 products instead of sixteen (the same bits).
ZBAR_FX_INLINE U64 mul_small(uint32_t a, uint32_t b) {
  return (b >> 16) == 0u ? mul_u32_u16(a, uint16_t(b)) : mul_u32(a, b);
}
ZBAR_FX_INLINE void mac(SignedSum& acc, int32_t a, int32_t b) {
  const U64 p = mul_small(magnitude(a), magnitude(b));
  if ((a < 0) != (b < 0))
    acc.v = sub_u64(acc.v, p);  // modulo 2^64
  else
    acc.v = add_u64(acc.v, p);
}
// round(sum / 2^s), half away from zero, saturated to int32.
inline int32_t rounded(const SignedSum& acc, uint8_t s, Saturation& sat) {
  if (acc.v.hi >> 31) return signed_saturated(round_shr64(sub_u64(U64{0u, 0u}, acc.v), s), true, sat);
  return signed_saturated(round_shr64(acc.v, s), false, sat);
}

struct DynamicTrace {
  int32_t d1[2];      // filtered code differences Q16
  int32_t d2[2];
  int32_t pair[3];    // Q6
  int32_t cell[2];    // Q15 on the dynamic axes
  int32_t coef[kDynEntries];  // interpolated entries times 2^15
  int32_t link_q4;    // linkage_dyn, N Q4
  int32_t pay_q16;    // payload_dyn, m/s^2 Q16
  int32_t numerator_q4;
  int32_t denominator_q16;
};

template <class Mem>
class DynamicInverse {
 public:
  // Once per update with the filtered stroke codes (Q16), before compute().
  ZBAR_FX_INLINE void advance(int32_t boom_code, int32_t bucket_code, bool first, Saturation& sat) {
    if (first) rows_ = 0;
    const int32_t y[2] = {boom_code, bucket_code};
    for (uint8_t k = 0; k < 2; ++k) {
      const int32_t d1 = rows_ >= 1 ? sub_sat(y[k], last_[k], sat) : 0;
      t_.d2[k] = rows_ >= 2 ? sub_sat(d1, t_.d1[k], sat) : 0;
      t_.d1[k] = d1;
      last_[k] = y[k];
    }
    ready_ = rows_ >= 2;
    if (rows_ < 2) ++rows_;
  }

  // dynamic_kg Q4 from the static inverse's numerator F - f . linkage_kg (N Q4) and
  // denominator f . payload_rate (m/s^2 Q16) at the filtered lengths (mm Q16).
  int32_t compute(const Params& p, const Mem& mem, int32_t boom_mm_q16, int32_t bucket_mm_q16, int32_t numerator_q4,
                  int32_t denominator_q16, uint16_t& status, Saturation& sat) {
    t_.link_q4 = 0;
    t_.pay_q16 = 0;
    if (ready_) {
      const int32_t ub = cell(boom_mm_q16, p.dyn_boom_axis, sat);
      const int32_t uk = cell(bucket_mm_q16, p.dyn_bucket_axis, sat);
      t_.cell[0] = ub;
      t_.cell[1] = uk;
      const uint16_t nk = p.dyn_bucket_axis.nodes;
      const TableCell b = table_cell(ub, p.dyn_boom_axis.nodes), k = table_cell(uk, nk);
      const uint16_t ib = b.index, tb = b.weight, ik = k.index, tk = k.weight;
      const uint32_t stride = 2u * kDynEntries;
      const uint32_t c00 = p.dyn_offset + (uint32_t(ib) * nk + ik) * stride;
      bilinear_all(mem, c00, kDynEntries, 0, stride * nk, tk, tb, scratch_, t_.coef);
      const int32_t* d1 = t_.d1;
      const int32_t* d2 = t_.d2;
      t_.pair[0] = product(d1[0], d1[0], sat);
      t_.pair[1] = product(d1[0], d1[1], sat);
      t_.pair[2] = product(d1[1], d1[1], sat);
      // Groups: 0 link_m (coef 0, 1), 1 link_c (2..4), 2 pay_m (5, 6), 3 pay_c (7..9).
      int32_t part[4];
      for (uint8_t g = 0; g < 4; ++g) {
        SignedSum acc{{0u, 0u}};
        const bool masses = (g & 1u) == 0;
        const uint8_t first_entry = g == 0 ? 0 : g == 1 ? 2 : g == 2 ? 5 : 7;
        if (masses) {
          mac(acc, t_.coef[first_entry], d2[0]);
          mac(acc, t_.coef[first_entry + 1], d2[1]);
        } else {
          for (uint8_t i = 0; i < 3; ++i) mac(acc, t_.coef[first_entry + i], t_.pair[i]);
        }
        part[g] = rounded(acc, uint8_t(int(kDynShiftBase[g]) + p.dyn_exp[g]), sat);
      }
      t_.link_q4 = add_sat(part[0], part[1], sat);
      t_.pay_q16 = add_sat(part[2], part[3], sat);
    }
    t_.numerator_q4 = sub_sat(numerator_q4, t_.link_q4, sat);
    t_.denominator_q16 = add_sat(denominator_q16, t_.pay_q16, sat);
    if (t_.denominator_q16 <= (int32_t(1) << (kAccelFrac - 2))) {
      status |= kDynCannotLiftBit;
      return 0;
    }
    return divide_shifted(t_.numerator_q4, t_.denominator_q16, kAccelFrac, sat);
  }

  const DynamicTrace& trace() const { return t_; }

  // The status bit compute() sets when the dynamic denominator is at most 0.25 m/s^2
  // (estimator.hpp's kStatusCannotLift).
  static const uint16_t kDynCannotLiftBit = 0x0400;

 private:
  // round(d1_j d1_k / 2^26), saturated: round_shr64's value, floor(p / 2^26) + bit 25, with
  // the shift as three whole bytes and two single bits (its 7-bit part is a loop on the AVR).
  static ZBAR_FX_INLINE int32_t product(int32_t a, int32_t b, Saturation& sat) {
    static_assert(kPairShift == 26, "the pair's shift below is 24 + 2");
    const U64 t = shr64_bytes(mul_small(magnitude(a), magnitude(b)), 3);  // p >> 24, below 2^38
    const U64 q{t.hi >> 2, (t.lo >> 2) | (uint32_t(uint8_t(uint8_t(t.hi) << 6)) << 24)};
    return signed_saturated(add_u64(q, U64{0u, (t.lo >> 1) & 1u}), (a < 0) != (b < 0), sat);
  }
  // Table coordinate (Q15 cells), held inside the table (the static table's edge bits report it).
  static int32_t cell(int32_t length_q16, const Axis& axis, Saturation& sat) {
    bool clamped;
    return table_coordinate(length_q16, axis, clamped, sat);
  }
  DynamicTrace t_{};
  int16_t scratch_[4 * kDynEntries] = {};  // the cell's four nodes' entries (bilinear_all)
  int32_t last_[2] = {};
  uint8_t rows_ = 0;
  bool ready_ = false;
};

// Whether a parameter set's dynamic part is one the core handles (load time).
template <class Mem>
bool dynamic_layout_ok(const Params& p, uint32_t body_end) {
  const Axis* axes[2] = {&p.dyn_boom_axis, &p.dyn_bucket_axis};
  for (int i = 0; i < 2; ++i)
    if (axes[i]->nodes < 2 || axes[i]->nodes > 256 || axes[i]->inv_step.s > 62) return false;
  for (int g = 0; g < 4; ++g) {
    const int s = int(kDynShiftBase[g]) + int(p.dyn_exp[g]);
    if (s < 0 || s > 62) return false;
  }
  const uint32_t bytes = uint32_t(p.dyn_boom_axis.nodes) * p.dyn_bucket_axis.nodes * (2u * kDynEntries);
  return p.dyn_offset >= p.header_bytes && p.dyn_offset <= body_end && body_end - p.dyn_offset >= bytes;
}

}  // namespace fxcore
}  // namespace zbar
