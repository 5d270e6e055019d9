#include "zbar/firmware/export.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>


#include "firmware_interface.hpp"
#include "zbar/estimator_core/dynamic.hpp"
#include "zbar/kinematics/dynamics.hpp"
#include "zbar/kinematics/pose.hpp"
#include "zbar/kinematics/statics.hpp"

namespace zbar::firmware {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string num(double v) {
  std::ostringstream s;
  s << std::setprecision(9) << v;
  return s.str();
}

// Appends little-endian fields; runs fxcore::visit_header for the header.
struct ByteWriter {
  std::vector<std::uint8_t>& out;
  std::size_t at;
  void put(std::uint32_t v, int n) {
    for (int i = 0; i < n; ++i) {
      const auto b = std::uint8_t((v >> (8 * i)) & 0xFFu);
      if (at < out.size())
        out[at] = b;
      else
        out.push_back(b);
      ++at;
    }
  }
  void u8(std::uint8_t& x) { put(x, 1); }
  void i8(std::int8_t& x) { put(std::uint8_t(x), 1); }
  void u16(std::uint16_t& x) { put(x, 2); }
  void i32(std::int32_t& x) { put(std::uint32_t(x), 4); }
  void u32(std::uint32_t& x) { put(x, 4); }
};

std::uint16_t filter_q15(double cutoff_hz, double dt) {
  if (cutoff_hz <= 0.0) return 32768;
  const double a = 1.0 - std::exp(-2.0 * kPi * cutoff_hz * dt);
  return std::uint16_t(std::lround(a * 32768.0));
}


std::int32_t to_i32(double v, const std::string& what) {
  const double r = std::round(v);
  if (!(r >= -2147483648.0 && r <= 2147483647.0))
    throw std::invalid_argument("parameter set: " + what + " = " + num(v) + " does not fit 32 bits");
  return std::int32_t(r);
}

// The largest e with max_abs * 2^e <= 32767.
int int16_exponent(double max_abs) {
  if (max_abs <= 0.0) return 14;
  return int(std::floor(std::log2(32767.0 / max_abs)));
}

std::int16_t to_i16(double v, int e) {
  const double r = std::round(std::ldexp(v, e));
  return std::int16_t(std::max(-32767.0, std::min(32767.0, r)));
}

// Feature values in the core's Q formats: fraction bits and the decoded engineering unit.
int feature_frac(std::uint8_t id) {
  using namespace fxcore;
  switch (id) {
    case kFeatBoomHead: case kFeatBoomRod: case kFeatBoomDiff: case kFeatBucketHead: case kFeatBucketRod:
      return kPressureFrac;
    case kFeatBoomCyl: case kFeatBucketCyl: return kLengthFrac;
    case kFeatBoomVel: case kFeatBucketVel: return kVelocityFrac;
    case kFeatAccelX: case kFeatAccelY: return kAccelFrac;
    case kFeatStatic: case kFeatEq1: case kFeatDynamic: return kMassFrac;
  }
  return 0;
}

constexpr std::array<const char*, fxcore::kFeatureCount> kFeatureNames = {
    "boom_head_kPa", "boom_rod_kPa",  "boom_diff_kPa",  "bucket_head_kPa", "bucket_rod_kPa", "boom_cyl_mm",
    "bucket_cyl_mm", "boom_vel_mmps", "bucket_vel_mmps", "accel_x_mps2",   "accel_y_mps2",   "static_kg",
    "eq1_kg",        "dynamic_kg"};

std::uint8_t feature_id(const std::string& name) {
  for (std::size_t i = 0; i < kFeatureNames.size(); ++i)
    if (name == kFeatureNames[i]) return std::uint8_t(i);
  throw std::invalid_argument("model: feature '" + name + "' is not one the fixed-point core computes");
}

}  // namespace

Transducers transducers_of(const fxcore::Params& p) {
  Transducers t;
  auto r = [&](int j) { return TransducerRange{p.range_min_milli[j] / 1000.0, p.range_max_milli[j] / 1000.0}; };
  t.pressure_kPa = r(0);
  t.position_pct = r(4);
  t.accel_mps2 = r(6);
  return t;
}

TransducerRange Transducers::channel(int j) const {
  if (j < 4) return pressure_kPa;
  if (j < 6) return position_pct;
  return accel_mps2;
}

