// The fixed-point core on the host: its arithmetic, the parameter set, the static and
// network pipelines against the same pipeline in double, the no-overflow argument over
// the whole ADC input box, and saturation reported by status.
#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <filesystem>
#include <functional>
#include <random>
#include <cstdio>
#include <cstdlib>

#include <unistd.h>

#include <gtest/gtest.h>

#include "firmware_test_support.hpp"
#include "zbar/estimator_core/estimator.hpp"

namespace zbar::test {
namespace {

using fxcore::Params;
using firmware::ByteSpan;

constexpr double kFullScaleKg = 6750.0;

// Exact reference of round(x * m / 2^s), half away from zero, in long double (64-bit mantissa).
std::int64_t exact_scale(std::int64_t x, std::int64_t m, int s) {
  const long double v = static_cast<long double>(x) * static_cast<long double>(m) / std::ldexp(1.0L, s);
  return static_cast<std::int64_t>(v >= 0 ? std::floor(v + 0.5L) : -std::floor(-v + 0.5L));
}

TEST(FirmwareCoreArithmetic, ScaleIsExactlyRoundedAndSaturates) {
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<std::int32_t> any(INT32_MIN, INT32_MAX);
  std::uniform_int_distribution<int> shift(0, 40);
  for (int i = 0; i < 20000; ++i) {
    // Mantissas of 30 bits are what make_scale produces; values small enough for long double exactness.
    const std::int32_t x = any(rng) >> (i % 8);
    const fxcore::Scale k{any(rng) >> 1, std::uint8_t(shift(rng))};
    fxcore::Saturation sat{false};
    const std::int32_t got = fxcore::scale(x, k, sat);
    const std::int64_t want = exact_scale(x, k.m, k.s);
    if (want > INT32_MAX || want < INT32_MIN) {
      EXPECT_TRUE(sat.hit);
      EXPECT_EQ(got, want > 0 ? INT32_MAX : INT32_MIN);
    } else {
      ASSERT_EQ(got, want) << x << " * " << k.m << " / 2^" << int(k.s);
      EXPECT_FALSE(sat.hit);
    }
  }
  fxcore::Saturation sat{false};
  EXPECT_EQ(fxcore::round_shift64(-3, 1), -2);  // -1.5 -> -2: half away from zero
  EXPECT_EQ(fxcore::round_shift64(3, 1), 2);
  EXPECT_EQ(fxcore::divide_shifted(-7, 2, 0, sat), -4);  // -3.5 -> -4
  EXPECT_EQ(fxcore::divide_shifted(7, 2, 0, sat), 4);
  EXPECT_FALSE(sat.hit);
}

// The AVR-friendly primitives (32-bit halves, byte-wise shifts) against plain int64 arithmetic.
// The saturation test that stands in for a quotient nobody reads says exactly what the
// division's flag says: on the int32 edges of the rounded quotient and on random values.
TEST(FirmwareCoreArithmetic, DivisionSaturationPredicateMatchesTheDivision) {
  std::mt19937_64 rng(11);
  std::vector<std::pair<std::int32_t, std::int32_t>> cases;
  const std::int32_t dens[] = {1 << 14, (1 << 14) + 1, 3, 65535, 65536, 65537, 123457, 1 << 20, 0x7FFFFFFF, 0x40000001};
  for (const std::int32_t d : dens)
    for (const std::int64_t k : {std::int64_t(1) << 31, (std::int64_t(1) << 31) + 1, (std::int64_t(1) << 31) - 1}) {
      // num near (k -+ 1/2) d / 2^16, both signs.
      const std::int64_t base = ((2 * k - 1) * std::int64_t(d)) >> 17;
      for (std::int64_t delta = -2; delta <= 2; ++delta) {
        const std::int64_t n = base + delta;
        if (n >= 0 && n <= std::int64_t(fxcore::kInt32Max)) {
          cases.push_back({std::int32_t(n), d});
          cases.push_back({std::int32_t(-n), d});
        }
      }
    }
  cases.push_back({fxcore::kInt32Min, 1 << 14});
  cases.push_back({fxcore::kInt32Min, 0x7FFFFFFF});
  cases.push_back({fxcore::kInt32Max, 0x7FFFFFFF});
  for (int i = 0; i < 200000; ++i) {
    const int bits = int(rng() % 32);
    const std::int32_t n = std::int32_t(std::uint32_t(rng()) >> (31 - bits) >> 1) * ((rng() & 1) ? -1 : 1);
    const std::int32_t d = std::int32_t(std::max<std::uint32_t>(1u, std::uint32_t(rng()) >> (1 + rng() % 31)));
    cases.push_back({n, d});
  }
  int saturating = 0;
  for (const auto& [n, d] : cases) {
    fxcore::Saturation sat{false};
    fxcore::divide_shifted(n, d, 16, sat);
    ASSERT_EQ(fxcore::divide_shifted16_saturates(n, d), sat.hit) << n << " / " << d;
    saturating += sat.hit;
  }
  EXPECT_GT(saturating, 100);
}

// divide_shifted against exact 128-bit arithmetic: round(n 2^s / d) half away from zero,
// saturated (flagged) outside int32; every s the core allows, quotients of every size.
TEST(FirmwareCoreArithmetic, DivideShiftedEqualsTheExactRoundedQuotient) {
  std::mt19937_64 rng(23);
  for (int i = 0; i < 300000; ++i) {
    const int bits = int(rng() % 32);
    std::int32_t n = std::int32_t(std::uint32_t(rng()) >> (31 - bits) >> 1) * ((rng() & 1) ? -1 : 1);
    if (i % 1000 == 0) n = (i % 2000 == 0) ? fxcore::kInt32Min : fxcore::kInt32Max;
    const std::int32_t d = std::int32_t(std::max<std::uint32_t>(1u, std::uint32_t(rng()) >> (1 + rng() % 31)));
    const std::uint8_t s = std::uint8_t(rng() % 31);
    const unsigned __int128 mag = std::uint64_t(n < 0 ? -std::int64_t(n) : std::int64_t(n));
    const unsigned __int128 r = ((mag << (s + 1)) + std::uint64_t(d)) / (2u * std::uint64_t(d));  // half up
    const unsigned __int128 limit = n < 0 ? (unsigned __int128)1 << 31 : (unsigned __int128)fxcore::kInt32Max;
    fxcore::Saturation sat{false};
    const std::int32_t got = fxcore::divide_shifted(n, d, s, sat);
    if (r > limit) {
      ASSERT_TRUE(sat.hit) << n << " 2^" << int(s) << " / " << d;
      ASSERT_EQ(got, n < 0 ? fxcore::kInt32Min : fxcore::kInt32Max);
    } else {
      ASSERT_FALSE(sat.hit) << n << " 2^" << int(s) << " / " << d;
      ASSERT_EQ(got, n < 0 ? std::int32_t(-std::int64_t(r)) : std::int32_t(r)) << n << " 2^" << int(s) << " / " << d;
    }
  }
}

TEST(FirmwareCoreArithmetic, HalvesAndByteShiftsEqualTheInt64Forms) {
  std::mt19937_64 rng(17);
  std::uniform_int_distribution<std::uint32_t> u32;
  std::uniform_int_distribution<int> bits(0, 31), shift(0, 62);
  auto any32 = [&] { return std::int32_t(u32(rng) >> std::max(1, bits(rng))) * (u32(rng) & 1 ? 1 : -1); };
  for (int i = 0; i < 50000; ++i) {
    const std::uint32_t a = u32(rng) >> bits(rng), b = u32(rng) >> bits(rng);
    const fxcore::U64 p = fxcore::mul_u32(a, b);
    ASSERT_EQ((std::uint64_t(p.hi) << 32) | p.lo, std::uint64_t(a) * b) << a << " * " << b;
    const std::uint8_t s = std::uint8_t(bits(rng));
    ASSERT_EQ(fxcore::shr32(a, s), a >> s);
    ASSERT_EQ(fxcore::shl32(a, s), std::uint32_t(a << s));
    const std::int32_t x = any32(), y = any32(), c = any32() >> 1, d = any32() >> 1;
    if (s >= 1) ASSERT_EQ(fxcore::round_shift32(x, s), fxcore::round_shift64(x, s)) << x << " >> " << int(s);
    // dot2_shifted: |x c + y d| < 2^62 by the halved operands.
    const std::uint8_t t = std::uint8_t(shift(rng));
    fxcore::Saturation s1{false}, s2{false};
    const std::int32_t got = fxcore::dot2_shifted(x, c, y, d, t, s1);
    const std::int32_t want = fxcore::saturate32(fxcore::round_shift64(std::int64_t(x) * c + std::int64_t(y) * d, t), s2);
    ASSERT_EQ(got, want) << x << "*" << c << " + " << y << "*" << d << " >> " << int(t);
    ASSERT_EQ(s1.hit, s2.hit);
    // mul_q15 and lowpass: round(x w / 2^15) as the generic scale gives it.
    const std::uint16_t w = std::uint16_t(u32(rng) & 0xFFFF);
    fxcore::Saturation s3{false}, s4{false};
    ASSERT_EQ(fxcore::mul_q15(x, w, s3), fxcore::scale(x, fxcore::Scale{w, 15}, s4)) << x << " * " << w;
    ASSERT_EQ(s3.hit, s4.hit);
  }
}

TEST(FirmwareCoreArithmetic, MakeScaleKeepsTwentyThreeBitsOfTheFactorOnAByteAlignedShift) {
  for (double k : {1.0, 0.01234, 9.80665 * 65536, 1.0 / 3.0, -2.5e-7, 12345.678, 0.75, 3.0e-4}) {
    const fxcore::Scale s = firmware::make_scale(k);
    EXPECT_NEAR(firmware::scale_value(s) / k, 1.0, std::ldexp(1.0, -23)) << k;
    EXPECT_GE(std::abs(s.m), 1 << 22) << k;
    EXPECT_LT(std::abs(s.m), 1 << 30) << k;
    EXPECT_EQ(s.s % 8, 1) << k << ": the rounding shift by s - 1 is by whole bytes";
  }
}

TEST(FirmwareCoreArithmetic, LowPassStaysBetweenStateAndInput) {
  std::mt19937 rng(5);
  std::uniform_int_distribution<std::int32_t> v(0, 4095 << 16);
  std::uniform_int_distribution<int> a(0, 32768);
  for (int i = 0; i < 20000; ++i) {
    const std::int32_t y = v(rng), x = v(rng);
    fxcore::Saturation sat{false};
    const std::int32_t out = fxcore::lowpass(y, x, std::uint16_t(a(rng)), sat);
    EXPECT_GE(out, std::min(x, y));
    EXPECT_LE(out, std::max(x, y));
  }
}

TEST(FirmwareParameterSet, RoundTripsAndRejectsDamage) {
  const Model model = default_model();
  std::vector<std::uint8_t> bytes = static_params(model);
  const Params p = firmware::read_parameter_header(bytes, "<set>");
  EXPECT_EQ(p.version, 6);
  EXPECT_EQ(p.header_bytes, 442);  // as estimator/firmware/README.md says
  EXPECT_EQ(p.total_bytes, bytes.size());
  EXPECT_EQ(p.boom_axis.nodes, 49);
  EXPECT_EQ(p.method, fxcore::kMethodStatic);
  EXPECT_LE(bytes.size(), firmware::parameter_set_capacity());

  auto load = [](const std::vector<std::uint8_t>& b) {
    const ByteSpan span{b.data(), b.size()};
    fxcore::Estimator<ByteSpan> e;
    return e.load(span);
  };
  EXPECT_EQ(load(bytes), fxcore::kLoadOk);
  auto flipped = bytes;
  flipped[p.table_offset + 100] ^= 0x10;
  EXPECT_EQ(load(flipped), fxcore::kLoadBadChecksum);
  auto version = bytes;
  version[4] = 2;  // a version 2 set (before the filter order and the dynamic table) is refused, not misread
  EXPECT_EQ(load(version), fxcore::kLoadBadVersion);
  auto version4 = bytes;
  version4[4] = 4;  // a version 4 set (before the release by persistence) likewise
  EXPECT_EQ(load(version4), fxcore::kLoadBadVersion);
  auto version5 = bytes;
  version5[4] = 5;  // a version 5 set (before the tare and the span) likewise
  EXPECT_EQ(load(version5), fxcore::kLoadBadVersion);
  EXPECT_EQ(p.boom_force_offset_q4, 0);  // untared: no offset, no span's product
  EXPECT_EQ(p.boom_force_inv_gain.m, 0);
  EXPECT_THROW(
      {
        try {
          firmware::read_parameter_header(version, "old.bin");
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("old.bin: unsupported parameter-set version 2"), std::string::npos)
              << e.what();
          throw;
        }
      },
      std::invalid_argument);
  auto magic = bytes;
  magic[0] = 'X';
  EXPECT_EQ(load(magic), fxcore::kLoadBadMagic);
  auto truncated = bytes;
  truncated.resize(bytes.size() - 10);
  EXPECT_THROW(firmware::read_parameter_header(truncated, "<set>"), std::invalid_argument);

