#pragma once
// A road profile of an ISO 8608 class: displacement PSD Gd(n) = Gd(n0) (n / n0)^-2,
// n0 = 0.1 cycle/m, over the standard's band 0.011-2.83 cycle/m, realised as a sum of
// cosines with seeded random phases and frequencies jittered inside their bins (so the
// profile does not repeat), each scaled by the tyre patch's moving average (sinc).
// Tabulated once on a 5 cm grid and read with C1 cubic Hermite interpolation.

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include "zbar/simulation/scenario.hpp"

namespace zbar::simulation::detail {

class Road {
 public:
  Road() = default;
  Road(RoadClass c, double x_min, double x_max, double contact_length_m, std::uint64_t seed) : x0_(x_min) {
    const int n_points = static_cast<int>(std::ceil((x_max - x_min) / dx_)) + 4;
    h_.assign(n_points, 0.0);
    if (c == RoadClass::Level) return;
    // Geometric-mean Gd(n0) of the classes, m^3 (ISO 8608 table): A 16e-6, x4 per class.
    const double gd0 = 16e-6 * std::pow(4.0, static_cast<int>(c) - static_cast<int>(RoadClass::A));
    const double n0 = 0.1, n_lo = 0.011, n_hi = 2.83;
    const int components = 400;
    const double dn = (n_hi - n_lo) / components;
    std::mt19937_64 engine(seed ^ 0x726f6164ULL);  // the road's own stream
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::vector<double> amp(components), freq(components), phase(components);
    for (int i = 0; i < components; ++i) {
      const double n = n_lo + (i + unit(engine)) * dn;
      const double arg = std::numbers::pi * n * contact_length_m;
      const double envelope = arg > 1e-9 ? std::abs(std::sin(arg) / arg) : 1.0;
      amp[i] = std::sqrt(2.0 * gd0 * std::pow(n / n0, -2.0) * dn) * envelope;
      freq[i] = 2.0 * std::numbers::pi * n;
      phase[i] = 2.0 * std::numbers::pi * unit(engine);
    }
    for (int k = 0; k < n_points; ++k) {
      const double x = x0_ + (k - 1) * dx_;
      double s = 0.0;
      for (int i = 0; i < components; ++i) s += amp[i] * std::cos(freq[i] * x + phase[i]);
      h_[k] = s;
    }
    // Zero at the start, so the machine is parked on its own level at x = 0.
    const double h_start = height(0.0);
    for (double& v : h_) v -= h_start;
  }
  // Height (m) and slope at x (m); clamped to the tabulated range.
  double height(double x) const { double s; return eval(x, s); }
  double eval(double x, double& slope) const {
    double u = (x - x0_) / dx_ + 1.0;
    const int last = static_cast<int>(h_.size()) - 3;
    if (u < 1.0) u = 1.0;
    if (u > last) u = last;
    const int k = static_cast<int>(u);
    const double t = u - k;
    const double p0 = h_[k - 1], p1 = h_[k], p2 = h_[k + 1], p3 = h_[k + 2];
    const double m1 = 0.5 * (p2 - p0), m2 = 0.5 * (p3 - p1);  // Catmull-Rom tangents, per grid step
    const double t2 = t * t, t3 = t2 * t;
    const double h = (2 * t3 - 3 * t2 + 1) * p1 + (t3 - 2 * t2 + t) * m1 + (-2 * t3 + 3 * t2) * p2 + (t3 - t2) * m2;
    slope = ((6 * t2 - 6 * t) * p1 + (3 * t2 - 4 * t + 1) * m1 + (-6 * t2 + 6 * t) * p2 + (3 * t2 - 2 * t) * m2) / dx_;
    return h;
  }

 private:
  double x0_ = 0.0;
  double dx_ = 0.05;
  std::vector<double> h_;
};

}  // namespace zbar::simulation::detail
