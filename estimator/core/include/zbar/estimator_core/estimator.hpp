#pragma once
// The fixed-point online payload estimator: one update per log row, causal, the pipeline of
// estimator/README.md computed in the Q formats of params.hpp. Freestanding C++14; the same
// source runs on the host (tests, `zbar firmware-run --host`) and on the ATmega2560.
//
// Mem is the parameter set's byte source: `uint8_t byte(uint32_t offset) const`. The host
// passes a RAM buffer; the firmware a far-flash reader. Nothing is allocated.

#include <stdint.h>

#include "zbar/estimator_core/dynamic.hpp"
#include "zbar/estimator_core/fixed.hpp"
#include "zbar/estimator_core/params.hpp"

namespace zbar {
namespace fxcore {

// Status bits of one update. A set bit never hides: the estimate is still the pipeline's
// value with the saturated quantity held at its limit.
enum StatusBit : uint16_t {
  kStatusRailMask = 0x00FF,           // bit j: channel j's code at 0 or 4095 (transducer at its end)
  kStatusBoomOutsideTable = 0x0100,   // boom length outside the table: held at its edge
  kStatusBucketOutsideTable = 0x0200,
  kStatusCannotLift = 0x0400,         // f . payload_rate <= 0.25 m/s^2: static_kg set to 0
  kStatusSaturated = 0x0800,          // an intermediate reached the int32 limit (held there)
  kStatusFeatureClamped = 0x1000,     // a network input beyond [-1, 1] of its training range
  kStatusHeld = 0x2000,               // the weighing window: the estimate is the held one, not this row's
  kStatusNoParams = 0x8000,           // no valid parameter set: no estimate
};

struct Estimate {
  int32_t payload_kg;
  uint16_t status;
};

// Everything one update computes, kept for tests and for the no-overflow argument.
struct Trace {
  int32_t filtered_code[kChannelCount];  // Q16
  int32_t engineering[kChannelCount];    // kPa Q8, mm Q16, m/s^2 Q16 (0: a channel the method does not read)
  int32_t velocity[2];                   // mm/s Q12, filtered
  int32_t force_q4;
  int32_t cell[2];                       // Q15
  int32_t coef[4];                       // table value q * 2^15: Lx, Ly, Rx, Ry
  int32_t numerator_q4;
  int32_t denominator_q16;
  int32_t static_q4;
  int32_t eq1_coef[2];                   // eq1 table value q * 2^15: rate, bias
  int32_t eq1_q4;                        // 0 unless the method or a feature reads eq1_kg
  int32_t network_q4;
  int32_t payload_q4;
  int32_t dynamic_q4;                    // 0 unless the method or a feature reads dynamic_kg
};

template <class Mem>
class Estimator {
 public:
  // Parses and checks the parameter set; false (and every update reports kStatusNoParams)
  // when it is not a valid one. The estimator keeps a pointer to mem and reads the set through
  // it at every update, so mem must outlive it; a temporary is refused at compile time.
  LoadStatus load(const Mem&& mem) = delete;
  LoadStatus load(const Mem& mem) {
    mem_ = &mem;
    valid_ = false;
    first_ = true;
    FieldReader<Mem> r{mem, 0};
    visit_header(r, p_);
    if (p_.magic != kParamsMagic) return kLoadBadMagic;
    if (p_.version != kParamsVersion) return kLoadBadVersion;
    SizeCounter sc;
    visit_header(sc, p_);
    if (p_.header_bytes != sc.bytes || p_.total_bytes < uint32_t(p_.header_bytes) + 4u ||
        p_.total_bytes > kMaxParamsBytes)  // a corrupt size would have the CRC run over 4 GiB
      return kLoadBadSize;
    const uint32_t body_end = p_.total_bytes - 4u;
    if (uint32_t(read_i32(mem, body_end)) != crc32(mem, body_end)) return kLoadBadChecksum;
    if (!layout_ok(body_end)) return kLoadBadLayout;
    used_channels_ = used_channels();
    uses_eq1_ = p_.method == kMethodEq1;
    uses_static_ = p_.method == kMethodStatic || p_.method == kMethodResidual;
    used_velocities_ = 0;
    if (p_.method == kMethodNetwork || p_.method == kMethodResidual || p_.method == kMethodDynamicResidual)
      for (uint8_t i = 0; i < p_.feature_count; ++i) {
        if (p_.feature_id[i] == kFeatEq1) uses_eq1_ = true;
        if (p_.feature_id[i] == kFeatStatic) uses_static_ = true;
        if (p_.feature_id[i] == kFeatBoomVel) used_velocities_ |= 1u;
        if (p_.feature_id[i] == kFeatBucketVel) used_velocities_ |= 2u;
      }
    uses_dynamic_ = uses_dynamic();
    if (p_.hold_velocity_q12 > 0) used_velocities_ |= 2u;  // the weighing window reads the bucket's
    hold_reset();
    // Where each network feature is read from (feature_value's switch once, not per update).
    for (uint8_t i = 0; i < uint8_t(kMaxFeatures); ++i) feature_at_[i] = feature_source(p_.feature_id[i]);
    // static_kg itself (its division) only where the method or a feature reads it.
    reads_static_kg_ = uses_static_;
    // The dynamic inverse starts from the static numerator F - f . linkage_kg.
    if (uses_dynamic_) uses_static_ = true;
    eq1_bias_factor_ = int32_t(uint32_t(1) << (uint8_t(4 + p_.eq1_rate_exp - p_.eq1_bias_exp) & 31u));
    // The tanh table in RAM (514 bytes): each neuron reads two entries, and an indexed RAM
    // load is a fraction of a far-flash read with its 32-bit offset.
    if (p_.method == kMethodNetwork || p_.method == kMethodResidual || p_.method == kMethodDynamicResidual)
      for (uint16_t k = 0; k < uint16_t(kTanhEntries); ++k) tanh_[k] = read_i16(mem, p_.tanh_offset + 2u * k);
    valid_ = true;
    return kLoadOk;
  }