  const ByteSpan span{magic.data(), magic.size()};
  fxcore::Estimator<ByteSpan> e;
  e.load(span);
  const std::uint16_t codes[8] = {1000, 1000, 1000, 1000, 2000, 2000, 2048, 2560};
  EXPECT_EQ(e.update(codes).status, fxcore::kStatusNoParams);
}

// Fixed point against the same pipeline in double on the values the codes decode to, so the
// difference is the core's arithmetic: tables, Q formats, the tanh table, integer kg.
struct Comparison {
  double p95 = 0.0, max = 0.0;  // of |fixed - double|
  double mean = 0.0;            // of fixed - double, signed: a biased rounding shows here first
  std::size_t rows = 0;
};
// The yardstick is the estimator's own double-precision pipeline (zbar::estimator::Pipeline).
// With a tare (offset N, gain), the double pipeline gets the same as zbar estimate --tare does.
// `code_shift` (codes, per channel) moves the values the double pipeline reads off the codes'
// decoded values: the bias test uses it to show that a half-LSB error in the converters' model
// would fail its bound.
Comparison compare(const Model& model, const std::vector<std::uint8_t>& bytes, const estimator::EstimatorModel& est,
                   const estimator::SensorLog& log, bool accelerometer, double tare_N = 0.0, double gain = 1.0,
                   const std::array<double, 8>& code_shift = {}) {
  const Params p = firmware::read_parameter_header(bytes, "<set>");
  const firmware::CodedLog coded = firmware::to_codes(p, log);
  const firmware::LogRun run = firmware::run_on_host(bytes, coded);
  const estimator::Pipeline reference(model, est, accelerometer, tare_N, gain);
  estimator::PipelineState state = reference.make_state();
  const firmware::Transducers t = firmware::transducers_of(p);
  std::vector<double> diff;
  double signed_sum = 0.0;
  for (std::size_t i = 0; i < coded.codes.size(); ++i) {
    const estimator::Estimate d = reference.update(decoded_row(coded.codes[i], t, code_shift), state);
    EXPECT_EQ(d.status, estimator::EstimateStatus::Ok) << "row " << i;
    EXPECT_EQ(run.estimates[i].status & (fxcore::kStatusSaturated | fxcore::kStatusCannotLift), 0) << "row " << i;
    diff.push_back(std::abs(double(run.estimates[i].payload_kg) - d.payload_kg));
    signed_sum += double(run.estimates[i].payload_kg) - d.payload_kg;
    if (std::getenv("ZBAR_FW_DEBUG") && i % 50 == 0)
      std::printf("row %zu fixed %d double %.2f static_double %.2f\n", i, run.estimates[i].payload_kg, d.payload_kg,
                  d.features[estimator::index(estimator::Feature::StaticKg)]);
  }
  std::sort(diff.begin(), diff.end());
  Comparison c;
  c.rows = diff.size();
  c.p95 = diff[std::size_t(0.95 * double(diff.size() - 1))];
  c.max = diff.back();
  c.mean = signed_sum / double(diff.size());
  return c;
}

TEST(FirmwareCoreAccuracy, StaticWithinATenthOfAPercentOfFullScaleOfTheDoublePipeline) {
  const Model model = default_model();
  for (bool accel : {true, false}) {
    const auto bytes = static_params(model, accel);
    for (double payload : {0.0, 3436.0, 5563.0, 6750.0}) {
      SyntheticLogOptions o;
      o.payload_kg = payload;
      o.phase = payload / 1000.0;
      o.accel_scale = accel ? 1.0 : 0.0;
      const Comparison c = compare(model, bytes, firmware::static_model(model), log_of(model, o), accel);
      EXPECT_LE(c.p95, 0.001 * kFullScaleKg) << "payload " << payload << " accel " << accel;
      EXPECT_LE(c.max, 0.003 * kFullScaleKg) << "payload " << payload << " accel " << accel;
      std::printf("static, %s, payload %.0f kg: |fixed - double| p95 %.2f kg, max %.2f kg over %zu rows\n",
                  accel ? "accelerometer" : "f = g", payload, c.p95, c.max, c.rows);
      RecordProperty("static_p95_kg_" + std::to_string(int(payload)) + (accel ? "_accel" : "_g"), std::to_string(c.p95));
    }
  }
}

TEST(FirmwareCoreAccuracy, NetworkResidualWithinATenthOfAPercentOfFullScaleOfTheDoublePipeline) {
  const Model model = default_model();
  const estimator::EstimatorModel net = residual_network(model);
  const auto bytes = firmware::export_parameter_set(model, net, firmware::ExportOptions{});
  for (double payload : {0.0, 3945.0, 6750.0}) {
    SyntheticLogOptions o;
    o.payload_kg = payload;
    o.phase = 0.3 + payload / 2000.0;
    const Comparison c = compare(model, bytes, net, log_of(model, o), true);
    std::printf("residual network, payload %.0f kg: |fixed - double| p95 %.2f kg, max %.2f kg over %zu rows\n", payload,
                c.p95, c.max, c.rows);
    EXPECT_LE(c.p95, 0.001 * kFullScaleKg) << "payload " << payload;
  }
}

TEST(FirmwareCoreAccuracy, ThesisEq1WithinATenthOfAPercentOfFullScaleOfTheDoublePipeline) {
  const Model model = default_model();
  const auto bytes = eq1_params(model);
  const Params p = firmware::read_parameter_header(bytes, "<set>");
  EXPECT_EQ(p.method, fxcore::kMethodEq1);
  EXPECT_GT(p.eq1_offset, p.table_offset);
  for (double payload : {0.0, 3436.0, 5563.0, 6750.0}) {
    SyntheticLogOptions o;
    o.payload_kg = payload;
    o.phase = 0.2 + payload / 1500.0;
    const Comparison c = compare(model, bytes, firmware::eq1_model(model), log_of(model, o), true);
    std::printf("thesis-eq1, payload %.0f kg: |fixed - double| p95 %.2f kg, max %.2f kg over %zu rows\n", payload, c.p95,
                c.max, c.rows);
    EXPECT_LE(c.p95, 0.001 * kFullScaleKg) << "payload " << payload;
    EXPECT_LE(c.max, 0.003 * kFullScaleKg) << "payload " << payload;
  }
}

TEST(FirmwareCoreAccuracy, HybridNetworkOnEq1WithinATenthOfAPercentOfFullScaleOfTheDoublePipeline) {
  const Model model = default_model();
  const estimator::EstimatorModel net = hybrid_network(model);
  const auto bytes = firmware::export_parameter_set(model, net, firmware::ExportOptions{});
  const Params p = firmware::read_parameter_header(bytes, "<set>");
  EXPECT_EQ(p.method, fxcore::kMethodNetwork);
  EXPECT_EQ(p.feature_id[4], fxcore::kFeatEq1);
  for (double payload : {0.0, 3945.0, 6750.0}) {
    SyntheticLogOptions o;
    o.payload_kg = payload;
    o.phase = 0.9 + payload / 2500.0;
    const Comparison c = compare(model, bytes, net, log_of(model, o), true);
    std::printf("hybrid-accel-shaped network, payload %.0f kg: |fixed - double| p95 %.2f kg, max %.2f kg over %zu rows\n",
                payload, c.p95, c.max, c.rows);
    EXPECT_LE(c.p95, 0.001 * kFullScaleKg) << "payload " << payload;
  }
}

// The core's systematic error against the double pipeline on the decoded values: the signed
// mean of fixed - double, which the p95 and max bounds above let through (a truncation toward
// -inf in a shift, a half-LSB offset in the converters' model, one-sided table interpolation
// move every row the same way by less than the p95 bound). The bound is 0.25 kg + 2e-4 x the
// payload: 0.25 kg is half of the output's rounding error (integer kg, uniform in +-0.5 kg,
// mean 0), so an output truncated instead of rounded (-0.5 kg) fails it at 0 kg; the payload
// term is 1.5 x the bias of the tables' linear interpolation, which grows with the payload
// (static: +0.13 kg at 0 kg, +0.49 at 3,945, +0.90 at 6,750 with 49 nodes a cylinder, and
// +0.53, +1.76, +3.36 with 25: four times for half the nodes, so the interpolation's second
// order, not a rounding; checked below). The test shows its power too: the double pipeline reading the codes
// half an LSB high on the boom head channel (the converters' model off by half an LSB) moves
// the mean by 2.5 to 3.5 kg, beyond the bound, for every pipeline that reads static_kg or eq1
// (the hybrid's random network reads the pressure through small weights: 0.2 to 0.3 kg, not
// checked). The walk-through's 17 kg between firmware-run and zbar estimate was not the core's
// (README "Where to start").
TEST(FirmwareCoreAccuracy, SignedMeanDifferenceFromTheDoublePipelineIsNotABias) {
  const Model model = default_model();
  const estimator::EstimatorModel residual = residual_network(model);
  const estimator::EstimatorModel hybrid = hybrid_network(model);
  struct Case {
    const char* name;
    std::vector<std::uint8_t> bytes;
    estimator::EstimatorModel est;
    bool reads_boom_head;  // through static_kg or eq1 at their own gain
  };
  const Case cases[] = {
      {"static", static_params(model), firmware::static_model(model), true},
      {"thesis-eq1", eq1_params(model), firmware::eq1_model(model), true},
      {"residual network", firmware::export_parameter_set(model, residual, firmware::ExportOptions{}), residual, true},
      {"hybrid network", firmware::export_parameter_set(model, hybrid, firmware::ExportOptions{}), hybrid, false},
  };
  std::array<double, 8> half_lsb_boom_head{};
  half_lsb_boom_head[fxcore::kBoomHead] = 0.5;
  for (const Case& k : cases) {
    for (double payload : {0.0, 3945.0, 6750.0}) {
      SyntheticLogOptions o;
      o.payload_kg = payload;
      o.phase = 0.7 + payload / 1700.0;
      o.duration_s = 30.0;
      const estimator::SensorLog log = log_of(model, o);
      const double bound = 0.25 + 2e-4 * payload;
      const Comparison c = compare(model, k.bytes, k.est, log, true);
      const Comparison off = compare(model, k.bytes, k.est, log, true, 0.0, 1.0, half_lsb_boom_head);
      std::printf("%s, payload %.0f kg: mean fixed - double %+.3f kg over %zu rows (bound %.2f, p95 |d| %.2f kg); "
                  "against the double reading boom head half an LSB high %+.3f kg\n",
                  k.name, payload, c.mean, c.rows, bound, c.p95, off.mean);
      EXPECT_LE(std::abs(c.mean), bound) << k.name << ", payload " << payload;
      if (k.reads_boom_head) EXPECT_GT(std::abs(off.mean), bound) << k.name << ", payload " << payload;
      if (std::string(k.name) == "static" && payload > 0.0) {
        // The same tables on 25 nodes a cylinder: linear interpolation's error goes as the
        // node spacing squared, so its bias grows about four times; a rounding's would not.
        firmware::ExportOptions coarse_options;
        coarse_options.boom_nodes = coarse_options.bucket_nodes = 25;
        const auto coarse = firmware::export_parameter_set(model, k.est, coarse_options);
        const Comparison cc = compare(model, coarse, k.est, log, true);
        std::printf("static on 25 nodes, payload %.0f kg: mean fixed - double %+.3f kg (%.1f x the 49 nodes')\n",
                    payload, cc.mean, cc.mean / c.mean);
        EXPECT_GT(cc.mean / c.mean, 3.0) << "payload " << payload;
      }
    }
  }
}

// The tare and the span in the set (version 6): exported as N Q4 and as 1 / gain, read back
// as written, and the core against zbar estimate --tare's pipeline with the same offset and
// gain within the untared bound (0.1 % FS p95, 0.3 % max), for the static inverse, thesis-eq1
// (its moment of the same force) and a residual network on static_kg. The offset is large
// (+2,500 N, worth about 110 kg at these poses) so that a core that left it out would fail.
TEST(FirmwareCoreAccuracy, TareAndSpanAsTheDoublePipelineAppliesThem) {
  const Model model = default_model();
  constexpr double kTareN = 2500.0;
  for (double gain : {1.0, 1.037, 0.962}) {
    firmware::ExportOptions o;
    o.boom_force_offset_N = kTareN;
    o.boom_force_gain = gain;
    firmware::ExportSummary summary;
    const auto bytes = firmware::export_parameter_set(model, firmware::static_model(model), o, &summary);
    const Params p = firmware::read_parameter_header(bytes, "<set>");
    EXPECT_EQ(p.boom_force_offset_q4, std::int32_t(kTareN * 16.0));
    EXPECT_EQ(summary.boom_force_offset_N, kTareN);
    if (gain == 1.0) {
      EXPECT_EQ(p.boom_force_inv_gain.m, 0) << "no span: no product";
    } else {
      EXPECT_GT(p.boom_force_inv_gain.m, 1 << 22);
      EXPECT_NEAR(firmware::scale_value(p.boom_force_inv_gain) * gain, 1.0, 1e-7);
      EXPECT_NEAR(summary.boom_force_gain, gain, 1e-7);
      EXPECT_NE(summary.BriefReport().find("span gain"), std::string::npos) << summary.BriefReport();
    }
    EXPECT_NE(summary.BriefReport().find("tare 2500 N"), std::string::npos) << summary.BriefReport();
    const auto untared = static_params(model);
    for (double payload : {0.0, 3436.0, 6750.0}) {
      SyntheticLogOptions lo;
      lo.payload_kg = payload;
      lo.phase = 0.4 + payload / 1700.0;
      const estimator::SensorLog log = log_of(model, lo);
      const Comparison c = compare(model, bytes, firmware::static_model(model), log, true, kTareN, gain);
      std::printf("static, tare %.0f N, gain %.3f, payload %.0f kg: |fixed - double| p95 %.2f kg, max %.2f kg\n", kTareN,
                  gain, payload, c.p95, c.max);
      EXPECT_LE(c.p95, 0.001 * kFullScaleKg) << "gain " << gain << " payload " << payload;
      EXPECT_LE(c.max, 0.003 * kFullScaleKg) << "gain " << gain << " payload " << payload;
      // The untared set is far from the tared double pipeline: the comparison sees the tare.
      const Comparison off = compare(model, untared, firmware::static_model(model), log, true, kTareN, gain);
      EXPECT_GT(off.p95, 50.0) << "gain " << gain << " payload " << payload;
    }
  }
  firmware::ExportOptions o;
  o.boom_force_offset_N = -1800.0;
  o.boom_force_gain = 1.05;
  const auto eq1 = firmware::export_parameter_set(model, firmware::eq1_model(model), o);
  const estimator::EstimatorModel net = residual_network(model);
  const auto residual = firmware::export_parameter_set(model, net, o);
  for (double payload : {0.0, 5563.0}) {
    SyntheticLogOptions lo;
    lo.payload_kg = payload;
    lo.phase = 0.7 + payload / 2100.0;
    const estimator::SensorLog log = log_of(model, lo);
    const Comparison ce = compare(model, eq1, firmware::eq1_model(model), log, true, -1800.0, 1.05);
    const Comparison cn = compare(model, residual, net, log, true, -1800.0, 1.05);
    std::printf("tare -1800 N, gain 1.05, payload %.0f kg: thesis-eq1 p95 %.2f kg, residual network p95 %.2f kg\n",
                payload, ce.p95, cn.p95);
    EXPECT_LE(ce.p95, 0.001 * kFullScaleKg) << "payload " << payload;
    EXPECT_LE(cn.p95, 0.001 * kFullScaleKg) << "payload " << payload;
  }
  // A tare the exporter cannot carry says which option.
  firmware::ExportOptions bad;
  bad.boom_force_gain = 1.5;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("boom_force_gain"), std::string::npos) << why;
  bad = firmware::ExportOptions{};
  bad.boom_force_offset_N = std::nan("");
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("boom_force_offset_N"), std::string::npos) << why;
  EXPECT_THROW(firmware::export_parameter_set(model, firmware::static_model(model), bad), std::invalid_argument);
  // A negative inverse gain (a set the exporter never writes) is refused by the loader.
  auto bytes = firmware::export_parameter_set(model, firmware::static_model(model), o);
  Params p = firmware::read_parameter_header(bytes, "<set>");
  p.boom_force_inv_gain.m = -p.boom_force_inv_gain.m;
  rewrite_header(bytes, p);
  const ByteSpan span{bytes.data(), bytes.size()};
  fxcore::Estimator<ByteSpan> e;
  EXPECT_EQ(e.load(span), fxcore::kLoadBadLayout);
}