bool Transducers::IsValid(std::string* why) const {
  const std::pair<const char*, TransducerRange> all[] = {
      {"pressure_kPa", pressure_kPa}, {"position_pct", position_pct}, {"accel_mps2", accel_mps2}};
  for (const auto& [name, r] : all)
    if (!(std::isfinite(r.min) && std::isfinite(r.max) && r.max > r.min)) {
      if (why) *why = std::string("transducer range '") + name + "' = [" + num(r.min) + ", " + num(r.max) +
                      "]: needs finite min < max";
      return false;
    }
  return true;
}

bool ExportOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (boom_nodes < 2 || boom_nodes > 129) return fail("boom_nodes = " + std::to_string(boom_nodes) + ": needs 2..129");
  if (bucket_nodes < 2 || bucket_nodes > 129)
    return fail("bucket_nodes = " + std::to_string(bucket_nodes) + ": needs 2..129");
  if (dynamic_boom_nodes < 2 || dynamic_boom_nodes > 129)
    return fail("dynamic_boom_nodes = " + std::to_string(dynamic_boom_nodes) + ": needs 2..129");
  if (dynamic_bucket_nodes < 2 || dynamic_bucket_nodes > 129)
    return fail("dynamic_bucket_nodes = " + std::to_string(dynamic_bucket_nodes) + ": needs 2..129");
  if (!std::isfinite(boom_force_offset_N) || std::abs(boom_force_offset_N) > 1e7)
    return fail("boom_force_offset_N = " + num(boom_force_offset_N) + ": needs a finite offset within 1e7 N");
  // The range measure_span accepts (tare.hpp): a transducer's gain error, not a wrong weight.
  if (!(boom_force_gain >= 0.8 && boom_force_gain <= 1.25))
    return fail("boom_force_gain = " + num(boom_force_gain) + ": needs 0.8..1.25");
  return transducers.IsValid(why);
}

fxcore::Scale make_scale(double k) {
  if (!std::isfinite(k)) throw std::invalid_argument("parameter set: a scale factor is not finite");
  if (k == 0.0) return {0, 0};
  int s = 29 - int(std::floor(std::log2(std::abs(k))));
  if (s < 0) throw std::invalid_argument("parameter set: scale factor " + num(k) + " is too large for the core");
  // s = 1 (mod 8) where that costs at most 7 of the mantissa's bits (|m| >= 2^22): the
  // core's rounding shift by s is then a shift by whole bytes and one bit, which the AVR
  // does by moving registers instead of looping bit by bit.
  if (s >= 1 && s <= 57 + 7) s = std::min(57, s - (s - 1) % 8);
  if (s > 62) s = 62;
  double m = std::round(std::ldexp(k, s));
  if (std::abs(m) >= 2147483647.0) {  // the floor landed on a power of two's edge
    --s;
    m = std::round(std::ldexp(k, s));
  }
  return {std::int32_t(m), std::uint8_t(s)};
}

double scale_value(const fxcore::Scale& s) { return std::ldexp(double(s.m), -int(s.s)); }

std::uint16_t to_code(double value, const TransducerRange& r, bool& saturated) {
  const double c = std::round((value - r.min) / (r.max - r.min) * fxcore::kAdcMax);
  saturated = !(c > 0.0 && c < fxcore::kAdcMax);
  if (!(c > 0.0)) return 0;  // also NaN: the converter reads its bottom
  if (c >= fxcore::kAdcMax) return std::uint16_t(fxcore::kAdcMax);
  return std::uint16_t(c);
}

double from_code(double code, const TransducerRange& r) { return r.min + code * (r.max - r.min) / fxcore::kAdcMax; }

estimator::EstimatorModel static_model(const Model& machine, double input_cutoff_hz) {
  return estimator::make_parameter_free_model(estimator::Method::Static, machine.machine(), input_cutoff_hz);
}

std::size_t parameter_set_capacity() { return firmware::kParamsCapacity; }

estimator::EstimatorModel eq1_model(const Model& machine, double input_cutoff_hz) {
  return estimator::make_parameter_free_model(estimator::Method::ThesisEq1, machine.machine(), input_cutoff_hz);
}