  void reset() {
    first_ = true;
    hold_reset();
  }
  const Params& params() const { return p_; }
  const Trace& trace() const { return t_; }
  const DynamicTrace& dynamic_trace() const { return dyn_.trace(); }

  // codes: the eight 12-bit conversions in Channel order.
  Estimate update(const uint16_t* codes) {
    Estimate e{0, 0};
    if (!valid_) {
      e.status = kStatusNoParams;
      return e;
    }
    Saturation sat{false};
    uint16_t status = 0;
    // A gain of 1 (32768: no input filter) is y = x exactly, without the product.
    const bool filtered = !first_ && p_.input_a_q15 != 32768u;
    // Bit 0 of `used` is channel j's bit of used_channels_ (one shift per channel: a shift by j
    // is a loop of j steps on the AVR).
    uint8_t used = used_channels_;
    for (uint8_t j = 0; j < kChannelCount; ++j, used = uint8_t(used >> 1)) {
      uint16_t c = codes[j];
      if (c >= uint16_t(kAdcMax)) {
        c = uint16_t(kAdcMax);
        status |= uint16_t(1u << j);
      } else if (c == 0) {
        status |= uint16_t(1u << j);
      }
      // Only the channels this method reads are filtered and converted (the others stay 0
      // in the trace; their rail bits are reported all the same).
      if (!(used & 1u)) {
        t_.filtered_code[j] = t_.engineering[j] = 0;
        continue;
      }
      const int32_t x = int32_t(c) << kCodeFrac;
      // The earlier stages of a multi-stage low-pass (dynamic.hpp).
      const int32_t in =
          p_.input_filter_order > 1 ? stages_.feed(j, x, first_, p_.input_filter_order, p_.input_a_q15, sat) : x;
      y_[j] = filtered ? lowpass_code(y_[j], in, p_.input_a_q15, sat) : x;  // codes Q16: fixed.hpp
      t_.filtered_code[j] = y_[j];
      t_.engineering[j] = filtered ? apply(y_[j], p_.channel[j], sat) : apply_code(c, p_.channel[j], sat);
    }
    const int32_t* eng = t_.engineering;
    if (uses_dynamic_) dyn_.advance(y_[kBoomPos], y_[kBucketPos], first_, sat);

    // Cylinder velocities from the filtered lengths, then their own low-pass; only those a
    // network reads (0 in the trace otherwise: no method's output depends on them).
    for (uint8_t k = 0; k < 2; ++k) {
      const int32_t length = eng[kBoomPos + k];
      if (!((used_velocities_ >> k) & 1u)) {
        t_.velocity[k] = v_[k] = 0;
      } else if (first_) {
        v_[k] = 0;
      } else {
        const int32_t d = scale(sub_sat(length, last_length_[k], sat), p_.inv_dt, sat);
        v_[k] = p_.velocity_a_q15 == 32768u ? d : lowpass(v_[k], d, p_.velocity_a_q15, sat);
      }
      last_length_[k] = length;
      t_.velocity[k] = v_[k];
    }
    first_ = false;
    if (p_.hold_velocity_q12 > 0) hold_tick();

    int32_t force = sub_sat(scale(eng[kBoomHead], p_.head_force, sat), scale(eng[kBoomRod], p_.rod_force, sat), sat);
    // Less the tare, over the span's gain (params.hpp): every method's force, as in the double
    // pipeline's step 4; a set without them skips both.
    if (p_.boom_force_offset_q4 != 0) force = sub_sat(force, p_.boom_force_offset_q4, sat);
    if (p_.boom_force_inv_gain.m != 0) force = scale(force, p_.boom_force_inv_gain, sat);
    t_.force_q4 = force;
    static_estimate(eng, status, sat);
    const bool dynamic_method = p_.method == kMethodDynamic || p_.method == kMethodDynamicResidual;
    t_.dynamic_q4 = 0;
    if (uses_dynamic_) {
      // A dynamic method's status says whether its own denominator can lift.
      if (dynamic_method) status = uint16_t(status & ~uint16_t(kStatusCannotLift));
      t_.dynamic_q4 = dyn_.compute(p_, *mem_, eng[kBoomPos], eng[kBucketPos], t_.numerator_q4, t_.denominator_q16,
                                   status, sat);
    }

    int32_t kg_q4 = p_.method == kMethodEq1 ? t_.eq1_q4 : dynamic_method ? t_.dynamic_q4 : t_.static_q4;
    t_.network_q4 = 0;
    if (p_.method == kMethodNetwork || p_.method == kMethodResidual || p_.method == kMethodDynamicResidual) {
      t_.network_q4 = network(eng, status, sat);
      kg_q4 = p_.method == kMethodNetwork ? t_.network_q4 : add_sat(kg_q4, t_.network_q4, sat);
    }
    t_.payload_q4 = kg_q4;
    if (sat.hit) status |= kStatusSaturated;
    e.payload_kg = round_shift32(kg_q4, kMassFrac);
    if (p_.hold_velocity_q12 > 0) e.payload_kg = hold(e.payload_kg, status);
    e.status = status;
    return e;
  }