TEST(FirmwareCoreAccuracy, TanhTableWithinAQuarterLsb) {
  // The table's own error: tanh by 1/32 steps and linear interpolation in Q12.
  const Model model = default_model();
  const auto bytes = firmware::export_parameter_set(model, residual_network(model), firmware::ExportOptions{});
  const Params p = firmware::read_parameter_header(bytes, "<set>");
  const ByteSpan span{bytes.data(), bytes.size()};
  double worst = 0.0;
  for (std::int32_t z = -40000; z <= 40000; ++z) {
    // The same interpolation the core runs (Estimator::tanh_q12 is private; mirrored here).
    const std::uint32_t mag = std::uint32_t(std::abs(z));
    const std::uint32_t index = mag >> 7;
    std::int32_t y;
    if (index >= 256) {
      y = fxcore::read_i16(span, p.tanh_offset + 512);
    } else {
      const std::int32_t t0 = fxcore::read_i16(span, p.tanh_offset + 2 * index);
      const std::int32_t t1 = fxcore::read_i16(span, p.tanh_offset + 2 * index + 2);
      y = t0 + std::int32_t(fxcore::round_shift64(std::int64_t(t1 - t0) * std::int32_t(mag & 127u), 7));
    }
    if (z < 0) y = -y;
    worst = std::max(worst, std::abs(y - std::tanh(z / 4096.0) * 4096.0));
  }
  // Entries rounded (0.5 LSB) + linear interpolation over 1/32 (h^2/8 max|tanh"| 4096 = 0.39 LSB)
  // + the interpolation step rounded (0.5 LSB).
  EXPECT_LE(worst, 1.39);
  RecordProperty("tanh_worst_lsb", std::to_string(worst));
}