std::vector<std::uint8_t> export_parameter_set(const Model& model, const estimator::EstimatorModel& est,
                                               const ExportOptions& options, ExportSummary* summary) {
  using namespace fxcore;
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument(why);
  if (!est.IsValid(&why)) throw std::invalid_argument("model: " + why);
  const std::string method_name(estimator::name(est.method));
  if (est.input_filter_order < 1 || est.input_filter_order > kMaxInputFilterOrder)
    throw std::invalid_argument("model: input_filter_order " + std::to_string(est.input_filter_order) +
                                ": the fixed-point core's input low-pass has 1 to " +
                                std::to_string(int(kMaxInputFilterOrder)) + " stages");
  const bool network = !est.layers.empty();
  if (network) {
    if (est.features.size() > std::size_t(kMaxFeatures))
      throw std::invalid_argument("model: " + std::to_string(est.features.size()) + " features, the core takes " +
                                  std::to_string(kMaxFeatures));
    if (est.layers.size() > std::size_t(kMaxLayers))
      throw std::invalid_argument("model: " + std::to_string(est.layers.size()) + " layers, the core takes " +
                                  std::to_string(kMaxLayers));
    for (const auto& l : est.layers)
      if (l.weights.rows() > kMaxWidth)
        throw std::invalid_argument("model: a layer of " + std::to_string(l.weights.rows()) +
                                    " neurons, the core takes " + std::to_string(kMaxWidth));
    if (est.layers.back().activation != estimator::Activation::Linear || est.layers.back().weights.rows() != 1)
      throw std::invalid_argument("model: the last layer must be linear with one output");
  } else if (est.features.size() != 1 ||
             (est.features[0] != estimator::Feature::StaticKg && est.features[0] != estimator::Feature::Eq1Kg &&
              est.features[0] != estimator::Feature::DynamicKg)) {
    throw std::invalid_argument("model: method '" + method_name + "' without a network is not one the core runs");
  }
  if (est.rest_gate_mmps != 0.0)
    throw std::invalid_argument("model: rest_gate_mmps " + std::to_string(est.rest_gate_mmps) +
                                ": the fixed-point core has no gate at rest");
  const bool eq1 = std::find(est.features.begin(), est.features.end(), estimator::Feature::Eq1Kg) != est.features.end();
  const bool dynamic_base = network && est.residual && estimator::residual_base(est) == estimator::Feature::DynamicKg;
  const bool dynamic = dynamic_base || std::find(est.features.begin(), est.features.end(), estimator::Feature::DynamicKg) !=
                                           est.features.end();
  const double sample_period_s = est.sample_period_s;
  const Machine& m = model.machine();
  const CylinderSpec& boom = m.boom_cylinder;
  const CylinderSpec& bucket = m.bucket_cylinder;

  Params p{};
  p.magic = kParamsMagic;
  p.version = kParamsVersion;
  SizeCounter sc;
  visit_header(sc, p);
  p.header_bytes = std::uint16_t(sc.bytes);
  p.method = network ? (est.residual ? (dynamic_base ? kMethodDynamicResidual : kMethodResidual) : kMethodNetwork)
            : eq1   ? kMethodEq1
            : dynamic ? kMethodDynamic
                      : kMethodStatic;
  p.input_filter_order = std::uint8_t(est.input_filter_order);
  p.flags = options.use_accelerometer ? kFlagAccelerometer : 0;
  p.input_a_q15 = filter_q15(est.input_cutoff_hz, sample_period_s);
  p.velocity_a_q15 = filter_q15(est.velocity_cutoff_hz, sample_period_s);
  // The weighing window (0: none): V in the velocity's Q12, T as rows, D as integer kg.
  if (est.hold_bucket_mmps > 0.0) {
    p.hold_velocity_q12 = to_i32(std::ldexp(est.hold_bucket_mmps, kVelocityFrac), "hold_bucket_mmps");
    if (p.hold_velocity_q12 < 1)
      throw std::invalid_argument("model: hold_bucket_mmps " + std::to_string(est.hold_bucket_mmps) +
                                  ": below the core's velocity step of 1/4096 mm/s");
    p.hold_rows = std::uint16_t(estimator::hold_window_rows(est));
    // A release below half a kg would round to 0, the core's "never": the core's smallest, 1 kg.
    p.hold_release_kg = to_i32(std::round(est.hold_release_kg), "hold_release_kg");
    if (est.hold_release_kg > 0.0 && p.hold_release_kg < 1) p.hold_release_kg = 1;
    // The release by persistence (0 rows: none): d as integer kg (at least 1, as D), P as rows.
    p.hold_persist_rows = std::uint16_t(estimator::hold_persist_rows(est));
    if (p.hold_persist_rows > 0) {
      p.hold_persist_kg = std::max<std::int32_t>(1, to_i32(std::round(est.hold_persist_kg), "hold_persist_kg"));
    }
  }

  // Filtered code (Q16) -> engineering value in the channel's Q format.
  const double per_code = 1.0 / kAdcMax;
  for (int j = 0; j < kChannelCount; ++j) {
    // The span as stored (thousandths), so that the host's conversion and the core agree.
    const TransducerRange given = options.transducers.channel(j);
    p.range_min_milli[j] = to_i32(given.min * 1000.0, std::string("range min of ") + kChannelNames[j]);
    p.range_max_milli[j] = to_i32(given.max * 1000.0, std::string("range max of ") + kChannelNames[j]);
    const TransducerRange r{p.range_min_milli[j] / 1000.0, p.range_max_milli[j] / 1000.0};
    double offset = r.min, gain = (r.max - r.min) * per_code;  // engineering units per code
    int frac = kPressureFrac;
    if (j == kBoomPos || j == kBucketPos) {
      const CylinderSpec& c = j == kBoomPos ? boom : bucket;
      const double sensor_offset =
          j == kBoomPos ? m.sensors.boom_stroke_offset_mm : m.sensors.bucket_stroke_offset_mm;
      offset = c.retracted_mm + c.stroke_mm * r.min / 100.0 + sensor_offset;  // mm
      gain = c.stroke_mm * (r.max - r.min) / 100.0 * per_code;
      frac = kLengthFrac;
    } else if (j == kAccelX || j == kAccelY) {
      frac = kAccelFrac;
    }
    p.channel[j].offset = to_i32(std::ldexp(offset, frac), std::string("offset of ") + kChannelNames[j]);
    p.channel[j].k = make_scale(std::ldexp(gain, frac - kCodeFrac));
  }
  p.inv_dt = make_scale(std::ldexp(1.0 / sample_period_s, kVelocityFrac - kLengthFrac));
  // kPa * mm^2 = mN.
  p.head_force = make_scale(std::ldexp(boom.count * boom.head_area_mm2() / 1000.0, kForceFrac - kPressureFrac));
  p.rod_force = make_scale(std::ldexp(boom.count * boom.rod_side_area_mm2() / 1000.0, kForceFrac - kPressureFrac));
  p.gravity_q16 = to_i32(std::ldexp(kStandardGravity, kAccelFrac), "gravity");
  // The tare in the force's own Q4 (1/16 N, about 0.002 kg of payload on zbar-15t); the span as
  // its reciprocal, a Scale like the areas (relative 2^-23), none for a gain of exactly 1.
  p.boom_force_offset_q4 = to_i32(std::ldexp(options.boom_force_offset_N, kForceFrac), "boom_force_offset_N");
  p.boom_force_inv_gain = options.boom_force_gain == 1.0 ? Scale{0, 0} : make_scale(1.0 / options.boom_force_gain);

  // Table over the true pin-to-pin lengths the cylinders can take, retracted to extended.
  Axis* axes[2] = {&p.boom_axis, &p.bucket_axis};
  const CylinderSpec* cyl[2] = {&boom, &bucket};
  const int nodes[2] = {options.boom_nodes, options.bucket_nodes};
  for (int a = 0; a < 2; ++a) {
    const double step = cyl[a]->stroke_mm / (nodes[a] - 1);
    axes[a]->origin = to_i32(std::ldexp(cyl[a]->retracted_mm, kLengthFrac), "table origin");
    axes[a]->inv_step = make_scale(std::ldexp(1.0 / step, kCellFrac - kLengthFrac));
    axes[a]->nodes = std::uint16_t(nodes[a]);
  }
  const std::size_t node_count = std::size_t(nodes[0]) * std::size_t(nodes[1]);
  std::vector<std::array<double, 4>> coef(node_count);
  std::vector<std::array<double, 2>> eq1_coef(eq1 ? node_count : 0);
  double max_l = 0.0, max_r = 0.0, max_eq1_rate = 0.0, max_eq1_bias = 0.0;
  for (int i = 0; i < nodes[0]; ++i)
    for (int k = 0; k < nodes[1]; ++k) {
      const double lb = boom.retracted_mm + boom.stroke_mm * i / (nodes[0] - 1);
      const double lk = bucket.retracted_mm + bucket.stroke_mm * k / (nodes[1] - 1);
      PoseData<double> d;
      if (solve_pose(model.geometry(), lb, lk, d) != PoseStatus::Ok)
        throw std::domain_error("table node (boom " + num(lb) + " mm, bucket " + num(lk) +
                                " mm): the linkage does not assemble there");
      solve_rates(model.geometry(), lb, lk, d);
      const auto c = boom_load_coefficients(m, d);
      auto& e = coef[std::size_t(i) * nodes[1] + k];
      e = {c.linkage_kg.x(), c.linkage_kg.y(), c.payload_rate.x(), c.payload_rate.y()};
      max_l = std::max({max_l, std::abs(e[0]), std::abs(e[1])});
      max_r = std::max({max_r, std::abs(e[2]), std::abs(e[3])});
      if (eq1) {
        // The reference study's equation 1 as in the double pipeline (estimator/README.md):
        // eq1_kg = F * rate - bias, rate = cross(D - A, unit(D - B)) / (g arm) kg/N,
        // bias = sum m_i (x_cg,i - x_A) / arm kg, arm = x_payload - x_A.
        const Vec2& A = d.joints[index(Joint::A)];
        const Vec2& B = d.joints[index(Joint::B)];
        const Vec2& D = d.joints[index(Joint::D)];
        const double arm = d.payload_cg.x() - A.x();
        if (!(arm > 1.0))
          throw std::invalid_argument("table node (boom " + num(lb) + " mm, bucket " + num(lk) + " mm): the payload is " +
                                  num(arm) + " mm ahead of A, eq1_kg has no lever there (needs > 1 mm)");
        double body_kgmm = 0.0;
        for (Body b : {Body::Boom, Body::BellCrank, Body::BucketLink, Body::Bucket})
          body_kgmm += m.bodies[index(b)].mass_kg * (d.cg[index(b)].x() - A.x());
        auto& q = eq1_coef[std::size_t(i) * nodes[1] + k];
        q = {cross<double>(D - A, (D - B).normalized()) / kStandardGravity / arm, body_kgmm / arm};
        max_eq1_rate = std::max(max_eq1_rate, std::abs(q[0]));
        max_eq1_bias = std::max(max_eq1_bias, std::abs(q[1]));
      }
    }
  p.linkage_exp = std::int8_t(std::clamp(int16_exponent(max_l), -27, 35));
  p.rate_exp = std::int8_t(std::clamp(int16_exponent(max_r), -15, 47));
  if (eq1) {
    // The finest of each, then eq1_shift = 4 + rate_exp - bias_exp brought into [0, 30] by
    // coarsening the finer one.
    int er = std::clamp(int16_exponent(max_eq1_rate), -15, 47), eb = std::clamp(int16_exponent(max_eq1_bias), -30, 40);
    if (4 + er - eb > 30) er = eb + 26;
    if (4 + er - eb < 0) eb = er + 4;
    p.eq1_rate_exp = std::int8_t(er);
    p.eq1_bias_exp = std::int8_t(eb);
  }

  // The dynamic inverse's table (dynamic.hpp) on its own axes over the same strokes: each
  // coefficient of zbar/kinematics/dynamics.hpp times (mm per code)^n / dt^2, n the number of
  // cylinder motions it multiplies (the core works on filtered code differences per sample).
  std::vector<std::array<double, kDynEntries>> dyn;
  std::array<double, 4> dyn_max{};
  if (dynamic) {
    Axis* daxes[2] = {&p.dyn_boom_axis, &p.dyn_bucket_axis};
    const int dnodes[2] = {options.dynamic_boom_nodes, options.dynamic_bucket_nodes};
    double mm_per_code[2];
    for (int a = 0; a < 2; ++a) {
      const double step = cyl[a]->stroke_mm / (dnodes[a] - 1);
      daxes[a]->origin = to_i32(std::ldexp(cyl[a]->retracted_mm, kLengthFrac), "dynamic table origin");
      daxes[a]->inv_step = make_scale(std::ldexp(1.0 / step, kCellFrac - kLengthFrac));
      daxes[a]->nodes = std::uint16_t(dnodes[a]);
      const int j = a == 0 ? kBoomPos : kBucketPos;
      mm_per_code[a] = cyl[a]->stroke_mm * (p.range_max_milli[j] - p.range_min_milli[j]) / 1000.0 / 100.0 / kAdcMax;
    }
    const double inv_dt2 = 1.0 / (sample_period_s * sample_period_s);
    const double gb = mm_per_code[0], gk = mm_per_code[1];
    for (int i = 0; i < dnodes[0]; ++i)
      for (int k = 0; k < dnodes[1]; ++k) {
        const double lb = boom.retracted_mm + boom.stroke_mm * i / (dnodes[0] - 1);
        const double lk = bucket.retracted_mm + bucket.stroke_mm * k / (dnodes[1] - 1);
        BoomDynamicCoefficients c;
        if (!boom_dynamic_coefficients(model, lb, lk, c))
          throw std::domain_error("dynamic table node (boom " + num(lb) + " mm, bucket " + num(lk) +
                                  " mm): the linkage does not assemble there");
        std::array<double, kDynEntries> e = {c.link_m[0] * gb, c.link_m[1] * gk, c.link_c[0] * gb * gb,
                                             c.link_c[1] * gb * gk, c.link_c[2] * gk * gk, c.pay_m[0] * gb,
                                             c.pay_m[1] * gk, c.pay_c[0] * gb * gb, c.pay_c[1] * gb * gk,
                                             c.pay_c[2] * gk * gk};
        for (double& v : e) v *= inv_dt2;
        for (int q = 0; q < kDynEntries; ++q) {
          const int g = q < 2 ? 0 : q < 5 ? 1 : q < 7 ? 2 : 3;
          dyn_max[g] = std::max(dyn_max[g], std::abs(e[q]));
        }
        dyn.push_back(e);
      }
    for (int g = 0; g < 4; ++g)
      p.dyn_exp[g] = std::int8_t(std::clamp(int16_exponent(dyn_max[g]), -int(kDynShiftBase[g]), 62 - int(kDynShiftBase[g])));
  }

  std::vector<std::uint8_t> out;
  ByteWriter w{out, 0};
  visit_header(w, p);  // placeholders for the offsets, rewritten below
  p.table_offset = std::uint32_t(out.size());
  for (const auto& e : coef) {
    std::uint16_t q[4] = {std::uint16_t(to_i16(e[0], p.linkage_exp)), std::uint16_t(to_i16(e[1], p.linkage_exp)),
                          std::uint16_t(to_i16(e[2], p.rate_exp)), std::uint16_t(to_i16(e[3], p.rate_exp))};
    for (auto& v : q) w.u16(v);
  }
  if (eq1) {
    p.eq1_offset = std::uint32_t(out.size());
    for (const auto& e : eq1_coef) {
      std::uint16_t q[2] = {std::uint16_t(to_i16(e[0], p.eq1_rate_exp)), std::uint16_t(to_i16(e[1], p.eq1_bias_exp))};
      for (auto& v : q) w.u16(v);
    }
  }

  if (dynamic) {
    p.dyn_offset = std::uint32_t(out.size());
    for (const auto& e : dyn)
      for (int q = 0; q < kDynEntries; ++q) {
        const int g = q < 2 ? 0 : q < 5 ? 1 : q < 7 ? 2 : 3;
        std::uint16_t v = std::uint16_t(to_i16(e[q], p.dyn_exp[g]));
        w.u16(v);
      }
  }

  if (network) {
    const estimator::EstimatorModel& n = est;
    p.feature_count = std::uint8_t(n.features.size());
    p.layer_count = std::uint8_t(n.layers.size());
    for (std::size_t i = 0; i < n.features.size(); ++i) {
      const std::string fname(estimator::name(n.features[i]));
      const std::uint8_t id = feature_id(fname);
      if (!options.use_accelerometer && (id == kFeatAccelX || id == kFeatAccelY))
        throw std::invalid_argument("model: feature '" + fname + "' needs the accelerometer");
      const estimator::Range r = n.input_scaling[i];
      // u = -1 + 2 (v - min) / (max - min), v in its Q format -> Q12; u = 0 when max == min.
      p.feature_id[i] = id;
      if (r.max > r.min) {
        const double half = 0.5 * (r.max - r.min), mid = 0.5 * (r.max + r.min);
        p.feature_scale[i].offset = to_i32(-mid / half * (1 << kFeatureFrac), "feature offset");
        p.feature_scale[i].k = make_scale(std::ldexp(1.0 / half, kFeatureFrac - feature_frac(id)));
      } else {
        p.feature_scale[i] = {0, {0, 0}};
      }
    }
    const double out_half = 0.5 * (n.output_scaling.max - n.output_scaling.min);
    const double out_mid = 0.5 * (n.output_scaling.max + n.output_scaling.min);
    p.output.offset = to_i32(std::ldexp(out_mid, kMassFrac), "output offset");
    p.output.k = make_scale(std::ldexp(out_half, kMassFrac - kFeatureFrac));

    p.network_offset = std::uint32_t(out.size());
    double max_input = 2.0 * (1 << kFeatureFrac);  // features held in [-2, 2]
    for (const auto& layer : n.layers) {
      const double max_w = layer.weights.cwiseAbs().maxCoeff();
      // Weights Q(e) int16, biases Q(e + 12) int32, accumulated in int32 by the core: take
      // the finest e whose worst neuron sum |b| + sum |w| max|x| stays below 2^31.
      int e = std::clamp(int16_exponent(max_w), 0, 18);
      auto worst_sum = [&](int ex) {
        double worst = 0.0;
        for (Eigen::Index o = 0; o < layer.weights.rows(); ++o) {
          double sum = std::abs(std::round(std::ldexp(layer.biases[o], ex + kFeatureFrac)));
          for (Eigen::Index i = 0; i < layer.weights.cols(); ++i)
            sum += std::abs(std::round(std::ldexp(layer.weights(o, i), ex))) * max_input;
          worst = std::max(worst, sum);
        }
        return worst;
      };
      while (e > 0 && worst_sum(e) >= 2147483647.0) --e;
      if (worst_sum(e) >= 2147483647.0)
        throw std::invalid_argument("model: a neuron's weighted sum can exceed 32 bits even at Q0 weights");
      const bool tanh = layer.activation == estimator::Activation::Tanh;
      max_input = tanh ? double(1 << kFeatureFrac) : 32767.0;
      std::uint8_t header[4] = {std::uint8_t(layer.weights.cols()), std::uint8_t(layer.weights.rows()),
                                std::uint8_t(tanh ? kTanh : kLinear), std::uint8_t(e)};
      for (auto& b : header) w.u8(b);
      for (Eigen::Index o = 0; o < layer.biases.size(); ++o) {
        std::int32_t q = to_i32(std::ldexp(layer.biases[o], e + kFeatureFrac), "layer bias");
        w.i32(q);
      }
      for (Eigen::Index o = 0; o < layer.weights.rows(); ++o)
        for (Eigen::Index i = 0; i < layer.weights.cols(); ++i) {
          const double v = layer.weights(o, i);
          if (std::abs(v) * std::ldexp(1.0, e) > 32767.5)
            throw std::invalid_argument("model: weight " + num(v) + " is too large for 16 bits");
          std::uint16_t q = std::uint16_t(to_i16(v, e));
          w.u16(q);
        }
    }
    p.tanh_offset = std::uint32_t(out.size());
    for (int k = 0; k < kTanhEntries; ++k) {
      std::uint16_t q = std::uint16_t(std::int16_t(std::lround(std::tanh(k / 32.0) * (1 << kFeatureFrac))));
      w.u16(q);
    }
  }
  p.total_bytes = std::uint32_t(out.size() + 4);
  ByteWriter header{out, 0};
  visit_header(header, p);
  const ByteSpan span{out.data(), out.size()};
  std::uint32_t crc = crc32(span, std::uint32_t(out.size()));
  ByteWriter tail{out, out.size()};
  tail.u32(crc);
  if (out.size() > firmware::kParamsCapacity)
    throw std::invalid_argument("parameter set of " + std::to_string(out.size()) +
                                " bytes exceeds the firmware's " + std::to_string(firmware::kParamsCapacity) +
                                "-byte flash region (fewer table nodes?)");
  if (summary) {
    summary->method = method_name;
    summary->bytes = out.size();
    summary->crc32 = crc;
    summary->linkage_exp = p.linkage_exp;
    summary->rate_exp = p.rate_exp;
    summary->max_linkage_kg = max_l;
    summary->max_payload_rate = max_r;
    summary->eq1 = eq1;
    summary->eq1_rate_exp = p.eq1_rate_exp;
    summary->eq1_bias_exp = p.eq1_bias_exp;
    summary->max_eq1_rate = max_eq1_rate;
    summary->max_eq1_bias_kg = max_eq1_bias;
    summary->filter_order = est.input_filter_order;
    summary->hold_velocity_q12 = p.hold_velocity_q12;
    summary->hold_rows = p.hold_rows;
    summary->hold_release_kg = p.hold_release_kg;
    summary->hold_persist_kg = p.hold_persist_kg;
    summary->hold_persist_rows = p.hold_persist_rows;
    summary->boom_force_offset_N = std::ldexp(double(p.boom_force_offset_q4), -kForceFrac);
    summary->boom_force_gain = p.boom_force_inv_gain.m == 0 ? 1.0 : 1.0 / scale_value(p.boom_force_inv_gain);
    summary->dynamic = dynamic;
    for (int g = 0; g < 4; ++g) {
      summary->dynamic_exp[g] = p.dyn_exp[g];
      summary->dynamic_max[g] = dyn_max[g];
    }
  }
  return out;
}