 private:
  // The weighing window, as the double pipeline's apply_bucket_hold (estimator/README.md).
  // hold_quiet_ counts the rows since the filtered bucket velocity last exceeded the
  // threshold (0: this row; it stops at 0xFFFF, "long ago").
  void hold_reset() {
    hold_quiet_ = 0xFFFFu;
    hold_has_ = false;
    hold_released_ = false;
    hold_side_ = 0;
    hold_run_ = 0;
  }
  void hold_tick() {
    const int32_t v = v_[1];
    const uint32_t mag = v < 0 ? 0u - uint32_t(v) : uint32_t(v);
    if (mag > uint32_t(p_.hold_velocity_q12))
      hold_quiet_ = 0;
    else if (hold_quiet_ != 0xFFFFu)
      ++hold_quiet_;
  }
  // A row inside the window gives the held estimate (kStatusHeld) unless its own departs from
  // it by more than hold_release_kg, or by more than hold_persist_kg on one side for
  // hold_persist_rows rows running, which releases the rest of the window. Rows the core
  // cannot serve (kStatusCannotLift) neither hold nor are held, as the double pipeline's
  // rows without an estimate.
  int32_t hold(int32_t kg, uint16_t& status) {
    if (status & kStatusCannotLift) return kg;
    const bool window = hold_quiet_ == 0 || hold_quiet_ < p_.hold_rows;
    if (!window) {
      hold_released_ = false;
      hold_side_ = 0;
      hold_run_ = 0;
      hold_kg_ = kg;
      hold_has_ = true;
      return kg;
    }
    if (hold_released_ || !hold_has_) return kg;
    // |kg - held| in 32 bits: both are int32 kg from a Q4 payload (|.| < 2^27).
    const int32_t d = kg - hold_kg_;
    const uint32_t mag = d < 0 ? 0u - uint32_t(d) : uint32_t(d);
    if (p_.hold_release_kg > 0 && mag > uint32_t(p_.hold_release_kg)) {
      hold_released_ = true;
      return kg;
    }
    if (p_.hold_persist_rows > 0) {
      const int8_t side = mag > uint32_t(p_.hold_persist_kg) ? (d < 0 ? int8_t(-1) : int8_t(1)) : int8_t(0);
      // hold_run_ < hold_persist_rows here (it releases on reaching it): no overflow.
      hold_run_ = side == 0 ? 0u : side == hold_side_ ? uint16_t(hold_run_ + 1u) : 1u;
      hold_side_ = side;
      if (hold_run_ >= p_.hold_persist_rows) {
        hold_released_ = true;
        return kg;
      }
    }
    status |= kStatusHeld;
    return hold_kg_;
  }

  bool layout_ok(uint32_t body_end) const {
    if (p_.method > kMethodDynamicResidual) return false;
    if (p_.hold_velocity_q12 < 0 || p_.hold_release_kg < 0 || p_.hold_persist_kg < 0) return false;
    if (p_.hold_persist_rows > 0 && p_.hold_persist_kg == 0) return false;  // "0 kg" would release on any departure
    if (p_.input_a_q15 > 32768u || p_.velocity_a_q15 > 32768u) return false;
    if (p_.input_filter_order < 1 || p_.input_filter_order > kMaxInputFilterOrder) return false;
    for (int i = 0; i < kChannelCount; ++i)
      if (p_.channel[i].k.s > 62) return false;
    const Scale* scales[4] = {&p_.inv_dt, &p_.head_force, &p_.rod_force, &p_.boom_force_inv_gain};
    for (int i = 0; i < 4; ++i)
      if (scales[i]->s > 62) return false;
    if (p_.boom_force_inv_gain.m < 0) return false;  // a span's gain is positive (0: none)
    const Axis* axes[2] = {&p_.boom_axis, &p_.bucket_axis};
    for (int i = 0; i < 2; ++i)
      if (axes[i]->nodes < 2 || axes[i]->nodes > 256 || axes[i]->inv_step.s > 62) return false;
    if (int(p_.linkage_exp) + 27 < 0 || int(p_.linkage_exp) + 27 > 62) return false;
    if (int(p_.rate_exp) + 15 < 0 || int(p_.rate_exp) + 15 > 62) return false;
    const uint32_t table_bytes = uint32_t(p_.boom_axis.nodes) * p_.bucket_axis.nodes * 8u;
    if (p_.table_offset < p_.header_bytes || p_.table_offset > body_end || body_end - p_.table_offset < table_bytes)
      return false;
    bool eq1 = p_.method == kMethodEq1;
    if (p_.method == kMethodNetwork || p_.method == kMethodResidual || p_.method == kMethodDynamicResidual)
      for (uint8_t i = 0; i < p_.feature_count && i < kMaxFeatures; ++i)
        if (p_.feature_id[i] == kFeatEq1) eq1 = true;
    if (eq1) {
      const int shift = 4 + int(p_.eq1_rate_exp) - int(p_.eq1_bias_exp);
      if (shift < 0 || shift > 30 || int(p_.eq1_rate_exp) + 15 < 0 || int(p_.eq1_rate_exp) + 15 > 62) return false;
      const uint32_t eq1_bytes = uint32_t(p_.boom_axis.nodes) * p_.bucket_axis.nodes * 4u;
      if (p_.eq1_offset < p_.header_bytes || p_.eq1_offset > body_end || body_end - p_.eq1_offset < eq1_bytes)
        return false;
    }
    if (uses_dynamic() && !dynamic_layout_ok<Mem>(p_, body_end)) return false;
    if (p_.method == kMethodStatic || p_.method == kMethodEq1 || p_.method == kMethodDynamic) return true;
    if (p_.feature_count < 1 || p_.feature_count > kMaxFeatures) return false;
    for (uint8_t i = 0; i < p_.feature_count; ++i)
      if (p_.feature_id[i] >= kFeatureCount || p_.feature_scale[i].k.s > 62) return false;
    if (p_.output.k.s > 62) return false;
    if (p_.tanh_offset > body_end || body_end - p_.tanh_offset < uint32_t(kTanhEntries) * 2u) return false;
    // The tanh table rises from 0 to at most 1 (Q12), so a tanh layer's outputs, like the
    // held features, lie in [-1, 1].
    for (uint16_t k = 0, previous = 0; k < uint16_t(kTanhEntries); ++k) {
      const int16_t t = read_i16(*mem_, p_.tanh_offset + 2u * k);
      if (t < int16_t(previous) || t > (1 << kFeatureFrac)) return false;
      previous = uint16_t(t);
    }
    if (p_.layer_count < 1 || p_.layer_count > kMaxLayers) return false;
    uint32_t at = p_.network_offset;
    uint8_t width = p_.feature_count;
    uint32_t max_input = uint32_t(1) << kFeatureFrac;  // features held in [-1, 1]
    for (uint8_t l = 0; l < p_.layer_count; ++l) {
      if (at > body_end || body_end - at < 4u) return false;
      const uint8_t n_in = mem_->byte(at), n_out = mem_->byte(at + 1), act = mem_->byte(at + 2),
                    shift = mem_->byte(at + 3);
      if (n_in != width || n_out < 1 || n_out > kMaxWidth || act > kTanh || shift > 30) return false;
      if (l + 1 == p_.layer_count && act != kLinear) return false;
      const uint32_t bytes = 4u + 4u * n_out + 2u * uint32_t(n_out) * n_in;
      if (body_end - at < bytes) return false;
      if (!sums_fit(at, n_in, n_out, max_input)) return false;
      at += bytes;
      width = n_out;
      max_input = act == kTanh ? uint32_t(1) << kFeatureFrac : 32768u;  // linear hidden outputs: int16
    }
    return width == 1;
  }