// ---------------------------------------------------------------- no overflow in the input box

// Closed interval of integers, the value set one intermediate can take.
struct Interval {
  long double lo, hi;
};
Interval scaled(Interval x, const fxcore::Scale& k) {
  const long double f = static_cast<long double>(k.m) / std::ldexp(1.0L, k.s);
  const long double a = x.lo * f, b = x.hi * f;
  return {std::floor(std::min(a, b)) - 1, std::ceil(std::max(a, b)) + 1};
}
Interval plus(Interval a, long double c) { return {a.lo + c, a.hi + c}; }
Interval minus(Interval a, Interval b) { return {a.lo - b.hi, a.hi - b.lo}; }
Interval add(Interval a, Interval b) { return {a.lo + b.lo, a.hi + b.hi}; }
Interval times(Interval a, Interval b) {
  const long double c[4] = {a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi};
  return {*std::min_element(c, c + 4), *std::max_element(c, c + 4)};
}
Interval shifted(Interval a, int s) { return {std::floor(a.lo / std::ldexp(1.0L, s)) - 1, std::ceil(a.hi / std::ldexp(1.0L, s)) + 1}; }
bool fits32(Interval a) { return a.lo >= -2147483648.0L && a.hi <= 2147483647.0L; }
bool fits62(Interval a) { return std::abs(a.lo) < std::ldexp(1.0L, 62) && std::abs(a.hi) < std::ldexp(1.0L, 62); }

