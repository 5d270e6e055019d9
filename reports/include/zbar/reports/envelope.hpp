#pragma once
// Error ellipses of a 2x2 covariance and the exact envelope (convex hull, CGAL) of a
// sample cloud. Units: whatever the inputs carry (mm in the study report); angles in
// degrees, counter-clockwise from +x.

#include <vector>

#include <Eigen/Core>

#include "zbar/kinematics/linearised.hpp"

namespace zbar::reports {

// Semi-axes a >= b and the direction of a, angle in (-90, 90]: the one definition shared
// with the tolerance engine (kinematics/linearised.hpp).
using ::zbar::Ellipse;

// The ellipse that holds `probability` of a bivariate normal with this covariance:
// x^T cov^-1 x = -2 ln(1 - probability) (chi-square with 2 degrees of freedom), computed by
// zbar::error_ellipse once the input is checked, so the report's ellipses are the engine's.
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