  // The update accumulates each neuron in int32: the exporter keeps |bias| + sum |w| max|x|
  // below 2^31, and a set that does not (written by anything else) is refused here rather
  // than overflowing there. Load time only; 32-bit arithmetic (|w| max|x| <= 2^30).
  bool sums_fit(uint32_t at, uint8_t n_in, uint8_t n_out, uint32_t max_input) const {
    const uint32_t limit = uint32_t(kInt32Max);
    uint32_t w_at = at + 4u + 4u * n_out;
    for (uint8_t o = 0; o < n_out; ++o) {
      const int32_t b = read_i32(*mem_, at + 4u + 4u * o);
      uint32_t sum = b < 0 ? 0u - uint32_t(b) : uint32_t(b);
      for (uint8_t i = 0; i < n_in; ++i, w_at += 2u) {
        const int16_t w = read_i16(*mem_, w_at);
        const uint32_t term = uint32_t(w < 0 ? -int32_t(w) : int32_t(w)) * max_input;
        if (sum > limit || term > limit - sum) return false;
        sum += term;
      }
      if (sum > limit) return false;
    }
    return true;
  }

  // apply(c << 16, a) for an unfiltered 12-bit code c, the same bits: round(c 2^16 m / 2^s)
  // is round(c m / 2^(s - 16)) for s >= 16 (the same real number, rounded once), a 32 x 16
  // product instead of 32 x 32.
  static int32_t apply_code(uint16_t c, const Affine& a, Saturation& sat) {
    if (a.k.s < kCodeFrac) return apply(int32_t(c) << kCodeFrac, a, sat);
    const U64 p = round_shr64(mul_u32_u16(magnitude(a.k.m), c), uint8_t(a.k.s - kCodeFrac));
    return add_sat(a.offset, signed_saturated(p, a.k.m < 0, sat), sat);
  }

  // Table coordinate of one length: Q15 cells, held inside the table.
  int32_t cell(int32_t length_q16, const Axis& axis, uint16_t outside_bit, uint16_t& status, Saturation& sat) {
    bool clamped;
    const int32_t v = table_coordinate(length_q16, axis, clamped, sat);
    if (clamped) status |= outside_bit;
    return v;
  }

  void static_estimate(const int32_t* eng, uint16_t& status, Saturation& sat) {
    const int32_t ub = cell(eng[kBoomPos], p_.boom_axis, kStatusBoomOutsideTable, status, sat);
    const int32_t uk = cell(eng[kBucketPos], p_.bucket_axis, kStatusBucketOutsideTable, status, sat);
    t_.cell[0] = ub;
    t_.cell[1] = uk;
    const uint16_t nk = p_.bucket_axis.nodes;
    const TableCell b = table_cell(ub, p_.boom_axis.nodes), k = table_cell(uk, nk);
    const uint16_t ib = b.index, tb = b.weight, ik = k.index, tk = k.weight;
    const uint32_t node = uint32_t(ib) * nk + ik;
    const uint32_t c00 = p_.table_offset + node * 8u;
    // linkage_kg only where static_kg is read (0 in the trace otherwise); payload_rate always.
    bilinear_all(*mem_, c00, 4, uses_static_ ? 0 : 2, 8u * nk, tk, tb, scratch_, t_.coef);
    if (!uses_static_) t_.coef[0] = t_.coef[1] = 0;
    t_.eq1_q4 = 0;
    t_.eq1_coef[0] = t_.eq1_coef[1] = 0;
    if (uses_eq1_) {
      const uint32_t e00 = p_.eq1_offset + node * 4u;
      bilinear_all(*mem_, e00, 2, 0, 4u * nk, tk, tb, scratch_, t_.eq1_coef);
      // eq1_kg Q4 = round((F_q4 * rate - bias * 2^shift) / 2^(15 + rate_exp)): |F rate| < 2^61,
      // |bias 2^shift| < 2^60.
      t_.eq1_q4 = dot2_shifted(t_.force_q4, t_.eq1_coef[0], t_.eq1_coef[1], -eq1_bias_factor_,
                               uint8_t(15 + p_.eq1_rate_exp), sat);
    }
    int32_t fx = 0, fy = p_.gravity_q16;
    if (p_.flags & kFlagAccelerometer) {
      fx = eng[kAccelX];
      fy = eng[kAccelY];
    }
    // f . payload_rate: Q16 * q 2^(15+e) -> m/s^2 Q16. Every method needs it: a payload that
    // f cannot weigh is no row for any of them, as in the double pipeline.
    const int32_t fr = dot2_shifted(fx, t_.coef[2], fy, t_.coef[3], uint8_t(15 + p_.rate_exp), sat);
    t_.denominator_q16 = fr;
    t_.numerator_q4 = 0;
    t_.static_q4 = 0;
    const bool cannot_lift = fr <= (int32_t(1) << (kAccelFrac - 2));
    if (cannot_lift) status |= kStatusCannotLift;
    if (!uses_static_) return;  // thesis-eq1 and the networks that do not read static_kg
    // f . linkage_kg: -> N Q4. The numerator also where f cannot lift the payload: the dynamic
    // inverse (its own denominator, with the payload's acceleration) starts from it.
    const int32_t fl = dot2_shifted(fx, t_.coef[0], fy, t_.coef[1], uint8_t(27 + p_.linkage_exp), sat);
    t_.numerator_q4 = sub_sat(t_.force_q4, fl, sat);
    if (cannot_lift) return;
    // A dynamic method without a static_kg feature reads only the numerator: its quotient is
    // not formed (0 in the trace), but its saturation is reported all the same.
    static_assert(kAccelFrac == 16, "divide_shifted16_saturates is the division's shift");
    if (!reads_static_kg_) {
      if (divide_shifted16_saturates(t_.numerator_q4, fr)) sat.hit = true;
      return;
    }
    t_.static_q4 = divide_shifted(t_.numerator_q4, fr, kAccelFrac, sat);
  }