// Bounds every intermediate of Estimator::update over all codes 0..4095 on every channel
// and every filter history (the filters are convex combinations: their states stay inside
// the input ranges), and checks none can leave int32 (or int64 for products). Returns the
// interval of static_kg in Q4.
Interval static_bounds(const Params& p, const std::vector<std::uint8_t>& bytes, bool& ok) {
  ok = true;
  auto check = [&](Interval v, const char* what) {
    if (!fits32(v)) {
      ADD_FAILURE() << what << " can reach [" << double(v.lo) << ", " << double(v.hi) << "]";
      ok = false;
    }
    return v;
  };
  const Interval code{0, 4095.0L * 65536};
  Interval eng[8];
  for (int j = 0; j < 8; ++j) eng[j] = check(plus(scaled(code, p.channel[j].k), p.channel[j].offset), "engineering value");
  for (int k = 0; k < 2; ++k) {
    const Interval dl = check(minus(eng[4 + k], eng[4 + k]), "length difference");
    check(scaled(dl, p.inv_dt), "velocity");  // its filter stays within [min, max] of these and 0
  }
  Interval force = check(minus(scaled(eng[0], p.head_force), scaled(eng[1], p.rod_force)), "force");
  // Less the tare, over the span's gain (version 6; none: the force as it is).
  force = check(plus(force, -static_cast<long double>(p.boom_force_offset_q4)), "tared force");
  if (p.boom_force_inv_gain.m != 0) force = check(scaled(force, p.boom_force_inv_gain), "spanned force");
  const fxcore::Axis* axes[2] = {&p.boom_axis, &p.bucket_axis};
  for (int a = 0; a < 2; ++a) {
    const auto origin = static_cast<long double>(axes[a]->origin);
    check(scaled(minus(eng[4 + a], {origin, origin}), axes[a]->inv_step), "cell");
  }
  // Interpolated coefficients lie within the table's extremes (convex weights), times 2^15.
  const ByteSpan span{bytes.data(), bytes.size()};
  Interval coef[4] = {{1e30L, -1e30L}, {1e30L, -1e30L}, {1e30L, -1e30L}, {1e30L, -1e30L}};
  const std::uint32_t n = std::uint32_t(p.boom_axis.nodes) * p.bucket_axis.nodes;
  for (std::uint32_t i = 0; i < n; ++i)
    for (int q = 0; q < 4; ++q) {
      const long double v = fxcore::read_i16(span, p.table_offset + 8 * i + 2 * q) * 32768.0L;
      coef[q] = {std::min(coef[q].lo, v), std::max(coef[q].hi, v)};
    }
  const Interval fx = (p.flags & fxcore::kFlagAccelerometer) ? eng[6] : Interval{0, 0};
  const auto g = static_cast<long double>(p.gravity_q16);
  const Interval fy = (p.flags & fxcore::kFlagAccelerometer) ? eng[7] : Interval{g, g};
  const Interval dot_l = add(times(fx, coef[0]), times(fy, coef[1]));
  const Interval dot_r = add(times(fx, coef[2]), times(fy, coef[3]));
  EXPECT_TRUE(fits62(dot_l) && fits62(dot_r));
  const Interval fl = check(shifted(dot_l, 27 + p.linkage_exp), "f . linkage_kg");
  check(shifted(dot_r, 15 + p.rate_exp), "f . payload_rate");
  const Interval num = check(minus(force, fl), "numerator");
  // eq1_kg (when the set carries its table): F_q4 * rate - bias * 2^shift, rate and bias
  // interpolated inside their table's extremes (times 2^15), then / 2^(15 + rate_exp).
  if (p.eq1_offset != 0) {
    Interval rate{1e30L, -1e30L}, bias{1e30L, -1e30L};
    for (std::uint32_t i = 0; i < n; ++i) {
      const long double r = fxcore::read_i16(span, p.eq1_offset + 4 * i) * 32768.0L;
      const long double b = fxcore::read_i16(span, p.eq1_offset + 4 * i + 2) * 32768.0L;
      rate = {std::min(rate.lo, r), std::max(rate.hi, r)};
      bias = {std::min(bias.lo, b), std::max(bias.hi, b)};
    }
    const int shift = 4 + p.eq1_rate_exp - p.eq1_bias_exp;
    const long double k = std::ldexp(1.0L, shift);
    const Interval dot = minus(times(force, rate), times(bias, {k, k}));
    EXPECT_TRUE(fits62(dot)) << "eq1 sum";
    check(shifted(dot, 15 + p.eq1_rate_exp), "eq1_kg");
  }
  // The quotient is only formed for a denominator above 2^14 (0.25 m/s^2 in Q16).
  const long double worst = std::max(std::abs(num.lo), std::abs(num.hi)) * 65536.0L / 16384.0L;
  const Interval kg{-worst, worst};
  EXPECT_LT(std::max(std::abs(num.lo), std::abs(num.hi)) * 65536.0L, std::ldexp(1.0L, 62));
  return kg;
}

