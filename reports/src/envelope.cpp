#include "zbar/reports/envelope.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/convex_hull_2.h>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

namespace zbar::reports {

namespace {
std::string matrix_text(const Eigen::Matrix2d& m) {
  return "[[" + std::to_string(m(0, 0)) + ", " + std::to_string(m(0, 1)) + "], [" + std::to_string(m(1, 0)) + ", " +
         std::to_string(m(1, 1)) + "]]";
}
}  // namespace

Ellipse ellipse_from_covariance(const Eigen::Matrix2d& cov, double probability) {
  if (!(probability > 0.0 && probability < 1.0))
    throw std::invalid_argument("ellipse probability " + std::to_string(probability) + " must lie strictly between 0 and 1");
  if (!cov.allFinite()) throw std::invalid_argument("covariance " + matrix_text(cov) + " is not finite");
  const double scale = std::max(std::abs(cov(0, 0)) + std::abs(cov(1, 1)), 1e-300);
  if (std::abs(cov(0, 1) - cov(1, 0)) > 1e-9 * scale)
    throw std::invalid_argument("covariance " + matrix_text(cov) + " is not symmetric");
  const Eigen::Vector2d lambda = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(cov, Eigen::EigenvaluesOnly).eigenvalues();
  if (lambda(0) < -1e-9 * scale) throw std::invalid_argument("covariance " + matrix_text(cov) + " is not positive semi-definite");
  return error_ellipse(cov, probability);
}

std::vector<Eigen::Vector2d> ellipse_outline(const Eigen::Vector2d& centre, const Ellipse& e, int count) {
  if (count < 3) throw std::invalid_argument("ellipse outline needs at least 3 points, got " + std::to_string(count));
  const double t = e.angle_deg * std::numbers::pi / 180.0;
  const Eigen::Vector2d u(std::cos(t), std::sin(t)), v(-std::sin(t), std::cos(t));
  std::vector<Eigen::Vector2d> out;
  out.reserve(count + 1);
  for (int i = 0; i <= count; ++i) {
    const double s = 2.0 * std::numbers::pi * (i == count ? 0 : i) / count;
    out.push_back(centre + e.a * std::cos(s) * u + e.b * std::sin(s) * v);
  }
  return out;
}

std::vector<Eigen::Vector2d> convex_hull(const std::vector<double>& x, const std::vector<double>& y) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  if (x.size() != y.size())
    throw std::invalid_argument("convex hull: " + std::to_string(x.size()) + " x values but " + std::to_string(y.size()) + " y values");
  std::vector<Kernel::Point_2> points;
  points.reserve(x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) throw std::invalid_argument("convex hull: point " + std::to_string(i) + " is not finite");
    points.emplace_back(x[i], y[i]);
  }
  std::vector<Kernel::Point_2> hull;
  CGAL::convex_hull_2(points.begin(), points.end(), std::back_inserter(hull));
  std::vector<Eigen::Vector2d> out;
  out.reserve(hull.size());
  for (const auto& p : hull) out.emplace_back(p.x(), p.y());
  return out;
}

double radial_density(const Eigen::Vector2d& mean, const Eigen::Matrix2d& cov, double r) {
  if (r < 0.0) return 0.0;
  const double det = cov.determinant();
  if (!(det > 0.0)) throw std::invalid_argument("radial density: covariance " + matrix_text(cov) + " is singular");
  const Eigen::Matrix2d inv = cov.inverse();
  const double norm = 1.0 / (2.0 * std::numbers::pi * std::sqrt(det));
  // The integrand is smooth and periodic in the angle, so the trapezoidal rule converges
  // geometrically; 256 nodes are far beyond plotting accuracy.
  const int n = 256;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    const double t = 2.0 * std::numbers::pi * i / n;
    const Eigen::Vector2d d = Eigen::Vector2d(r * std::cos(t), r * std::sin(t)) - mean;
    sum += std::exp(-0.5 * d.dot(inv * d));
  }
  return r * norm * sum * (2.0 * std::numbers::pi / n);
}

}  // namespace zbar::reports
