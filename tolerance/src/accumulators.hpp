#pragma once
// Mergeable streaming accumulators of the study (internal).
//
// Every scalar is accumulated as its deviation from the nominal value, so the power sums
// stay well-conditioned (a lift capacity of 10^4 kg varying by 10 kg would otherwise lose
// digits to cancellation). Merging is plain addition, done in a fixed order by the engine.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "zbar/kinematics/topology.hpp"
#include "zbar/tolerance/perturbation.hpp"
#include "zbar/tolerance/study.hpp"

namespace zbar::tolerance::detail {

struct PowerSums {
  double s1 = 0.0, s2 = 0.0, s3 = 0.0, s4 = 0.0;
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();

  void add(double d) {
    const double d2 = d * d;
    s1 += d;
    s2 += d2;
    s3 += d2 * d;
    s4 += d2 * d2;
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  void merge(const PowerSums& o) {
    s1 += o.s1;
    s2 += o.s2;
    s3 += o.s3;
    s4 += o.s4;
    lo = std::min(lo, o.lo);
    hi = std::max(hi, o.hi);
  }
};

// Mean (of the deviation), unbiased std, and their standard errors from the 4th moment.
struct MomentEstimate {
  double mean = 0.0, std = 0.0, se_mean = 0.0, se_std = 0.0;
};
inline MomentEstimate estimate(const PowerSums& p, std::int64_t count) {
  MomentEstimate e;
  if (count < 1) return e;
  const double n = double(count);
  const double m = p.s1 / n;
  const double m2 = std::max(0.0, p.s2 / n - m * m);
  e.mean = m;
  if (count < 2) return e;
  e.std = std::sqrt(m2 * n / (n - 1.0));
  const double m4 = p.s4 / n - 4.0 * m * p.s3 / n + 6.0 * m * m * p.s2 / n - 3.0 * m * m * m * m;
  e.se_mean = e.std / std::sqrt(n);
  // Var(s^2) ~ (mu4 - sigma^4) / n, and se(s) = se(s^2) / (2 s).
  if (e.std > 0.0) e.se_std = std::sqrt(std::max(0.0, m4 - m2 * m2) / n) / (2.0 * e.std);
  return e;
}

// The scalars every assembled sample adds at a pose, side by side so that one loop over
// contiguous arrays (vectorised) updates all their power sums at once.
//
// The first kPoseInvariantScalarCount do not depend on the pose: the link lengths and the
// frame joints A, B, C (frame bores, posed nowhere). The engine sums them once per sample
// and hands each pose the same sums, which are bit-for-bit the ones the pose would have
// built itself as long as every sample so far assembled there.
inline constexpr int kLinkScalar = 0;
inline constexpr int kJointScalar = kLinkScalar + kBorePairCount;  // joint j's x at 2j, y at 2j+1
inline constexpr int kFrameJointCount = 3;                           // A, B, C: joints 0..2
static_assert(index(Joint::A) == 0 && index(Joint::B) == 1 && index(Joint::C) == 2);
inline constexpr int kPoseInvariantScalarCount = kJointScalar + 2 * kFrameJointCount;
inline constexpr int kRotationScalar = kJointScalar + 2 * kJointCount;
inline constexpr int kBoomForceScalar = kRotationScalar + kMovingBodyCount;
inline constexpr int kBucketForceScalar = kBoomForceScalar + 1;
inline constexpr int kScalarCount = kBucketForceScalar + 1;

struct ScalarBank {
  std::array<double, kScalarCount> s1{}, s2{}, s3{}, s4{};
  std::array<double, kScalarCount> lo = filled(std::numeric_limits<double>::infinity());
  std::array<double, kScalarCount> hi = filled(-std::numeric_limits<double>::infinity());