TEST(FirmwareCoreOverflow, NoIntermediateLeavesItsWidthAnywhereInTheAdcBox) {
  const Model model = default_model();
  // Sets 3 and 4: static and thesis-eq1 with the largest tare the exporter takes (1e7 N)
  // and the smallest span's gain (0.8: the largest 1 / gain).
  firmware::ExportOptions tared;
  tared.boom_force_offset_N = -1e7;
  tared.boom_force_gain = 0.8;
  for (int set = 0; set < 5; ++set) {
    const bool accel = set != 1;
    const auto bytes = set == 2 ? eq1_params(model)
                       : set == 3 ? firmware::export_parameter_set(model, firmware::static_model(model), tared)
                       : set == 4 ? firmware::export_parameter_set(model, firmware::eq1_model(model), tared)
                                  : static_params(model, accel);
    const Params p = firmware::read_parameter_header(bytes, "<set>");
    bool ok = false;
    const Interval kg = static_bounds(p, bytes, ok);
    EXPECT_TRUE(ok);
    // static_kg itself: the worst quotient stays inside int32 Q4 (+-134 million kg).
    EXPECT_TRUE(fits32(kg)) << "static_kg bound " << double(kg.hi / 16) << " kg";
  }
}

TEST(FirmwareCoreOverflow, ExhaustiveCornersNeverSaturateAndRailsAreReported) {
  const Model model = default_model();
  // Sets 3 and 4: static and thesis-eq1 with the largest tare the exporter takes (1e7 N)
  // and the smallest span's gain (0.8: the largest 1 / gain).
  firmware::ExportOptions tared;
  tared.boom_force_offset_N = -1e7;
  tared.boom_force_gain = 0.8;
  for (int set = 0; set < 5; ++set) {
    const bool accel = set != 1;
    const auto bytes = set == 2 ? eq1_params(model)
                       : set == 3 ? firmware::export_parameter_set(model, firmware::static_model(model), tared)
                       : set == 4 ? firmware::export_parameter_set(model, firmware::eq1_model(model), tared)
                                  : static_params(model, accel);
    const Params p = firmware::read_parameter_header(bytes, "<set>");
    const ByteSpan span{bytes.data(), bytes.size()};
    fxcore::Estimator<ByteSpan> e;
    ASSERT_EQ(e.load(span), fxcore::kLoadOk);
    // Every corner of the box as a held input (filters settled there) and as a step from
    // the opposite corner (the velocity's extreme).
    for (int mask = 0; mask < 256; ++mask) {
      std::uint16_t a[8], b[8];
      for (int j = 0; j < 8; ++j) {
        a[j] = (mask >> j) & 1 ? 4095 : 0;
        b[j] = std::uint16_t(4095 - a[j]);
      }
      e.reset();
      e.update(b);
      for (int k = 0; k < 3; ++k) {
        const fxcore::Estimate est = e.update(a);
        EXPECT_EQ(est.status & fxcore::kStatusSaturated, 0) << "mask " << mask;
        EXPECT_EQ(est.status & fxcore::kStatusRailMask, 0xFF) << "every channel is at a rail";
      }
    }
    // A sweep of every code on each channel alone (others mid-scale, filters off by reset).
    for (int j = 0; j < 8; ++j)
      for (int c = 0; c <= 4095; ++c) {
        std::uint16_t codes[8] = {2048, 400, 1000, 300, 2048, 2048, 2048, 2560};
        codes[j] = std::uint16_t(c);
        e.reset();
        const fxcore::Estimate est = e.update(codes);
        ASSERT_EQ(est.status & fxcore::kStatusSaturated, 0) << "channel " << j << " code " << c;
        ASSERT_EQ((est.status >> j) & 1, (c == 0 || c == 4095) ? 1 : 0);
      }
  }
}

// Saturation that is reached is reported: a set whose force factor is absurd (the exporter
// never writes it) drives the force to the int32 limit, and the status says so.
TEST(FirmwareCoreOverflow, ReachedSaturationIsReportedNotWrapped) {
  const Model model = default_model();
  auto bytes = static_params(model);
  Params p = firmware::read_parameter_header(bytes, "<set>");
  p.head_force = {1 << 30, 0};
  rewrite_header(bytes, p);
  const ByteSpan span{bytes.data(), bytes.size()};
  fxcore::Estimator<ByteSpan> e;
  ASSERT_EQ(e.load(span), fxcore::kLoadOk);
  const std::uint16_t codes[8] = {3000, 400, 1000, 300, 2048, 2048, 2048, 2560};
  const fxcore::Estimate est = e.update(codes);
  EXPECT_NE(est.status & fxcore::kStatusSaturated, 0);
  EXPECT_GT(e.trace().force_q4, 1 << 30) << "held at the limit, not wrapped";
}