  // The byte offset within this object of the int32 a feature reads as it is, or
  // kFeatureComputed (the pressure difference, an unknown id: feature_value). An offset, not a
  // pointer: it stays right when the estimator is copied.
  static constexpr uint16_t kFeatureComputed = 0xFFFFu;
  uint16_t offset_of(const int32_t* field) const {
    return uint16_t(reinterpret_cast<const char*>(field) - reinterpret_cast<const char*>(this));
  }
  uint16_t feature_source(uint8_t id) const {
    switch (id) {
      case kFeatBoomHead: return offset_of(&t_.engineering[kBoomHead]);
      case kFeatBoomRod: return offset_of(&t_.engineering[kBoomRod]);
      case kFeatBucketHead: return offset_of(&t_.engineering[kBucketHead]);
      case kFeatBucketRod: return offset_of(&t_.engineering[kBucketRod]);
      case kFeatBoomCyl: return offset_of(&t_.engineering[kBoomPos]);
      case kFeatBucketCyl: return offset_of(&t_.engineering[kBucketPos]);
      case kFeatBoomVel: return offset_of(&v_[0]);
      case kFeatBucketVel: return offset_of(&v_[1]);
      case kFeatAccelX: return offset_of(&t_.engineering[kAccelX]);
      case kFeatAccelY: return offset_of(&t_.engineering[kAccelY]);
      case kFeatStatic: return offset_of(&t_.static_q4);
      case kFeatEq1: return offset_of(&t_.eq1_q4);
      case kFeatDynamic: return offset_of(&t_.dynamic_q4);
    }
    return kFeatureComputed;
  }

  // Out of line: only the features that are not an int32 of the estimator (feature_source).
  __attribute__((noinline)) int32_t feature_value(uint8_t id, const int32_t* eng, Saturation& sat) const {
    switch (id) {
      case kFeatBoomHead: return eng[kBoomHead];
      case kFeatBoomRod: return eng[kBoomRod];
      case kFeatBoomDiff: return sub_sat(eng[kBoomHead], eng[kBoomRod], sat);
      case kFeatBucketHead: return eng[kBucketHead];
      case kFeatBucketRod: return eng[kBucketRod];
      case kFeatBoomCyl: return eng[kBoomPos];
      case kFeatBucketCyl: return eng[kBucketPos];
      case kFeatBoomVel: return v_[0];
      case kFeatBucketVel: return v_[1];
      case kFeatAccelX: return eng[kAccelX];
      case kFeatAccelY: return eng[kAccelY];
      case kFeatStatic: return t_.static_q4;
      case kFeatEq1: return t_.eq1_q4;
      case kFeatDynamic: return t_.dynamic_q4;
    }
    return 0;
  }