  static std::array<double, kScalarCount> filled(double v) {
    std::array<double, kScalarCount> a;
    a.fill(v);
    return a;
  }
  void add(const std::array<double, kScalarCount>& v) { add_range<0, kScalarCount>(v); }
  // Scalars [First, Last) only; compile-time bounds keep the loop vectorised.
  template <int First, int Last>
  void add_range(const std::array<double, kScalarCount>& v) {
    for (int k = First; k < Last; ++k) {
      const double d = v[k], d2 = d * d;
      s1[k] += d;
      s2[k] += d2;
      s3[k] += d2 * d;
      s4[k] += d2 * d2;
      lo[k] = std::min(lo[k], d);
      hi[k] = std::max(hi[k], d);
    }
  }
  void merge(const ScalarBank& o) {
    for (int k = 0; k < kScalarCount; ++k) {
      s1[k] += o.s1[k];
      s2[k] += o.s2[k];
      s3[k] += o.s3[k];
      s4[k] += o.s4[k];
      lo[k] = std::min(lo[k], o.lo[k]);
      hi[k] = std::max(hi[k], o.hi[k]);
    }
  }
  // Scalars [First, Last) become o's.
  template <int First, int Last>
  void copy_range(const ScalarBank& o) {
    for (int k = First; k < Last; ++k) {
      s1[k] = o.s1[k];
      s2[k] = o.s2[k];
      s3[k] = o.s3[k];
      s4[k] = o.s4[k];
      lo[k] = o.lo[k];
      hi[k] = o.hi[k];
    }
  }
  PowerSums get(int k) const { return PowerSums{s1[k], s2[k], s3[k], s4[k], lo[k], hi[k]}; }
};

// Regression outputs: joint j's x at 2j and y at 2j+1, then these.
inline constexpr int kLiftOutput = 2 * kJointCount;
inline constexpr int kBoomForceOutput = kLiftOutput + 1;
inline constexpr int kBucketForceOutput = kLiftOutput + 2;
inline constexpr int kRegressionOutputCount = kLiftOutput + 3;
// Input rows padded to a multiple of every SIMD width (AVX-512: 8 doubles), so that the
// vectorised cross moments need no remainder loop; the padding sums zeros and is never read.
inline constexpr int kRegressionStride = 32;
static_assert(kRegressionStride >= kMaxDimensionCount && kRegressionStride % 8 == 0);

// Cross moments of inputs (unit-free deviations, mm) and outputs (deviations): what the
// regression contributions read. Held apart from the accumulator because most chunks of a large
// study regress nothing (the first 20,000 samples by default) and need not allocate or clear them.
struct RegressionMoments {
  std::array<double, kRegressionStride> reg_x{}, reg_xx{};
  std::array<double, kRegressionOutputCount> reg_y{};
  std::array<std::array<double, kRegressionStride>, kRegressionOutputCount> reg_xy{};

  void merge(const RegressionMoments& o) {
    for (int k = 0; k < kMaxDimensionCount; ++k) {
      reg_x[k] += o.reg_x[k];
      reg_xx[k] += o.reg_xx[k];
    }
    for (int r = 0; r < kRegressionOutputCount; ++r) {
      reg_y[r] += o.reg_y[r];
      for (int k = 0; k < kMaxDimensionCount; ++k) reg_xy[r][k] += o.reg_xy[r][k];
    }
  }
};

struct PoseAccumulator {
  std::int64_t assembled = 0;
  std::int64_t lift_count = 0;
  std::int64_t regression_count = 0;
  ScalarBank scalars;
  std::array<double, kJointCount> joint_xy{};
  PowerSums lift;  // only samples with a lift capacity
  // Allocated (zero) on the first regressed sample; absent, it sums nothing. Adding a chunk's
  // sums to zeros gives that chunk's sums, so merging only the chunks that have them gives the
  // bits of merging every chunk.
  std::unique_ptr<RegressionMoments> moments;

  RegressionMoments& regression() {
    if (!moments) moments = std::make_unique<RegressionMoments>();
    return *moments;
  }
  void merge(const PoseAccumulator& o) {
    assembled += o.assembled;
    lift_count += o.lift_count;
    regression_count += o.regression_count;
    scalars.merge(o.scalars);
    for (int k = 0; k < kJointCount; ++k) joint_xy[k] += o.joint_xy[k];
    lift.merge(o.lift);
    if (o.moments) regression().merge(*o.moments);
  }
};

// Counts of lift capacities over [lo, hi) in equal bins, with an underflow bin first and
// an overflow bin last. Integer counts merge exactly in any order.
struct Histogram {
  double lo = 0.0, hi = 1.0;
  std::vector<std::uint64_t> counts;  // bins + 2

  void reset(double lo_, double hi_, int bins) {
    lo = lo_;
    hi = hi_;
    counts.assign(static_cast<std::size_t>(bins) + 2, 0);
  }
  int bins() const { return static_cast<int>(counts.size()) - 2; }
  void add(double v) { ++counts[static_cast<std::size_t>(bin_of((v - lo) / (hi - lo) * bins(), bins()))]; }
  // The bin of a value whose position (v - lo) / (hi - lo) * bins is t, as a double.
  static double bin_of(double t, int bins) {
    if (!(t >= 0.0)) return 0.0;
    if (t >= bins) return double(bins) + 1.0;
    return std::floor(t) + 1.0;
  }
  void merge(const Histogram& o) {
    for (std::size_t k = 0; k < counts.size(); ++k) counts[k] += o.counts[k];
  }
  // The value below which `target` of the counted values lie (target in [0, total]),
  // linear within a bin; the under- and overflow bins span [vmin, lo] and [hi, vmax].
  double value_at(double target, double vmin, double vmax) const {
    const double w = (hi - lo) / bins();
    double cum = 0.0;
    for (std::size_t k = 0; k < counts.size(); ++k) {
      const double c = double(counts[k]);
      if (c > 0.0 && cum + c >= target) {
        double a, b;
        if (k == 0) {
          a = vmin;
          b = std::max(vmin, lo);
        } else if (k == counts.size() - 1) {
          a = std::min(vmax, hi);
          b = vmax;
        } else {
          a = lo + w * double(k - 1);
          b = a + w;
        }
        const double v = a + (b - a) * std::clamp((target - cum) / c, 0.0, 1.0);
        return std::clamp(v, vmin, vmax);
      }
      cum += c;
    }
    return vmax;
  }
};

}  // namespace zbar::tolerance::detail
