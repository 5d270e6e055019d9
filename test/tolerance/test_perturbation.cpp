// Zones and samplers: each distribution fills its zone as it should, the normal's sigma
// follows from the containment, and Philox samples do not depend on the order drawn.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include <boost/math/special_functions/erf.hpp>
#include <gtest/gtest.h>
#include <hwy/targets.h>

#include "batch.hpp"  // tolerance/src: philox_words_simd
#include "zbar/kinematics/counter_random.hpp"
#include "zbar/tolerance/perturbation.hpp"
#include "zbar/tolerance/sampler.hpp"

namespace zbar::tolerance {
namespace {

ToleranceSpec spec(ToleranceModel model, ToleranceDistribution dist, double radius = 0.2) {
  ToleranceSpec s;
  s.model = model;
  s.distribution = dist;
  s.radius_mm = radius;
  return s;
}

// Per-axis moments of input 0's deviation over n Philox samples.
struct AxisMoments {
  double mean_x = 0, mean_y = 0, var_x = 0, var_y = 0, cov_xy = 0;
  double max_abs_x = 0, max_abs_y = 0, max_radius = 0;
  double inside_half_radius = 0, outside_radius = 0;  // fractions
};
AxisMoments moments(const Perturbation& p, int n, double radius, std::uint64_t seed = 7) {
  const PhiloxSampler s(seed);
  std::vector<double> u(p.dimension_count());
  std::vector<Vec2> dev(p.input_count());
  AxisMoments m;
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  for (int i = 0; i < n; ++i) {
    s.fill(i, p.dimension_count(), u.data());
    p.deviations(u.data(), dev.data());
    const Vec2 d = dev[0];
    sx += d.x();
    sy += d.y();
    sxx += d.x() * d.x();
    syy += d.y() * d.y();
    sxy += d.x() * d.y();
    m.max_abs_x = std::max(m.max_abs_x, std::abs(d.x()));
    m.max_abs_y = std::max(m.max_abs_y, std::abs(d.y()));
    m.max_radius = std::max(m.max_radius, d.norm());
    if (d.norm() <= 0.5 * radius) m.inside_half_radius += 1.0 / n;
    if (d.norm() > radius) m.outside_radius += 1.0 / n;
  }
  m.mean_x = sx / n;
  m.mean_y = sy / n;
  m.var_x = sxx / n - m.mean_x * m.mean_x;
  m.var_y = syy / n - m.mean_y * m.mean_y;
  m.cov_xy = sxy / n - m.mean_x * m.mean_y;
  return m;
}

TEST(Zone, NormalSigmaFromContainmentMatchesTheReferenceStudy) {
  // r / sqrt(-2 ln 0.05) = r / 2.4477: 0.0817 mm for r = 0.2 mm (the study measured 0.0818 / 0.0814).
  EXPECT_NEAR(normal_sigma_mm(0.2, 0.95), 0.2 / 2.4477, 1e-5);
  EXPECT_NEAR(normal_sigma_mm(0.2, 0.95), 0.08171, 1e-4);
  EXPECT_NEAR(normal_sigma_mm(1.0, 1.0 - std::exp(-0.5)), 1.0, 1e-12);  // containment at one sigma radius
}

// A frame joint's deviation is the bore's: 10^6 samples pin sigma to well within 1%.
TEST(Zone, FrameJointSigmaWithinOnePercentAtAMillionSamples) {
  const Perturbation p = Perturbation::create(spec(ToleranceModel::Joint, ToleranceDistribution::Normal), false);
  const double sigma = normal_sigma_mm(0.2, 0.95);
  const AxisMoments m = moments(p, 1'000'000, 0.2);
  EXPECT_NEAR(std::sqrt(m.var_x), sigma, 0.01 * sigma);
  EXPECT_NEAR(std::sqrt(m.var_y), sigma, 0.01 * sigma);
  EXPECT_NEAR(m.mean_x, 0.0, 5.0 * sigma / 1000.0);
  EXPECT_NEAR(m.cov_xy, 0.0, 5.0 * sigma * sigma / 1000.0);
  // 95% containment: 5% of the centres lie outside the zone.
  EXPECT_NEAR(m.outside_radius, 0.05, 0.002);
}

TEST(Zone, UniformDiskFillsTheDiskEvenly) {
  const double r = 0.3;
  const Perturbation p = Perturbation::create(spec(ToleranceModel::Bore, ToleranceDistribution::UniformDisk, r), false);
  const AxisMoments m = moments(p, 200'000, r);
  EXPECT_LE(m.max_radius, r);
  EXPECT_GT(m.max_radius, 0.999 * r);
  EXPECT_NEAR(m.inside_half_radius, 0.25, 0.004);  // area ratio (1/2)^2
  EXPECT_NEAR(m.var_x, r * r / 4.0, 0.01 * r * r / 4.0);
  EXPECT_NEAR(m.var_y, r * r / 4.0, 0.01 * r * r / 4.0);
  EXPECT_NEAR(m.var_x, p.zone(0).variance_per_axis(), 0.01 * r * r / 4.0);
}

TEST(Zone, UniformSquareFillsTheSquareIncludingItsCorners) {
  const double r = 0.2;
  const Perturbation p =
      Perturbation::create(spec(ToleranceModel::Bore, ToleranceDistribution::UniformSquare, r), false);
  const AxisMoments m = moments(p, 200'000, r);
  EXPECT_LE(m.max_abs_x, r);
  EXPECT_LE(m.max_abs_y, r);
  EXPECT_GT(m.max_abs_x, 0.999 * r);
  EXPECT_NEAR(m.outside_radius, 1.0 - std::numbers::pi / 4.0, 0.004);  // the corners beyond the circle
  EXPECT_NEAR(m.var_x, r * r / 3.0, 0.01 * r * r / 3.0);
  EXPECT_NEAR(m.var_y, p.zone(0).variance_per_axis(), 0.01 * r * r / 3.0);
}

TEST(Zone, TruncatedNormalStaysInTheZoneWithTheTruncatedVariance) {
  const double r = 0.2;
  const Perturbation p = Perturbation::create(spec(ToleranceModel::Bore, ToleranceDistribution::Normal, r), true);
  const AxisMoments m = moments(p, 200'000, r);
  EXPECT_LE(m.max_radius, r * (1.0 + 1e-12));
  const double v = p.zone(0).variance_per_axis();
  EXPECT_LT(v, std::pow(normal_sigma_mm(r, 0.95), 2));
  EXPECT_NEAR(m.var_x, v, 0.015 * v);
  EXPECT_NEAR(m.var_y, v, 0.015 * v);
}

TEST(Perturbation, JointModelMovesBothBoresOfAJointTogether) {
  ToleranceSpec s = spec(ToleranceModel::Joint, ToleranceDistribution::Normal);
  s.joint_radius_mm[index(Joint::F)] = 0.5;
  const Perturbation p = Perturbation::create(s, false);
  ASSERT_EQ(p.input_count(), kJointCount);
  EXPECT_EQ(p.input_name(index(Joint::F)), "F");
  EXPECT_DOUBLE_EQ(p.zone(index(Joint::F)).radius_mm, 0.5);
  EXPECT_DOUBLE_EQ(p.zone(index(Joint::A)).radius_mm, 0.2);
  std::vector<double> u(p.dimension_count(), 0.3);
  u[2 * index(Joint::F)] = 0.9;
  std::array<Vec2, kBoreCount> nominal, out;
  nominal.fill(Vec2::Zero());
  p.apply(u.data(), nominal, out);
  EXPECT_EQ(out[index(Bore::BoomF)], out[index(Bore::BucketF)]);
  EXPECT_GT(out[index(Bore::BoomF)].x(), 0.0);

  const Perturbation b = Perturbation::create(spec(ToleranceModel::Bore, ToleranceDistribution::Normal), false);
  EXPECT_EQ(b.input_count(), kBoreCount);
  EXPECT_EQ(b.input_name(index(Bore::BoomF)), "boom:F");
}

TEST(Perturbation, RejectsAnUnusableSpecNamingTheValue) {
  ToleranceSpec s = spec(ToleranceModel::Bore, ToleranceDistribution::Normal);
  s.containment = 1.0;
  try {
    Perturbation::create(s, false);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("containment"), std::string::npos);
  }
}

TEST(Sampler, PhiloxSampleDependsOnlyOnSeedAndIndex) {
  const PhiloxSampler s(42);
  double a[28], b[28], c[28];
  s.fill(123456789, 28, a);
  s.fill(5, 28, c);  // drawing another sample in between changes nothing
  s.fill(123456789, 28, b);
  for (int k = 0; k < 28; ++k) {
    EXPECT_EQ(a[k], b[k]);
    EXPECT_GT(a[k], 0.0);
    EXPECT_LT(a[k], 1.0);
  }
  EXPECT_NE(a[0], c[0]);
  const PhiloxSampler other(43);
  other.fill(123456789, 28, c);
  EXPECT_NE(a[0], c[0]);
}

TEST(Sampler, SobolRestartsAtAnyPointAndStaysInsideTheUnitCube) {
  SobolSampler s1(18, 1, 0), s2(18, 1, 0), s3(18, 1, 1);
  double a[18], b[18], c[18];
  s1.start(0);
  for (int i = 0; i < 100; ++i) s1.next(a);  // a = point 99
  s2.start(99);
  s2.next(b);
  s3.start(99);
  s3.next(c);
  for (int k = 0; k < 18; ++k) {
    EXPECT_EQ(a[k], b[k]);
    EXPECT_GT(a[k], 0.0);
    EXPECT_LT(a[k], 1.0);
  }
  EXPECT_NE(a[0], c[0]);  // another replicate has another shift
  // A shifted Sobol net keeps its stratification: 1024 points put 512 in each half per axis
  // (give or take the one point Boost skips at the start of the sequence).
  SobolSampler s(18, 9, 3);
  s.start(0);
  std::vector<int> lower(18, 0);
  for (int i = 0; i < 1024; ++i) {
    s.next(a);
    for (int k = 0; k < 18; ++k) lower[k] += a[k] < 0.5;
  }
  for (int k = 0; k < 18; ++k) EXPECT_NEAR(lower[k], 512, 1) << "dimension " << k;
}

TEST(Sampler, LatinHypercubeUsesEveryStratumOncePerDimension) {
  const int n = 1000, dims = 28;
  const LatinHypercube design(dims, n, 4, 2);
  const PhiloxSampler jitter(4);
  std::vector<std::vector<int>> used(dims, std::vector<int>(n, 0));
  double j[28], u[28];
  for (int i = 0; i < n; ++i) {
    jitter.fill(i, dims, j);
    design.fill(i, j, u);
    for (int k = 0; k < dims; ++k) {
      ASSERT_GT(u[k], 0.0);
      ASSERT_LT(u[k], 1.0);
      ++used[k][static_cast<int>(u[k] * n)];
    }
  }
  for (int k = 0; k < dims; ++k)
    for (int c = 0; c < n; ++c) ASSERT_EQ(used[k][c], 1) << "dimension " << k << " stratum " << c;
  // Another replicate is another design.
  const LatinHypercube other(dims, n, 4, 3);
  jitter.fill(0, dims, j);
  double v[28];
  design.fill(0, j, u);
  other.fill(0, j, v);
  EXPECT_NE(u[0], v[0]);
}

// The study's normal quantile (AS 241 with its own logarithm) against Boost.Math's inverse
// complementary error function in long double: within 1e-15 relative over the whole range
// the samplers give, from 2^-60 to 1 - 2^-53, central region, tails and the far tail.
TEST(NormalQuantile, AgreesWithBoostToOnePartIn10To15) {
  std::vector<double> ps;
  for (double e = -60.0; e <= -1.0; e += 0.01) ps.push_back(std::exp2(e));
  for (int k = 1; k < 20000; ++k) ps.push_back(double(k) / 20000.0);
  const std::size_t n = ps.size();
  for (std::size_t k = 0; k < n; ++k) ps.push_back(1.0 - ps[k]);  // exact: the upper tail
  double worst = 0.0, worst_p = 0.0;
  for (double p : ps) {
    if (!(p > 0.0 && p < 1.0)) continue;
    const double exact = static_cast<double>(-std::numbers::sqrt2_v<long double> * boost::math::erfc_inv(2.0L * p));
    const double z = standard_normal_quantile(p);
    const double rel = exact == 0.0 ? std::abs(z) : std::abs(z - exact) / std::abs(exact);
    if (rel > worst) {
      worst = rel;
      worst_p = p;
    }
  }
  std::printf("largest relative difference %.3g at p = %.17g\n", worst, worst_p);
  EXPECT_LT(worst, 1e-15) << "at p = " << worst_p;
  EXPECT_EQ(standard_normal_quantile(0.5), 0.0);
  EXPECT_EQ(standard_normal_quantile(0.25), -standard_normal_quantile(0.75));
}

// The SIMD lanes give the scalar function's bits on every Highway target compiled in and
// supported here, on random numbers of every region and the far tails.
TEST(NormalQuantile, SimdLanesGiveTheScalarBitsOnEveryTarget) {
  std::vector<double> ps;
  const PhiloxSampler s(11);
  std::vector<double> u(28);
  for (int i = 0; i < 2000; ++i) {
    s.fill(static_cast<std::uint64_t>(i), 28, u.data());
    for (double v : u) ps.push_back(v);
  }
  for (double e = -60.0; e <= -1.0; e += 0.37) {
    ps.push_back(std::exp2(e));
    ps.push_back(1.0 - std::exp2(e));
  }
  ps.push_back(0.5);
  ps.push_back(0.075);  // 0.5 - 0.425: the central region's edge
  ps.push_back(0.925);
  ps.push_back(std::exp(-25.0));  // sqrt(-ln p) = 5: the far tail's edge
  std::vector<double> expected(ps.size()), z(ps.size());
  for (std::size_t k = 0; k < ps.size(); ++k) expected[k] = standard_normal_quantile(ps[k]);
  const std::vector<std::int64_t> targets = hwy::SupportedAndGeneratedTargets();
  ASSERT_FALSE(targets.empty());
  for (std::int64_t target : targets) {
    hwy::SetSupportedTargetsForTest(target);
    std::fill(z.begin(), z.end(), -1.0);
    standard_normal_quantiles(ps.data(), ps.size(), z.data());
    for (std::size_t k = 0; k < ps.size(); ++k)
      ASSERT_EQ(std::bit_cast<std::uint64_t>(z[k]), std::bit_cast<std::uint64_t>(expected[k]))
          << hwy::TargetName(target) << " p = " << ps[k];
  }
  hwy::SetSupportedTargetsForTest(0);
}

// The SIMD Philox is a re-statement of Random123's Philox4x64-10, not another generator: on
// every compiled target each lane's four words are r123::Philox4x64's for its counter and key
// (keys and counters at the ends of their range, counters wrapping past 2^64), and the study's
// 16-sample fill gives PhiloxSampler::fill's numbers bit for bit.
TEST(PhiloxSimd, LanesGiveRandom123sWordsOnEveryTarget) {
  const std::uint64_t keys[][2] = {{0, 0}, {1, 0x7a6261722d6d63ULL}, {~0ULL, ~0ULL}, {0x0123456789abcdefULL, 42}};
  const std::uint64_t firsts[] = {0, 1, 16, 1000003, (1ULL << 63) - 3, ~0ULL - 7};
  const std::vector<std::int64_t> targets = hwy::SupportedAndGeneratedTargets();
  ASSERT_FALSE(targets.empty());
  for (std::int64_t target : targets) {
    hwy::SetSupportedTargetsForTest(target);
    for (const auto& key : keys)
      for (std::uint64_t first : firsts) {
        alignas(64) std::uint64_t words[32][detail::kBatchLanes];
        detail::philox_words_simd(key[0], key[1], first, 8, words);
        for (int l = 0; l < detail::kBatchLanes; ++l)
          for (int b = 0; b < 8; ++b) {
            const r123::Philox4x64::ctr_type c{{first + static_cast<std::uint64_t>(l), static_cast<std::uint64_t>(b), 0, 0}};
            const r123::Philox4x64::ctr_type expected = r123::Philox4x64()(c, r123::Philox4x64::key_type{{key[0], key[1]}});
            for (int k = 0; k < 4; ++k)
              ASSERT_EQ(words[4 * b + k][l], expected.v[k])
                  << hwy::TargetName(target) << " first " << first << " lane " << l << " block " << b << " word " << k;
          }
      }
    for (std::uint64_t seed : {1ULL, 7ULL, ~0ULL})
      for (int dims : {1, 5, 18, 28})
        for (std::uint64_t first : {0ULL, 4093ULL, ~0ULL - 3}) {
          const PhiloxSampler sampler(seed);
          std::vector<double> batch(16 * 32, -1.0), one(32, -1.0);
          sampler.fill16(first, dims, batch.data(), 32);
          for (int l = 0; l < 16; ++l) {
            sampler.fill(first + static_cast<std::uint64_t>(l), dims, one.data());
            for (int k = 0; k < dims; ++k)
              ASSERT_EQ(std::bit_cast<std::uint64_t>(batch[l * 32 + k]), std::bit_cast<std::uint64_t>(one[k]))
                  << hwy::TargetName(target) << " dims " << dims << " lane " << l << " k " << k;
            for (int k = dims; k < 32; ++k) ASSERT_EQ(batch[l * 32 + k], -1.0);  // nothing beyond dims
          }
        }
  }
  hwy::SetSupportedTargetsForTest(0);
}

}  // namespace
}  // namespace zbar::tolerance