std::string ExportSummary::BriefReport() const {
  std::ostringstream s;
  s << "parameter set: method " << method << ", " << bytes << " bytes, crc32 0x" << std::hex << std::setw(8)
    << std::setfill('0') << crc32 << std::dec << "; tables linkage_kg Q" << linkage_exp << " (max " << num(max_linkage_kg)
    << " kg), payload_rate Q" << rate_exp << " (max " << num(max_payload_rate) << ")";
  if (eq1)
    s << "; eq1 rate Q" << eq1_rate_exp << " (max " << num(max_eq1_rate) << " kg/N), bias Q" << eq1_bias_exp << " (max "
      << num(max_eq1_bias_kg) << " kg)";
  if (filter_order != 1) s << "; input low-pass " << filter_order << " stages";
  if (hold_velocity_q12 > 0)
    s << "; weighing window " << num(std::ldexp(double(hold_velocity_q12), -12)) << " mm/s, " << hold_rows
      << " rows, release " << hold_release_kg << " kg";
  if (hold_velocity_q12 > 0 && hold_persist_rows > 0)
    s << ", or " << hold_persist_kg << " kg for " << hold_persist_rows << " rows";
  if (boom_force_offset_N != 0.0 || boom_force_gain != 1.0) {
    s << "; tare " << num(boom_force_offset_N) << " N";
    if (boom_force_gain != 1.0) s << ", span gain " << num(boom_force_gain);
  }
  if (dynamic)
    s << "; dynamic table link_m Q" << dynamic_exp[0] << " (max " << num(dynamic_max[0]) << "), link_c Q"
      << dynamic_exp[1] << " (max " << num(dynamic_max[1]) << "), pay_m Q" << dynamic_exp[2] << " (max "
      << num(dynamic_max[2]) << "), pay_c Q" << dynamic_exp[3] << " (max " << num(dynamic_max[3])
      << ") per filtered code difference, dt folded in";
  s << "\n";
  return s.str();
}

std::string parameter_set_header(const std::vector<std::uint8_t>& bytes, const std::string& name) {
  std::ostringstream s;
  s << "// Generated by `zbar export-estimator`: a zbar.estimator-params/1 parameter set.\n#pragma once\n#include "
       "<stdint.h>\n\nstatic const uint32_t "
    << name << "_size = " << bytes.size() << "u;\nstatic const uint8_t " << name << "[" << bytes.size() << "] = {";
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    if (i % 16 == 0) s << "\n   ";
    s << " 0x" << std::hex << std::setw(2) << std::setfill('0') << int(bytes[i]) << std::dec << ",";
  }
  s << "\n};\n";
  return s.str();
}

}  // namespace zbar::firmware