  // out[o] = tanh(round(sums[o] / 2^shift)) in Q12, by the table (steps of 1/32: index
  // z >> 7, linear between entries, the last entry from z >= 2^15); past that test z < 2^15
  // and the rest is 16-bit arithmetic.
#if defined(__AVR__) && defined(__AVR_HAVE_MUL__)
  // The same on the AVR, the whole layer in one asm loop per neuron: z < 2^15 is u < 2^16
  // for u = (mag >> (s - 1)) + 1 (z = u >> 1: round(mag / 2^s) = floor((mag + 2^(s-1)) / 2^s);
  // for s = 0, u = 2 mag + 1), so the table index z >> 7 is u's high byte and 2 (z & 127) is
  // u's low byte with bit 0 cleared. u is taken from the magnitude's bytes c - 1, c, c + 1,
  // c = (s + 6) >> 3, each multiplied by 2^k, k = 8 c - s + 1 in [0, 7] (a left shift whose
  // two halves do not overlap: OR, not add), with the bytes above u tested for zero; each c
  // has its own block (TANH_EXTRACT_c). Then t0 + ((t1 - t0) 2f + 2^7) >> 8 as tanh_lookup.
#define ZBAR_TANH_LOOP(EXTRACT)                                                                     \
  __asm__ __volatile__(                                                                             \
      "1:\n\t"                                                                                     \
      "ld   %[a0], X+\n\t"                                                                          \
      "ld   %[a1], X+\n\t"                                                                          \
      "ld   %[a2], X+\n\t"                                                                          \
      "ld   %[a3], X+\n\t"                                                                          \
      "bst  %[a3], 7\n\t" /* T: the sum is negative */                                              \
      "brtc 2f\n\t"                                                                                 \
      "com  %[a3]\n\t"                                                                              \
      "com  %[a2]\n\t"                                                                              \
      "com  %[a1]\n\t"                                                                              \
      "neg  %[a0]\n\t"                                                                              \
      "sbci %[a1], 0xFF\n\t"                                                                        \
      "sbci %[a2], 0xFF\n\t"                                                                        \
      "sbci %[a3], 0xFF\n"                                                                           \
      "2:\n\t" EXTRACT                                                                               \
      "subi %[a0], 0xFF\n\t" /* u + 1; C clear: it was 0xFFFF, u + 1 = 2^16 */                     \
      "sbci %[a1], 0xFF\n\t"                                                                        \
      "brcc 8f\n\t"                                                                                 \
      "andi %[a0], 0xFE\n\t" /* 2 (z & 127) */                                                      \
      "mov  r30, %[a1]\n\t"   /* Z = table + 2 (z >> 7) */                                          \
      "clr  r31\n\t"                                                                                \
      "lsl  r30\n\t"                                                                                \
      "rol  r31\n\t"                                                                                \
      "add  r30, %A[tb]\n\t"                                                                        \
      "adc  r31, %B[tb]\n\t"                                                                        \
      "ld   %[a2], Z+\n\t" /* t0 */                                                                 \
      "ld   %[a3], Z+\n\t"                                                                          \
      "ld   %[dl], Z+\n\t" /* t1 */                                                                 \
      "ld   %[dh], Z\n\t"                                                                           \
      "sub  %[dl], %[a2]\n\t"                                                                       \
      "sbc  %[dh], %[a3]\n\t"                                                                       \
      "mul  %[dh], %[a0]\n\t" /* t0 + (d 2f + 2^7) >> 8, d = t1 - t0 < 2^12 */                     \
      "add  %[a2], r0\n\t"                                                                          \
      "adc  %[a3], r1\n\t"                                                                          \
      "clr  %[dh]\n\t"                                                                              \
      "mul  %[dl], %[a0]\n\t"                                                                       \
      "lsl  r0\n\t"                                                                                 \
      "adc  %[a2], r1\n\t"                                                                          \
      "adc  %[a3], %[dh]\n\t"                                                                       \
      "rjmp 3f\n"                                                                                    \
      "8:\n\t" /* z >= 2^15: the last entry */                                                      \
      "movw r30, %[tb]\n\t"                                                                         \
      "subi r31, 0xFE\n\t" /* + 512 bytes: entry 256 */                                             \
      "ld   %[a2], Z+\n\t"                                                                          \
      "ld   %[a3], Z\n"                                                                              \
      "3:\n\t"                                                                                      \
      "brtc 4f\n\t"                                                                                 \
      "com  %[a3]\n\t"                                                                              \
      "neg  %[a2]\n\t"                                                                              \
      "sbci %[a3], 0xFF\n"                                                                           \
      "4:\n\t"                                                                                      \
      "movw r30, %[out]\n\t"                                                                        \
      "st   Z+, %[a2]\n\t"                                                                          \
      "st   Z+, %[a3]\n\t"                                                                          \
      "movw %[out], r30\n\t"                                                                        \
      "dec  %[n]\n\t"                                                                               \
      "breq 5f\n\t"                                                                                 \
      "rjmp 1b\n"                                                                                    \
      "5:\n\t"                                                                                      \
      "clr  __zero_reg__"                                                                           \
      : "+x"(sums), [out] "+r"(out), [n] "+r"(n), [a0] "=&d"(a0), [a1] "=&d"(a1), [a2] "=&d"(a2),    \
        [a3] "=&d"(a3), [dl] "=&r"(dl), [dh] "=&r"(dh), "=&z"(z)                                   \
      : [tb] "r"(tanh_), [m] "r"(m)                                                                 \
      : "r0", "memory")
  // (a0, a1) = u's bytes from the magnitude a0..a3; to 8f when u >= 2^16 (a byte above u is not 0).
#define ZBAR_TANH_EXTRACT_0 /* s = 0, 1: u = bytes 0, 1 of mag 2^k; a2, a3 and hi(a1 2^k) must be 0 */ \
  "or   %[a2], %[a3]\n\t"                                                                           \
  "brne 8f\n\t"                                                                                     \
  "mul  %[a1], %[m]\n\t"                                                                            \
  "tst  r1\n\t"                                                                                     \
  "brne 8f\n\t"                                                                                     \
  "mov  %[a1], r0\n\t"                                                                              \
  "mul  %[a0], %[m]\n\t"                                                                            \
  "mov  %[a0], r0\n\t"                                                                              \
  "or   %[a1], r1\n\t"
#define ZBAR_TANH_EXTRACT_1 /* s = 2..9: bytes 1, 2 of mag 2^k; a3 and hi(a2 2^k) must be 0 */     \
  "tst  %[a3]\n\t"                                                                                  \
  "brne 8f\n\t"                                                                                     \
  "mul  %[a0], %[m]\n\t"                                                                            \
  "mov  %[a0], r1\n\t"                                                                              \
  "mul  %[a1], %[m]\n\t"                                                                            \
  "or   %[a0], r0\n\t"                                                                              \
  "mov  %[a1], r1\n\t"                                                                              \
  "mul  %[a2], %[m]\n\t"                                                                            \
  "or   %[a1], r0\n\t"                                                                              \
  "tst  r1\n\t"                                                                                     \
  "brne 8f\n\t"
#define ZBAR_TANH_EXTRACT_2 /* s = 10..17: bytes 2, 3 of mag 2^k; hi(a3 2^k) must be 0 */          \
  "mul  %[a1], %[m]\n\t"                                                                            \
  "mov  %[a0], r1\n\t"                                                                              \
  "mul  %[a2], %[m]\n\t"                                                                            \
  "or   %[a0], r0\n\t"                                                                              \
  "mov  %[a1], r1\n\t"                                                                              \
  "mul  %[a3], %[m]\n\t"                                                                            \
  "or   %[a1], r0\n\t"                                                                              \
  "tst  r1\n\t"                                                                                     \
  "brne 8f\n\t"
#define ZBAR_TANH_EXTRACT_3 /* s = 18..25: bytes 3, 4 of mag 2^k */                                 \
  "mul  %[a2], %[m]\n\t"                                                                            \
  "mov  %[a0], r1\n\t"                                                                              \
  "mul  %[a3], %[m]\n\t"                                                                            \
  "or   %[a0], r0\n\t"                                                                              \
  "mov  %[a1], r1\n\t"
#define ZBAR_TANH_EXTRACT_4 /* s = 26..30: byte 4 of mag 2^k */                                     \
  "mul  %[a3], %[m]\n\t"                                                                            \
  "mov  %[a0], r1\n\t"                                                                              \
  "clr  %[a1]\n\t"
  // Out of line: beside the fused layer (layer_tanh) the cold path, its five blocks not inlined
  // into the update.
  __attribute__((noinline)) void tanh_layer(const int32_t* sums, int16_t* out, uint8_t n, uint8_t shift) const {
    const uint8_t c = uint8_t((shift + 6u) >> 3);
    const uint8_t m = uint8_t(1u << uint8_t(8u * c + 1u - shift));
    uint8_t a0, a1, a2, a3, dl, dh;
    const int16_t* z;
    switch (c) {
      case 0: ZBAR_TANH_LOOP(ZBAR_TANH_EXTRACT_0); break;
      case 1: ZBAR_TANH_LOOP(ZBAR_TANH_EXTRACT_1); break;
      case 2: ZBAR_TANH_LOOP(ZBAR_TANH_EXTRACT_2); break;
      case 3: ZBAR_TANH_LOOP(ZBAR_TANH_EXTRACT_3); break;
      default: ZBAR_TANH_LOOP(ZBAR_TANH_EXTRACT_4); break;
    }
    (void)a0, (void)a1, (void)a2, (void)a3, (void)dl, (void)dh, (void)z;
  }
#undef ZBAR_TANH_LOOP
#undef ZBAR_TANH_EXTRACT_0
#undef ZBAR_TANH_EXTRACT_1
#undef ZBAR_TANH_EXTRACT_2
#undef ZBAR_TANH_EXTRACT_3
#undef ZBAR_TANH_EXTRACT_4
#else
  void tanh_layer(const int32_t* sums, int16_t* out, uint8_t n, uint8_t shift) const {
    const int16_t last = tanh_[kTanhEntries - 1];
    for (uint8_t o = 0; o < n; ++o) {
      const int32_t acc = sums[o];
      const bool negative = acc < 0;
      const uint32_t mag = negative ? 0u - uint32_t(acc) : uint32_t(acc);
      const uint32_t z32 = shift == 0 ? mag : round_shr32(mag, shift);  // Q12 magnitude
      int16_t y;
      if (z32 >= uint32_t(kTanhEntries - 1) << 7) {
        y = last;
      } else {
        y = tanh_lookup(tanh_, uint16_t(z32));
      }
      out[o] = negative ? int16_t(-y) : y;
    }
  }
#endif

