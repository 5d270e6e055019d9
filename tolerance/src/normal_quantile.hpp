#pragma once
// The standard normal quantile (inverse CDF) of the tolerance study, in one definition that
// the scalar reference and every SIMD target evaluate operation for operation (internal).
//
// Wichura's algorithm AS 241 (PPND16, Applied Statistics 37(3), 1988): a rational function
// of degree 7 in (0.180625 - q^2) for |p - 1/2| <= 0.425, otherwise of sqrt(-ln min(p, 1-p)),
// accurate to about 1 part in 10^16. The logarithm is fdlibm's method (reduction to
// m * 2^k with m in [sqrt(2)/2, sqrt(2)), then s = f / (2 + f) and a degree-14 odd series),
// written here so that every target computes the same bits: libm may dispatch to an FMA
// variant, and Highway's MulAdd fuses on AVX2 / AVX-512 but not on SSE4. Every operation
// below is one IEEE add, subtract, multiply, divide or square root, in the order written;
// the files that use this are built with -ffp-contract=off.
//
// Domain: p in (0, 1), a normal double (the samplers never give 0, 1 or a subnormal).

#include <bit>
#include <cmath>
#include <cstdint>

namespace zbar::tolerance::detail {

struct NormalQuantileCoefficients {
  // Central region: q * A(r) / B(r), r = 0.180625 - q^2.
  static constexpr double a[8] = {3.3871328727963666080e0, 1.3314166789178437745e+2, 1.9715909503065514427e+3,
                                  1.3731693765509461125e+4, 4.5921953931549871457e+4, 6.7265770927008700853e+4,
                                  3.3430575583588128105e+4, 2.5090809287301226727e+3};
  static constexpr double b[8] = {1.0, 4.2313330701600911252e+1, 6.8718700749205790830e+2,
                                  5.3941960214247511077e+3, 2.1213794301586595867e+4, 3.9307895800092710610e+4,
                                  2.8729085735721942674e+4, 5.2264952788528545610e+3};
  // r = sqrt(-ln min(p, 1-p)) <= 5: C(r - 1.6) / D(r - 1.6).
  static constexpr double c[8] = {1.42343711074968357734e0, 4.63033784615654529590e0, 5.76949722146069140550e0,
                                  3.64784832476320460504e0, 1.27045825245236838258e0, 2.41780725177450611770e-1,
                                  2.27238449892691845833e-2, 7.74545014278341407640e-4};
  static constexpr double d[8] = {1.0, 2.05319162663775882187e0, 1.67638483018380384940e0,
                                  6.89767334985100004550e-1, 1.48103976427480074590e-1, 1.51986665636164571966e-2,
                                  5.47593808499534494600e-4, 1.05075007164441684324e-9};
  // r > 5: E(r - 5) / F(r - 5).
  static constexpr double e[8] = {6.65790464350110377720e0, 5.46378491116411436990e0, 1.78482653991729133580e0,
                                  2.96560571828504891230e-1, 2.65321895265761230930e-2, 1.24266094738807843860e-3,
                                  2.71155556874348757815e-5, 2.01033439929228813265e-7};
  static constexpr double f[8] = {1.0, 5.99832206555887937690e-1, 1.36929880922735805310e-1,
                                  1.48753612908506148525e-2, 7.86869131145613259100e-4, 1.84631831751005468180e-5,
                                  1.42151175831644588870e-7, 2.04426310338993978564e-15};
  static constexpr double split1 = 0.425, split2 = 5.0, const1 = 0.180625, const2 = 1.6;
};

struct LogCoefficients {
  static constexpr double lg[8] = {0.0, 6.666666666666735130e-01, 3.999999999940941908e-01, 2.857142874366239149e-01,
                                   2.222219843214978396e-01, 1.818357216161805012e-01, 1.531383769920937332e-01,
                                   1.479819860511658591e-01};
  static constexpr double ln2_hi = 6.93147180369123816490e-01;  // ln 2's leading 32 bits: k * ln2_hi is exact
  static constexpr double ln2_lo = 1.90821492927058770002e-10;
  static constexpr double sqrt2 = 1.41421356237309504880;
  static constexpr std::uint64_t mantissa_mask = 0x000fffffffffffffULL;
  static constexpr std::uint64_t exponent_one = 0x3ff0000000000000ULL;
};

// Horner's scheme, highest coefficient first: (((c7 r + c6) r + ...) r + c0.
inline double horner7(const double (&c)[8], double r) {
  double v = c[7];
  for (int k = 6; k >= 0; --k) v = v * r + c[k];
  return v;
}

// ln x for a positive normal x, within an ulp.
inline double log_positive(double x) {
  using L = LogCoefficients;
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(x);
  double k = double(static_cast<std::int64_t>(bits >> 52) - 1023);
  double m = std::bit_cast<double>((bits & L::mantissa_mask) | L::exponent_one);  // [1, 2)
  if (m > L::sqrt2) {
    m = m * 0.5;
    k = k + 1.0;
  }
  const double f = m - 1.0;
  const double s = f / (2.0 + f);
  const double z = s * s;
  const double w = z * z;
  const double t1 = w * (L::lg[2] + w * (L::lg[4] + w * L::lg[6]));
  const double t2 = z * (L::lg[1] + w * (L::lg[3] + w * (L::lg[5] + w * L::lg[7])));
  const double big_r = t2 + t1;
  const double hfsq = 0.5 * f * f;
  return k * L::ln2_hi - ((hfsq - (s * (hfsq + big_r) + k * L::ln2_lo)) - f);
}

// Phi^-1(p), the standard normal quantile.
inline double standard_normal_quantile(double p) {
  using C = NormalQuantileCoefficients;
  const double q = p - 0.5;
  if (std::abs(q) <= C::split1) {
    const double r = C::const1 - q * q;
    return q * horner7(C::a, r) / horner7(C::b, r);
  }
  double r = q < 0.0 ? p : 1.0 - p;
  r = std::sqrt(-log_positive(r));
  double v;
  if (r <= C::split2) {
    r = r - C::const2;
    v = horner7(C::c, r) / horner7(C::d, r);
  } else {
    r = r - C::split2;
    v = horner7(C::e, r) / horner7(C::f, r);
  }
  return q < 0.0 ? -v : v;
}

}  // namespace zbar::tolerance::detail
