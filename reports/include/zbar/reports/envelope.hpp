#pragma once
// Error ellipses of a 2x2 covariance and the exact envelope (convex hull, CGAL) of a
// sample cloud. Units: whatever the inputs carry (mm in the study report); angles in
// degrees, counter-clockwise from +x.

#include <vector>

#include <Eigen/Core>

namespace zbar::reports {

// Semi-axes a >= b and the direction of a.
struct Ellipse {
  double a = 0.0;
  double b = 0.0;
  double angle_deg = 0.0;  // in (-90, 90]
};

// The ellipse that holds `probability` of a bivariate normal with this covariance:
// x^T cov^-1 x = -2 ln(1 - probability) (chi-square with 2 degrees of freedom).
// Throws std::invalid_argument unless 0 < probability < 1 and cov is symmetric positive
// semi-definite (within rounding) and finite.
Ellipse ellipse_from_covariance(const Eigen::Matrix2d& cov, double probability);

// `count` points on the ellipse centred at `centre`, the first repeated at the end.
std::vector<Eigen::Vector2d> ellipse_outline(const Eigen::Vector2d& centre, const Ellipse& e, int count = 121);

// The convex hull of the points, counter-clockwise, without repeated end point; exact
// predicates (CGAL), so near-collinear samples never make it wrong. Empty input -> empty.
std::vector<Eigen::Vector2d> convex_hull(const std::vector<double>& x, const std::vector<double>& y);

// Probability density of the radius |X| of X ~ N(mean, cov) at r >= 0, by quadrature over
// the angle (exact for any mean and covariance, the Rayleigh density when isotropic).
double radial_density(const Eigen::Vector2d& mean, const Eigen::Matrix2d& cov, double r);

}  // namespace zbar::reports