  // t0 + round((t1 - t0) f / 2^7), t = table + (z >> 7), f = z & 127, for z < 255 x 2^7:
  // t1 >= t0 (tanh rises) and t1 - t0 < 2^12, so v = (t1 - t0) f < 2^19, and round(v / 2^7)
  // is (v << 1) >> 8 plus bit 6. On the AVR in one block: two 8 x 8 products, the rounding
  // by + 2^6 and one shift.
#if defined(__AVR__) && defined(__AVR_HAVE_MUL__)
  static ZBAR_FX_INLINE int16_t tanh_lookup(const int16_t* table, uint16_t z) {
    const int16_t* t = table + uint8_t(uint16_t(z << 1) >> 8);
    int16_t y;
    uint8_t d0, d1, v2, f;
    __asm__(
        "ld   %A[y], Z+\n\t"
        "ld   %B[y], Z+\n\t"
        "ld   %[d0], Z+\n\t"
        "ld   %[d1], Z\n\t"
        "sub  %[d0], %A[y]\n\t"
        "sbc  %[d1], %B[y]\n\t"
        "mov  %[f], %A[z]\n\t"
        "andi %[f], 0x7F\n\t"
        "mul  %[d1], %[f]\n\t"  // (t1 - t0) f: bytes v2 v1 v0 -> d1 (as v1) and v2, r0 of the low product as v0
        "mov  %[v2], r1\n\t"
        "mov  %[d1], r0\n\t"
        "mul  %[d0], %[f]\n\t"
        "add  %[d1], r1\n\t"
        "clr  __zero_reg__\n\t"
        "adc  %[v2], __zero_reg__\n\t"
        "mov  %[d0], r0\n\t"
        "subi %[d0], 0xC0\n\t"  // + 2^6
        "sbci %[d1], 0xFF\n\t"
        "sbci %[v2], 0xFF\n\t"
        "lsl  %[d0]\n\t"  // << 1: round(v / 2^7) in v2:v1
        "rol  %[d1]\n\t"
        "rol  %[v2]\n\t"
        "add  %A[y], %[d1]\n\t"
        "adc  %B[y], %[v2]"
        : [y] "=&r"(y), [d0] "=&d"(d0), [d1] "=&d"(d1), [v2] "=&d"(v2), [f] "=&d"(f), "+z"(t)
        : [z] "r"(z)
        : "r0");
    return y;
  }
#else
  static int16_t tanh_lookup(const int16_t* table, uint16_t z) {
    const int16_t* t = table + uint8_t(uint16_t(z << 1) >> 8);
    const int16_t t0 = t[0];
    const uint32_t v = mul16(uint16_t(t[1] - t0), uint16_t(z & 127u));
    return int16_t(t0 + int16_t(uint16_t(uint32_t(v << 1) >> 8) + uint16_t((uint8_t(v) >> 6) & 1u)));
  }
#endif

  // A linear hidden layer's outputs: round(sum / 2^shift) held in int16 (saturation
  // reported). Out of line: no set written by the exporter from `zbar train` has one.
  __attribute__((noinline)) static void linear_layer(const int32_t* sums, int16_t* act, uint8_t n_out, uint8_t shift,
                                                     Saturation& sat) {
    for (uint8_t o = 0; o < n_out; ++o) {
      const int32_t acc = sums[o];
      const bool negative = acc < 0;
      const uint32_t mag = negative ? 0u - uint32_t(acc) : uint32_t(acc);
      const uint32_t z = shift == 0 ? mag : round_shr32(mag, shift);  // Q12 magnitude
      if (z > (negative ? 32768u : 32767u)) {
        sat.hit = true;
        act[o] = negative ? int16_t(-32768) : int16_t(32767);
      } else {
        act[o] = int16_t(negative ? -int32_t(z) : int32_t(z));
      }
    }
  }