// The weighing window's state (quiet-row count, held estimate, release) across reset() and
// load(): mid-window, either gives the same estimates, row for row, as a fresh estimator.
TEST(FirmwareCoreWindow, ResetAndLoadInsideAWindowEqualAFreshEstimator) {
  const Model model = default_model();
  auto bytes = static_params(model);
  Params p = firmware::read_parameter_header(bytes, "<set>");
  p.hold_velocity_q12 = 10 * 4096;  // 10 mm/s
  p.hold_rows = 20;
  p.hold_release_kg = 0;  // never released: every window row is held
  rewrite_header(bytes, p);
  const ByteSpan span{bytes.data(), bytes.size()};
  // Rows: still, then the bucket moving (and the boom head pressure changing) for 60 rows.
  std::vector<std::array<std::uint16_t, 8>> rows;
  for (int i = 0; i < 60; ++i) rows.push_back({1500, 400, 1000, 300, 2048, 1500, 2048, 2560});
  for (int i = 0; i < 60; ++i)
    rows.push_back({std::uint16_t(1500 + 5 * i), 400, 1000, 300, 2048, std::uint16_t(1500 + 8 * i), 2048, 2560});
  fxcore::Estimator<ByteSpan> a;
  ASSERT_EQ(a.load(span), fxcore::kLoadOk);
  int held = 0;
  std::size_t cut = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const fxcore::Estimate e = a.update(rows[i].data());
    if (e.status & fxcore::kStatusHeld) {
      ++held;
      if (held == 10) cut = i + 1;
    }
  }
  ASSERT_GT(held, 10) << "the moving rows open the window";
  // Inside the window: reset (a), load again (b) and a fresh estimator (c) on the rest.
  for (int how = 0; how < 2; ++how) {
    fxcore::Estimator<ByteSpan> b, c;
    ASSERT_EQ(b.load(span), fxcore::kLoadOk);
    ASSERT_EQ(c.load(span), fxcore::kLoadOk);
    for (std::size_t i = 0; i < cut; ++i) b.update(rows[i].data());
    if (how == 0)
      b.reset();
    else
      ASSERT_EQ(b.load(span), fxcore::kLoadOk);
    for (std::size_t i = cut; i < rows.size(); ++i) {
      const fxcore::Estimate eb = b.update(rows[i].data()), ec = c.update(rows[i].data());
      ASSERT_EQ(eb.status, ec.status) << (how == 0 ? "reset" : "load") << ", row " << i;
      ASSERT_EQ(eb.payload_kg, ec.payload_kg) << (how == 0 ? "reset" : "load") << ", row " << i;
    }
  }
}

// The window's release by persistence in the core: inside a long window (never released by
// a large change), a boom pressure step that keeps the row's own estimate more than d above
// the held one releases it on the tenth row beyond d (hold_persist_rows 10), and from there
// every row is the core's own estimate; a step as large that lasts fewer rows beyond d does
// not. d is half the step's own departure, read from the same rows without a window (and
// without the input low-pass, so that the short step's rows beyond d are the step's own).
TEST(FirmwareCoreWindow, APersistentSmallDepartureReleasesAndAShortOneDoesNot) {
  const Model model = default_model();
  auto bytes = static_params(model);
  Params p = firmware::read_parameter_header(bytes, "<set>");
  p.hold_velocity_q12 = 10 * 4096;  // 10 mm/s
  p.hold_rows = 400;                // longer than the rows: one window
  p.hold_release_kg = 0;            // no release by a large change
  p.input_a_q15 = 32768;            // no input low-pass: a pressure step is in the estimate at once
  rewrite_header(bytes, p);
  const ByteSpan plain_span{bytes.data(), bytes.size()};
  // Rows: still for 60, then the bucket moving; the boom head pressure steps up at row 80,
  // for `length` rows (then back).
  const auto rows_with_step = [](int length) {
    std::vector<std::array<std::uint16_t, 8>> rows;
    for (int i = 0; i < 60; ++i) rows.push_back({1500, 400, 1000, 300, 2048, 1500, 2048, 2560});
    for (int i = 0; i < 140; ++i) {
      const bool up = i >= 20 && i < 20 + length;
      rows.push_back({std::uint16_t(up ? 1600 : 1500), 400, 1000, 300, 2048, std::uint16_t(1500 + 8 * i), 2048, 2560});
    }
    return rows;
  };
  const auto run = [](const ByteSpan& span, const std::vector<std::array<std::uint16_t, 8>>& rows) {
    fxcore::Estimator<ByteSpan> e;
    EXPECT_EQ(e.load(span), fxcore::kLoadOk);
    std::vector<fxcore::Estimate> out;
    for (const auto& r : rows) out.push_back(e.update(r.data()));
    return out;
  };
  // The held estimate and each row's own, from a window that is never released.
  const auto persistent = rows_with_step(140);
  const auto held_throughout = run(plain_span, persistent);
  int first_held = -1;
  for (std::size_t i = 0; i < held_throughout.size(); ++i)
    if (held_throughout[i].status & fxcore::kStatusHeld) {
      first_held = int(i);
      break;
    }
  ASSERT_GT(first_held, 55);
  ASSERT_LT(first_held, 80);
  const std::int32_t held_kg = held_throughout[std::size_t(first_held)].payload_kg;
  Params q = p;
  q.hold_velocity_q12 = 0;  // no window: each row's own estimate
  auto free_bytes = bytes;
  rewrite_header(free_bytes, q);
  const auto own = run(ByteSpan{free_bytes.data(), free_bytes.size()}, persistent);
  const std::int32_t step_kg = own.back().payload_kg - held_kg;
  ASSERT_GT(step_kg, 100) << "the pressure step must move the estimate";
  const std::int32_t d = step_kg / 2;
  // The row on which the tenth row running beyond d falls.
  int expected_release = -1;
  for (int i = first_held, run_rows = 0; i < int(own.size()); ++i) {
    run_rows = own[std::size_t(i)].payload_kg - held_kg > d ? run_rows + 1 : 0;
    if (run_rows == 10) {
      expected_release = i;
      break;
    }
  }
  ASSERT_GT(expected_release, 80);
  p.hold_persist_kg = d;
  p.hold_persist_rows = 10;
  rewrite_header(bytes, p);
  const ByteSpan span{bytes.data(), bytes.size()};
  const auto released = run(span, persistent);
  for (std::size_t i = std::size_t(first_held); i < released.size(); ++i) {
    const bool held = (released[i].status & fxcore::kStatusHeld) != 0;
    ASSERT_EQ(held, int(i) < expected_release) << "row " << i;
    ASSERT_EQ(released[i].payload_kg, held ? held_kg : own[i].payload_kg) << "row " << i;
  }
  // A short step: its rows beyond d are fewer than 10 running, and the window holds throughout.
  const auto short_rows = rows_with_step(4);
  const auto own_short = run(ByteSpan{free_bytes.data(), free_bytes.size()}, short_rows);
  int beyond = 0, longest = 0;
  for (int i = first_held, run_rows = 0; i < int(own_short.size()); ++i) {
    run_rows = own_short[std::size_t(i)].payload_kg - held_kg > d ? run_rows + 1 : 0;
    beyond += run_rows > 0;
    longest = std::max(longest, run_rows);
  }
  ASSERT_GT(beyond, 0) << "the short step must depart by more than d";
  ASSERT_LT(longest, 10);
  const auto held_short = run(span, short_rows);
  for (std::size_t i = std::size_t(first_held); i < held_short.size(); ++i) {
    ASSERT_NE(held_short[i].status & fxcore::kStatusHeld, 0) << "row " << i;
    ASSERT_EQ(held_short[i].payload_kg, held_kg) << "row " << i;
  }
  // hold_persist_rows without a departure (0 kg) is refused by the loader.
  p.hold_persist_kg = 0;
  rewrite_header(bytes, p);
  fxcore::Estimator<ByteSpan> e;
  EXPECT_EQ(e.load(span), fxcore::kLoadBadLayout);
}

