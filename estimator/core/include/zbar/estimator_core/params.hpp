#pragma once
// The parameter set: everything one machine's estimator needs, as one little-endian byte
// block that the firmware reads from a fixed flash region (format "zbar.estimator-params",
// version 6, described field by field in estimator/firmware/README.md). `zbar export-estimator`
// writes it; the firmware is the same for every machine.
//
// Layout: the header (visit_header, in that order, fixed size kHeaderBytes), then the
// static table, the eq1 table, the network layers and the tanh table at the offsets the header gives,
// then a CRC-32 (IEEE 802.3, reflected, init and final xor 0xFFFFFFFF) of every byte
// before it.
//
// The header's field order is written once, in visit_header, which both the core's reader
// and the host's writer run: the two cannot disagree.

#include <stdint.h>

#include "zbar/estimator_core/fixed.hpp"

namespace zbar {
namespace fxcore {

constexpr uint32_t kParamsMagic = 0x5045425Au;  // bytes "ZBEP"
constexpr uint16_t kParamsVersion = 6;  // 2: the eq1 table; 3: the filter order and the dynamic table; 4: the weighing window; 5: its release by persistence; 6: the tare and the span (older sets are refused)
constexpr int kChannelCount = 8;
constexpr int kMaxFeatures = 16;
constexpr int kMaxLayers = 4;
constexpr int kMaxWidth = 32;
constexpr int kTanhEntries = 257;  // tanh(k / 32), k = 0..256, Q12
constexpr int32_t kAdcMax = 4095;  // 12-bit converters
// The longest set the core takes (total_bytes, CRC included): room for a 512-byte header,
// a 256 x 256 static table and its eq1 table, a 256 x 256 dynamic table (dynamic.hpp),
// kMaxLayers layers kMaxWidth wide and the tanh table.
constexpr uint32_t kMaxParamsBytes = 512u + uint32_t(256) * 256u * (8u + 4u + 20u) +
                                     uint32_t(kMaxLayers) * (4u + 4u * kMaxWidth + 2u * kMaxWidth * kMaxWidth) +
                                     2u * uint32_t(kTanhEntries) + 4u;

// Input channels, in the order of the codes the firmware receives.
enum Channel : uint8_t {
  kBoomHead = 0,
  kBoomRod = 1,
  kBucketHead = 2,
  kBucketRod = 3,
  kBoomPos = 4,
  kBucketPos = 5,
  kAccelX = 6,
  kAccelY = 7,
};

// The Q formats (fraction bits) of the pipeline's engineering values.
constexpr uint8_t kCodeFrac = 16;      // filtered ADC codes
constexpr uint8_t kPressureFrac = 8;   // kPa
constexpr uint8_t kLengthFrac = 16;    // mm
constexpr uint8_t kAccelFrac = 16;     // m/s^2 (also the specific-force dot products)
constexpr uint8_t kVelocityFrac = 12;  // mm/s
constexpr uint8_t kForceFrac = 4;      // N
constexpr uint8_t kMassFrac = 4;       // kg
constexpr uint8_t kFeatureFrac = 12;   // network activations, [-1, 1] = [-4096, 4096]
constexpr uint8_t kCellFrac = 15;      // table coordinates, in cells

// kMethodDynamic: the dynamic inverse (dynamic.hpp); kMethodDynamicResidual: a network added to it.
enum Method : uint8_t {
  kMethodStatic = 0,
  kMethodNetwork = 1,
  kMethodResidual = 2,
  kMethodEq1 = 3,
  kMethodDynamic = 4,
  kMethodDynamicResidual = 5,
};
constexpr uint8_t kMaxInputFilterOrder = 4;
enum Flags : uint8_t { kFlagAccelerometer = 1 };
enum Activation : uint8_t { kLinear = 0, kTanh = 1 };

// Network input vocabulary (estimator/README.md), in the fixed-point formats above.
enum Feature : uint8_t {
  kFeatBoomHead = 0,    // kPa Q8
  kFeatBoomRod = 1,     // kPa Q8
  kFeatBoomDiff = 2,    // kPa Q8
  kFeatBucketHead = 3,  // kPa Q8
  kFeatBucketRod = 4,   // kPa Q8
  kFeatBoomCyl = 5,     // mm Q16
  kFeatBucketCyl = 6,   // mm Q16
  kFeatBoomVel = 7,     // mm/s Q12
  kFeatBucketVel = 8,   // mm/s Q12
  kFeatAccelX = 9,      // m/s^2 Q16
  kFeatAccelY = 10,     // m/s^2 Q16
  kFeatStatic = 11,     // kg Q4
  kFeatEq1 = 12,        // kg Q4
  kFeatDynamic = 13,    // kg Q4 (dynamic.hpp)
  kFeatureCount = 14,
};

// One table axis over a cylinder's pin-to-pin length: cell coordinate (Q15) =
// round((length_q16 - origin) * inv_step), nodes equally spaced from node 0 at origin.
struct Axis {
  int32_t origin;  // mm Q16
  Scale inv_step;  // mm Q16 -> cells Q15
  uint16_t nodes;
};

struct Params {
  uint32_t magic;
  uint16_t version;
  uint16_t header_bytes;
  uint32_t total_bytes;  // including the CRC
  uint8_t method;
  uint8_t flags;
  uint16_t input_a_q15;     // first-order filter coefficients, Q15 (32768 = no filter)
  uint16_t velocity_a_q15;
  // Each transducer's span in thousandths of its unit (kPa, %, m/s^2): code 0 reads min,
  // 4095 reads max. The core uses `channel`; the span is kept for the host's conversion.
  int32_t range_min_milli[kChannelCount];
  int32_t range_max_milli[kChannelCount];
  Affine channel[kChannelCount];  // filtered code Q16 -> kPa Q8 / mm Q16 / m/s^2 Q16
  Scale inv_dt;                   // length difference mm Q16 -> velocity mm/s Q12
  Scale head_force;               // kPa Q8 -> N Q4: count * head area
  Scale rod_force;                // kPa Q8 -> N Q4: count * annulus area
  Axis boom_axis;
  Axis bucket_axis;
  int8_t linkage_exp;  // table entries: linkage_kg = q * 2^-linkage_exp
  int8_t rate_exp;     //                payload_rate = q * 2^-rate_exp
  int32_t gravity_q16;  // f = (0, g) when the accelerometer is not used
  uint32_t table_offset;  // nodes(boom) x nodes(bucket) x {Lx, Ly, Rx, Ry} int16, bucket fastest
  uint8_t feature_count;
  uint8_t layer_count;
  uint32_t network_offset;  // layer_count x {u8 in, u8 out, u8 activation, u8 shift, i32 bias[out], i16 w[out][in]}
  uint32_t tanh_offset;     // kTanhEntries int16
  Affine output;            // network output Q12 -> kg Q4
  uint8_t feature_id[kMaxFeatures];
  Affine feature_scale[kMaxFeatures];  // feature value -> [-1, 1] in Q12
  // The reference study's equation 1 as eq1_kg = F * rate - bias at the pose (N Q4 -> kg):
  // nodes x nodes x {rate, bias} int16 (same axes as the static table), rate = q * 2^-eq1_rate_exp
  // kg/N, bias = q * 2^-eq1_bias_exp kg; eq1_shift = 4 + eq1_rate_exp - eq1_bias_exp in [0, 30].
  // 0 / absent unless the method or a feature needs eq1_kg.
  uint32_t eq1_offset;
  int8_t eq1_rate_exp;
  int8_t eq1_bias_exp;
  // Version 3. Stages of the input low-pass (1..kMaxInputFilterOrder), each input_a_q15.
  uint8_t input_filter_order;
  // The dynamic inverse's table (dynamic.hpp): dyn nodes(boom) x nodes(bucket) x 10 int16,
  // bucket fastest, over its own (coarser) axes; 0 / absent unless the method or a feature
  // needs dynamic_kg. Entry groups: link_m[2] q 2^-dyn_exp[0], link_c[3] q 2^-dyn_exp[1],
  // pay_m[2] q 2^-dyn_exp[2], pay_c[3] q 2^-dyn_exp[3].
  uint32_t dyn_offset;
  Axis dyn_boom_axis;
  Axis dyn_bucket_axis;
  int8_t dyn_exp[4];
  // Version 4. The weighing window (estimator.hpp's hold): while |filtered bucket velocity|
  // > hold_velocity_q12 (mm/s Q12; 0: no window), and for the next hold_rows - 1 rows after
  // it falls below, the output is the last estimate from outside a window, unless a row's own
  // estimate departs from it by more than hold_release_kg (integer kg; 0: never released).
  int32_t hold_velocity_q12;
  uint16_t hold_rows;
  int32_t hold_release_kg;
  // Version 5. The window's release by persistence: rows whose own estimates stay more than
  // hold_persist_kg (integer kg, above 0 when hold_persist_rows is) on one side of the held
  // one for hold_persist_rows rows running release it (0: no such release).
  int32_t hold_persist_kg;
  uint16_t hold_persist_rows;
  // Version 6. The operator's tare and span (estimator/include/zbar/estimator/tare.hpp), as
  // the double pipeline's step 4 applies them: the boom force read less boom_force_offset_q4
  // (N Q4), times boom_force_inv_gain (N Q4 -> N Q4: 1 / the span's gain; m = 0: no span, the
  // force as it is, without the product). A machine's calibration, like its tables.
  int32_t boom_force_offset_q4;
  Scale boom_force_inv_gain;
};

// Field order of the header, shared by reader and writer. V has u8/i8/u16/i32/u32 taking
// references and returns nothing.
template <class V>
void visit_scale(V& v, Scale& s) {
  v.i32(s.m);
  v.u8(s.s);
}
template <class V>
void visit_affine(V& v, Affine& a) {
  v.i32(a.offset);
  visit_scale(v, a.k);
}
template <class V>
void visit_header(V& v, Params& p) {
  v.u32(p.magic);
  v.u16(p.version);
  v.u16(p.header_bytes);
  v.u32(p.total_bytes);
  v.u8(p.method);
  v.u8(p.flags);
  v.u16(p.input_a_q15);
  v.u16(p.velocity_a_q15);
  for (int i = 0; i < kChannelCount; ++i) {
    v.i32(p.range_min_milli[i]);
    v.i32(p.range_max_milli[i]);
  }
  for (int i = 0; i < kChannelCount; ++i) visit_affine(v, p.channel[i]);
  visit_scale(v, p.inv_dt);
  visit_scale(v, p.head_force);
  visit_scale(v, p.rod_force);
  Axis* axes[2] = {&p.boom_axis, &p.bucket_axis};
  for (int i = 0; i < 2; ++i) {
    v.i32(axes[i]->origin);
    visit_scale(v, axes[i]->inv_step);
    v.u16(axes[i]->nodes);
  }
  v.i8(p.linkage_exp);
  v.i8(p.rate_exp);
  v.i32(p.gravity_q16);
  v.u32(p.table_offset);
  v.u8(p.feature_count);
  v.u8(p.layer_count);
  v.u32(p.network_offset);
  v.u32(p.tanh_offset);
  visit_affine(v, p.output);
  for (int i = 0; i < kMaxFeatures; ++i) {
    v.u8(p.feature_id[i]);
    visit_affine(v, p.feature_scale[i]);
  }
  v.u32(p.eq1_offset);
  v.i8(p.eq1_rate_exp);
  v.i8(p.eq1_bias_exp);
  v.u8(p.input_filter_order);
  v.u32(p.dyn_offset);
  Axis* dyn_axes[2] = {&p.dyn_boom_axis, &p.dyn_bucket_axis};
  for (int i = 0; i < 2; ++i) {
    v.i32(dyn_axes[i]->origin);
    visit_scale(v, dyn_axes[i]->inv_step);
    v.u16(dyn_axes[i]->nodes);
  }
  for (int i = 0; i < 4; ++i) v.i8(p.dyn_exp[i]);
  v.i32(p.hold_velocity_q12);
  v.u16(p.hold_rows);
  v.i32(p.hold_release_kg);
  v.i32(p.hold_persist_kg);
  v.u16(p.hold_persist_rows);
  v.i32(p.boom_force_offset_q4);
  visit_scale(v, p.boom_force_inv_gain);
}

// Counts the header's bytes (a visitor that only adds up sizes).
struct SizeCounter {
  uint32_t bytes = 0;
  void u8(uint8_t&) { bytes += 1; }
  void i8(int8_t&) { bytes += 1; }
  void u16(uint16_t&) { bytes += 2; }
  void i32(int32_t&) { bytes += 4; }
  void u32(uint32_t&) { bytes += 4; }
};

// Reads little-endian fields from a byte source (Mem::byte(uint32_t offset)).
template <class Mem>
struct FieldReader {
  const Mem& mem;
  uint32_t at;
  uint8_t next() { return mem.byte(at++); }
  void u8(uint8_t& x) { x = next(); }
  void i8(int8_t& x) { x = int8_t(next()); }
  void u16(uint16_t& x) {
    const uint16_t lo = next();
    x = uint16_t(lo | uint16_t(uint16_t(next()) << 8));
  }
  void u32(uint32_t& x) {
    uint32_t r = 0;
    for (uint8_t i = 0; i < 4; ++i) r |= uint32_t(next()) << (8 * i);
    x = r;
  }
  void i32(int32_t& x) {
    uint32_t r;
    u32(r);
    x = int32_t(r);
  }
};

// A byte source needs only `uint8_t byte(uint32_t offset) const`. It may also offer faster
// reads, which the core then uses (the firmware's far-flash reader does; the host's do not):
//   uint16_t word(uint32_t offset) const: the little-endian 16 bits at offset;
//   int32_t dot_i16(uint32_t offset, const int16_t* x, uint8_t n, int32_t acc) const:
//     acc + sum_i w_i x_i over the n little-endian int16 w_i from offset, exactly (the
//     caller guarantees that the sum fits int32), n >= 1;
//   void layer_i16(uint32_t offset, const int16_t* x, uint8_t n_in, uint8_t n_out, int32_t* sums) const:
//     a whole layer's sums, sums[o] = bias_o + sum_i w_oi x_i, the n_out int32 biases from
//     offset and the n_out x n_in int16 weights right after them (row o contiguous), exactly
//     (each sum fits int32), n_in, n_out >= 1;
//   void words(uint32_t offset, int16_t* dst, uint8_t n) const: the n little-endian int16
//     from offset into dst, n >= 1 (read_words).
// All must give exactly what byte() composes, so host and AVR agree bit for bit.
namespace detail {
template <class T>
struct Voider {
  typedef void type;
};
template <class Mem, class = void>
struct HasWord {
  static const bool value = false;
};
template <class Mem>
struct HasWord<Mem, typename Voider<decltype(&Mem::word)>::type> {
  static const bool value = true;
};
template <class Mem, class = void>
struct HasDot {
  static const bool value = false;
};
template <class Mem>
struct HasDot<Mem, typename Voider<decltype(&Mem::dot_i16)>::type> {
  static const bool value = true;
};
template <class Mem, class = void>
struct HasLayer {
  static const bool value = false;
};
template <class Mem>
struct HasLayer<Mem, typename Voider<decltype(&Mem::layer_i16)>::type> {
  static const bool value = true;
};
template <class Mem, class = void>
struct HasTanhLayer {
  static const bool value = false;
};
template <class Mem>
struct HasTanhLayer<Mem, typename Voider<decltype(&Mem::layer_tanh_i16)>::type> {
  static const bool value = true;
};
template <bool>
struct Words {
  template <class Mem>
  static uint16_t get(const Mem& mem, uint32_t at) {
    return uint16_t(uint16_t(mem.byte(at)) | uint16_t(uint16_t(mem.byte(at + 1)) << 8));
  }
};
template <>
struct Words<true> {
  template <class Mem>
  static uint16_t get(const Mem& mem, uint32_t at) {
    return mem.word(at);
  }
};
}  // namespace detail

template <class Mem>
inline uint16_t read_u16(const Mem& mem, uint32_t at) {
  return detail::Words<detail::HasWord<Mem>::value>::get(mem, at);
}
template <class Mem>
inline int16_t read_i16(const Mem& mem, uint32_t at) {
  return int16_t(read_u16(mem, at));
}
namespace detail {
template <class Mem, class = void>
struct HasWords {
  static const bool value = false;
};
template <class Mem>
struct HasWords<Mem, typename Voider<decltype(&Mem::words)>::type> {
  static const bool value = true;
};
template <bool>
struct Block {
  template <class Mem>
  static void get(const Mem& mem, uint32_t at, int16_t* dst, uint8_t n) {
    for (uint8_t i = 0; i < n; ++i, at += 2u) dst[i] = int16_t(read_u16(mem, at));
  }
};
template <>
struct Block<true> {
  template <class Mem>
  static void get(const Mem& mem, uint32_t at, int16_t* dst, uint8_t n) {
    mem.words(at, dst, n);
  }
};
}  // namespace detail

// dst[i] = the int16 at at + 2 i, i < n (n >= 1): a reader's optional
// `void words(uint32_t offset, int16_t* dst, uint8_t n) const` (one pass of ELPM Z+ on the
// AVR), else word by word.
template <class Mem>
inline void read_words(const Mem& mem, uint32_t at, int16_t* dst, uint8_t n) {
  detail::Block<detail::HasWords<Mem>::value>::get(mem, at, dst, n);
}

template <class Mem>
inline int32_t read_i32(const Mem& mem, uint32_t at) {
  return int32_t(uint32_t(read_u16(mem, at)) | (uint32_t(read_u16(mem, at + 2u)) << 16));
}

namespace detail {
template <bool>
struct Dot {
  template <class Mem>
  static int32_t get(const Mem& mem, uint32_t at, const int16_t* x, uint8_t n, int32_t acc) {
    for (uint8_t i = 0; i < n; ++i, at += 2u) acc += int32_t(read_i16(mem, at)) * int32_t(x[i]);
    return acc;
  }
};
template <>
struct Dot<true> {
  template <class Mem>
  static int32_t get(const Mem& mem, uint32_t at, const int16_t* x, uint8_t n, int32_t acc) {
    return mem.dot_i16(at, x, n, acc);
  }
};
}  // namespace detail

// acc + sum_i w_i x_i, the n int16 weights w_i stored from `at`; the sum must fit int32.
template <class Mem>
inline int32_t dot_i16(const Mem& mem, uint32_t at, const int16_t* x, uint8_t n, int32_t acc) {
  return detail::Dot<detail::HasDot<Mem>::value>::get(mem, at, x, n, acc);
}

namespace detail {
template <bool>
struct Layer {
  template <class Mem>
  static void get(const Mem& mem, uint32_t at, const int16_t* x, uint8_t n_in, uint8_t n_out, int32_t* sums) {
    uint32_t w_at = at + 4u * n_out;
    for (uint8_t o = 0; o < n_out; ++o, w_at += 2u * n_in) sums[o] = dot_i16(mem, w_at, x, n_in, read_i32(mem, at + 4u * o));
  }
};
template <>
struct Layer<true> {
  template <class Mem>
  static void get(const Mem& mem, uint32_t at, const int16_t* x, uint8_t n_in, uint8_t n_out, int32_t* sums) {
    mem.layer_i16(at, x, n_in, n_out, sums);
  }
};
}  // namespace detail

namespace detail {
template <bool>
struct TanhLayer {
  template <class Mem>
  static bool get(const Mem&, uint32_t, const int16_t*, uint8_t, uint8_t, int16_t*, const int16_t*, uint8_t) {
    return false;
  }
};
template <>
struct TanhLayer<true> {
  template <class Mem>
  static bool get(const Mem& mem, uint32_t at, const int16_t* x, uint8_t n_in, uint8_t n_out, int16_t* out,
                  const int16_t* table, uint8_t m) {
    mem.layer_tanh_i16(at, x, n_in, n_out, out, table, m);
    return true;
  }
};
}  // namespace detail

// A tanh layer's outputs in one call where the byte source has one (the firmware's
// layer_tanh_i16, for shifts 10..17, m = 2^(17 - shift)): false (nothing done) elsewhere.
template <class Mem>
inline bool layer_tanh(const Mem& mem, uint32_t at, const int16_t* x, uint8_t n_in, uint8_t n_out, int16_t* out,
                       const int16_t* table, uint8_t m) {
  return detail::TanhLayer<detail::HasTanhLayer<Mem>::value>::get(mem, at, x, n_in, n_out, out, table, m);
}

// One layer's sums: sums[o] = bias_o + sum_i w_oi x_i, the n_out int32 biases stored from
// `at`, then the n_out x n_in int16 weights (row o contiguous); every sum must fit int32.
template <class Mem>
inline void layer_sums(const Mem& mem, uint32_t at, const int16_t* x, uint8_t n_in, uint8_t n_out, int32_t* sums) {
  detail::Layer<detail::HasLayer<Mem>::value>::get(mem, at, x, n_in, n_out, sums);
}

// CRC-32 (IEEE 802.3) of bytes [0, n), bit by bit: no table to keep in RAM or flash.
template <class Mem>
uint32_t crc32(const Mem& mem, uint32_t n) {
  uint32_t crc = 0xFFFFFFFFu;
  for (uint32_t i = 0; i < n; ++i) {
    crc ^= mem.byte(i);
    for (uint8_t b = 0; b < 8; ++b) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return crc ^ 0xFFFFFFFFu;
}

enum LoadStatus : uint8_t {
  kLoadOk = 0,
  kLoadBadMagic,
  kLoadBadVersion,
  kLoadBadSize,
  kLoadBadChecksum,
  kLoadBadLayout,  // an offset, count or shift outside what the core handles
};

inline const char* describe(LoadStatus s) {
  switch (s) {
    case kLoadOk: return "ok";
    case kLoadBadMagic: return "not a zbar parameter set (magic)";
    case kLoadBadVersion: return "unsupported parameter-set version";
    case kLoadBadSize: return "size field inconsistent with the data";
    case kLoadBadChecksum: return "checksum mismatch";
    case kLoadBadLayout: return "offsets, counts or shifts outside the core's limits";
  }
  return "unknown";
}

}  // namespace fxcore
}  // namespace zbar