  int32_t network(const int32_t* eng, uint16_t& status, Saturation& sat) {
    // One buffer: a layer's sums are all formed (sums) before its outputs overwrite its inputs.
    // Members, not locals: on the AVR a 192-byte frame puts the compiler's spill slots beyond
    // the 63-byte reach of LDD/STD Y+q, and every spill then costs an extra SUBI/SBCI pair.
    // A fused tanh layer (layer_tanh) writes the other buffer: act_ and act2_ in turn.
    int16_t* act = act_;
    int16_t* other = act2_;
    int32_t* const sums = sums_;
    for (uint8_t i = 0; i < p_.feature_count; ++i) {
      bool clamped = false;
      const uint16_t src = feature_at_[i];
      const int32_t v = src == kFeatureComputed
                            ? feature_value(p_.feature_id[i], eng, sat)
                            : *reinterpret_cast<const int32_t*>(reinterpret_cast<const char*>(this) + src);
      const int32_t x = apply(v, p_.feature_scale[i], sat);
      act[i] = int16_t(clamp32(x, -(1 << kFeatureFrac), 1 << kFeatureFrac, clamped));
      if (clamped) status |= kStatusFeatureClamped;
    }
    uint32_t at = p_.network_offset;
    const uint8_t layers = p_.layer_count;
    for (uint8_t l = 0; l + 1 < layers; ++l) {
      const uint8_t n_in = mem_->byte(at), n_out = mem_->byte(at + 1), act_kind = mem_->byte(at + 2),
                    shift = mem_->byte(at + 3);
      // int32 sums: the exporter bounds |bias| + sum |w| max|x| below 2^31 for every neuron
      // (inputs held in [-2, 2] -- in fact [-1, 1] -- tanh outputs in [-1, 1]), and the load
      // refuses a set that does not, so no sum can overflow.
      const uint32_t layer_at = at + 4u;
      at += 4u + 4u * n_out + 2u * uint16_t(uint16_t(n_out) * n_in);  // <= 2048: no 32-bit product
      if (act_kind == kTanh && shift >= 10u && shift <= 17u &&
          layer_tanh(*mem_, layer_at, act, n_in, n_out, other, tanh_, uint8_t(1u << uint8_t(17u - shift)))) {
        int16_t* const t = act;
        act = other;
        other = t;
        continue;
      }
      layer_sums(*mem_, layer_at, act, n_in, n_out, sums);
      if (act_kind == kTanh) {
        tanh_layer(sums, act, n_out, shift);
        continue;
      }
      linear_layer(sums, act, n_out, shift, sat);
    }
    // The output layer (one neuron, linear: the load checks both).
    const uint8_t n_in = mem_->byte(at), shift = mem_->byte(at + 3);
    layer_sums(*mem_, at + 4u, act, n_in, 1, sums);
    const int32_t z = shift == 0 ? sums[0] : round_shift32(sums[0], shift);  // Q12
    // As the double pipeline: the output never leaves the range it was trained on.
    bool held = false;
    const int32_t result = clamp32(z, -(1 << kFeatureFrac), 1 << kFeatureFrac, held);
    // |result| <= 2^12: apply by a 32 x 16 product.
    return add_sat(p_.output.offset, scale_small(result, p_.output.k, sat), sat);
  }

  // Bit j: channel j is read by the static inverse (boom pressures, both lengths, the
  // accelerometer when used) or by a network feature.
  uint8_t used_channels() const {
    uint8_t used = uint8_t((1u << kBoomHead) | (1u << kBoomRod) | (1u << kBoomPos) | (1u << kBucketPos));
    if (p_.flags & kFlagAccelerometer) used |= uint8_t((1u << kAccelX) | (1u << kAccelY));
    // Only a network method's features (layout_ok holds their count within kMaxFeatures; a
    // thesis-eq1 or dynamic set's feature_count is not checked and not read).
    if (p_.method == kMethodNetwork || p_.method == kMethodResidual || p_.method == kMethodDynamicResidual)
      for (uint8_t i = 0; i < p_.feature_count; ++i) {
        const uint8_t id = p_.feature_id[i];
        if (id == kFeatBucketHead) used |= uint8_t(1u << kBucketHead);
        if (id == kFeatBucketRod) used |= uint8_t(1u << kBucketRod);
        if (id == kFeatAccelX) used |= uint8_t(1u << kAccelX);
        if (id == kFeatAccelY) used |= uint8_t(1u << kAccelY);
      }
    return used;
  }

  // The method or a network feature reads dynamic_kg.
  bool uses_dynamic() const {
    if (p_.method == kMethodDynamic || p_.method == kMethodDynamicResidual) return true;
    if (p_.method == kMethodNetwork || p_.method == kMethodResidual)
      for (uint8_t i = 0; i < p_.feature_count && i < kMaxFeatures; ++i)
        if (p_.feature_id[i] == kFeatDynamic) return true;
    return false;
  }

  const Mem* mem_ = nullptr;
  uint8_t used_channels_ = 0xFF;
  bool uses_eq1_ = false;
  bool uses_dynamic_ = false;
  InputStages stages_{};
  DynamicInverse<Mem> dyn_{};
  bool reads_static_kg_ = true;  // static_kg is the output, the residual's base or a feature
  bool uses_static_ = true;  // static_kg is the output, the residual's base or a feature, or dynamic_kg is read
  uint8_t used_velocities_ = 3;  // bit k: a feature reads velocity k (0 boom, 1 bucket)
  int32_t eq1_bias_factor_ = 1;  // 2^eq1_shift
  Params p_{};
  Trace t_{};
  bool valid_ = false;
  bool first_ = true;
  int32_t y_[kChannelCount] = {};
  int32_t v_[2] = {};
  int32_t last_length_[2] = {};
  uint16_t feature_at_[kMaxFeatures] = {};  // feature_source of each network feature
  int16_t act_[kMaxWidth] = {};  // the network's activations, Q12
  int16_t act2_[kMaxWidth] = {};  // the next layer's, where a tanh layer is fused (layer_tanh)
  int16_t tanh_[kTanhEntries] = {};  // the set's tanh table (network methods), Q12
  int32_t sums_[kMaxWidth] = {};  // one layer's sums
  int16_t scratch_[16] = {};  // a static or eq1 cell's four nodes' entries (bilinear_all)
  // The weighing window (hold).
  uint16_t hold_quiet_ = 0xFFFFu;
  bool hold_has_ = false;
  bool hold_released_ = false;
  int32_t hold_kg_ = 0;
  int8_t hold_side_ = 0;   // the release by persistence: the last row's side (+1, -1, 0) ...
  uint16_t hold_run_ = 0;  // ... and how many rows running it has been on it
};

}  // namespace fxcore
}  // namespace zbar