// The run of rows beyond d starts again in every window in the core too: a window released by
// a large change after 6 rows above d keeps no count into the next window, whose first row in
// the window already departs by more than d (the pressure steps up there): released on its own
// tenth row, not on the fourth (the double pipeline's count: Pipeline.BucketHoldIsReleasedByAPersistentSmallChange).
TEST(FirmwareCoreWindow, APersistentDepartureCountsFromTheWindowsOwnFirstRow) {
  const Model model = default_model();
  auto bytes = static_params(model);
  Params p = firmware::read_parameter_header(bytes, "<set>");
  p.hold_velocity_q12 = 10 * 4096;  // 10 mm/s
  p.hold_rows = 20;
  p.hold_release_kg = 0;
  p.input_a_q15 = 32768;  // no input low-pass: a pressure step is in the estimate at once
  rewrite_header(bytes, p);
  // Still for 60 rows, the bucket moving for 60, still for 100, moving for 80; the boom head
  // pressure code of each row from `head`.
  const auto rows_with = [](const std::function<std::uint16_t(int)>& head) {
    std::vector<std::array<std::uint16_t, 8>> rows;
    int bucket = 1500;
    for (int i = 0; i < 300; ++i) {
      if ((i >= 60 && i < 120) || i >= 220) bucket += 8;
      rows.push_back({head(i), 400, 1000, 300, 2048, std::uint16_t(bucket), 2048, 2560});
    }
    return rows;
  };
  const auto run = [](const std::vector<std::uint8_t>& set, const std::vector<std::array<std::uint16_t, 8>>& rows) {
    const ByteSpan span{set.data(), set.size()};  // the estimator reads through it at every update
    fxcore::Estimator<ByteSpan> e;
    EXPECT_EQ(e.load(span), fxcore::kLoadOk);
    std::vector<fxcore::Estimate> out;
    for (const auto& r : rows) out.push_back(e.update(r.data()));
    return out;
  };
  // The windows' first rows, from a log whose load does not change (the window reads the bucket only).
  const auto steady = run(bytes, rows_with([](int) { return std::uint16_t(1500); }));
  const auto held = [&](int i) { return (steady[std::size_t(i)].status & fxcore::kStatusHeld) != 0; };
  int a1 = -1, a2 = -1;
  for (int i = 1; i < 300; ++i)
    if (held(i) && !held(i - 1)) (a1 < 0 ? a1 : a2) = i;
  ASSERT_GE(a1, 60);
  ASSERT_GE(a2, 220);
  ASSERT_FALSE(held(a2 - 1));
  // Window 1: up 6 rows from a1 + 5, then a large step; window 2: up from its first row on.
  const auto head = [&](int i) {
    if (i >= a1 + 5 && i < a1 + 11) return std::uint16_t(1600);
    if (i >= a1 + 11 && i < a1 + 14) return std::uint16_t(2000);
    return std::uint16_t(i >= a2 ? 1600 : 1500);
  };
  const auto rows = rows_with(head);
  Params q = p;
  q.hold_velocity_q12 = 0;  // each row's own estimate
  auto free_bytes = bytes;
  rewrite_header(free_bytes, q);
  const auto own = run(free_bytes, rows);
  auto kg = [&](int i) { return own[std::size_t(i)].payload_kg; };
  // Each window's departures from its held estimate (the row before it).
  std::int32_t up_min = INT32_MAX, up_max = INT32_MIN;
  const auto up = [&](int from, int to, int before) {
    for (int i = from; i < to; ++i) {
      up_min = std::min(up_min, kg(i) - kg(before));
      up_max = std::max(up_max, kg(i) - kg(before));
    }
  };
  up(a1 + 5, a1 + 11, a1 - 1);
  up(a2, a2 + 10, a2 - 1);
  const std::int32_t big_min = kg(a1 + 11) - kg(a1 - 1);
  ASSERT_GT(up_min, 50) << "the small step must move the estimate";
  ASSERT_GT(big_min, 2 * up_max) << "the large step must be well beyond the small one";
  p.hold_release_kg = (up_max + big_min) / 2;
  p.hold_persist_kg = up_min / 2;
  p.hold_persist_rows = 10;
  rewrite_header(bytes, p);
  const auto out = run(bytes, rows);
  auto is_held = [&](int i) { return (out[std::size_t(i)].status & fxcore::kStatusHeld) != 0; };
  for (int i = a1; i < a1 + 11; ++i) ASSERT_TRUE(is_held(i)) << "row " << i;  // six rows beyond d: held
  ASSERT_FALSE(is_held(a1 + 11));  // released by the large change, its count of 6 left as it was
  for (int i = a2; i < a2 + 9; ++i) ASSERT_TRUE(is_held(i)) << "row " << i << " (window 2 from " << a2 << ")";
  EXPECT_FALSE(is_held(a2 + 9));
  EXPECT_EQ(out[std::size_t(a2 + 9)].payload_kg, kg(a2 + 9));
}

// A release below half a kg is exported as 1 kg, not rounded to 0 (the core's "never").
TEST(FirmwareCoreWindow, ASmallReleaseIsNotExportedAsNever) {
  const Model model = default_model();
  estimator::EstimatorModel est = firmware::static_model(model);
  est.hold_bucket_mmps = 10.0;
  est.hold_after_s = 1.0;
  for (const auto& [kg, expected] : {std::pair{0.3, 1}, std::pair{0.0, 0}, std::pair{2.6, 3}}) {
    est.hold_release_kg = kg;
    const auto bytes = firmware::export_parameter_set(model, est, firmware::ExportOptions{});
    EXPECT_EQ(firmware::read_parameter_header(bytes, "<set>").hold_release_kg, expected) << kg;
  }
}

TEST(FirmwareCoreStatus, LengthsBeyondTheStrokeAreHeldAtTheTableEdgeAndReported) {
  const Model model = default_model();
  const auto bytes = static_params(model);
  const ByteSpan span{bytes.data(), bytes.size()};
  fxcore::Estimator<ByteSpan> e;
  ASSERT_EQ(e.load(span), fxcore::kLoadOk);
  std::uint16_t codes[8] = {1500, 400, 1000, 300, 10, 4000, 2048, 2560};  // -4.7 % and 102.4 %
  const fxcore::Estimate est = e.update(codes);
  EXPECT_NE(est.status & fxcore::kStatusBoomOutsideTable, 0);
  EXPECT_NE(est.status & fxcore::kStatusBucketOutsideTable, 0);
  EXPECT_EQ(e.trace().cell[0], 0);
  EXPECT_EQ(e.trace().cell[1], 48 << 15);
}

}  // namespace
}  // namespace zbar::test
