#include "zbar/calibration/calibrate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <boost/math/distributions/chi_squared.hpp>

#include "observation_model.hpp"
#include "zbar/kinematics/enum_names.hpp"
#include "zbar/kinematics/number_text.hpp"
#include "zbar/kinematics/linearised.hpp"

namespace zbar::calibration {

const char* ToString(RobustLoss l) {
  switch (l) {
    case RobustLoss::None: return "none";
    case RobustLoss::Huber: return "huber";
    case RobustLoss::Cauchy: return "cauchy";
  }
  return "unknown";
}

bool FromString(std::string_view name, RobustLoss* l) { return value_named(kRobustLosses, name, l); }

const char* ToString(CalibrationStatus s) {
  switch (s) {
    case CalibrationStatus::Converged: return "converged";
    case CalibrationStatus::NoConvergence: return "no convergence";
    case CalibrationStatus::Misfit: return "misfit";
    case CalibrationStatus::Failed: return "failed";
  }
  return "unknown";
}
bool FromString(std::string_view name, CalibrationStatus* s) { return value_named(kCalibrationStatuses, name, s); }

namespace {
std::string num(double v) { return message_text(v); }
std::string fixed(double v, int digits) { return fixed_text(v, digits); }
}  // namespace

bool CalibrationOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (!(loss_scale > 0.0) || !std::isfinite(loss_scale))
    return fail("loss_scale: value " + num(loss_scale) + " must be positive (sigmas)");
  if (prior_scale_rounds < 1)
    return fail("prior_scale_rounds: value " + std::to_string(prior_scale_rounds) + " must be at least 1");
  if (max_iterations < 1)
    return fail("max_iterations: value " + std::to_string(max_iterations) + " must be at least 1");
  for (auto [field, v] : {std::pair{"function_tolerance", function_tolerance},
                          std::pair{"gradient_tolerance", gradient_tolerance},
                          std::pair{"parameter_tolerance", parameter_tolerance}})
    if (!(v > 0.0) || !std::isfinite(v))
      return fail(std::string(field) + ": value " + num(v) + " must be positive");
  if (!(prior_scale >= 0.0) || !std::isfinite(prior_scale))
    return fail("prior_scale: value " + num(prior_scale) + " must be positive, or 0 to estimate it");
  if (!(misfit_probability >= 0.0 && misfit_probability < 1.0))
    return fail("misfit_probability: value " + num(misfit_probability) + " must lie in [0, 1) (0: never a misfit)");
  if (!(unidentifiable_std_ratio > 0.0 && unidentifiable_std_ratio < 1.0))
    return fail("unidentifiable_std_ratio: value " + num(unidentifiable_std_ratio) +
                                " must lie strictly between 0 and 1");
  return true;
}

void CalibrationOptions::validate() const {
  if (std::string why; !IsValid(&why)) throw std::invalid_argument(why);
}

std::string UnseenDirection::description() const {
  std::string s;
  for (const auto& [key, mm] : components) s += (s.empty() ? "" : ", ") + key + (mm >= 0 ? " +" : " ") + fixed(mm, 4);
  return "mainly " + (components.empty() ? std::string("?") : components.front().first) + ": " + s +
         " mm per prior sigma (posterior std " + fixed(100.0 * std_ratio, 0) + "% of prior)";
}

namespace {

using detail::kOffsetCount;

// Quantities the unidentifiability analysis is stated in: the 14 link lengths, then the
// frame bores' coordinates (they are absolute: the measurements are in frame coordinates).
constexpr int kFrameCoordinateCount = 6;
constexpr int kQuantityCount = kBorePairCount + kFrameCoordinateCount;

std::vector<std::string> quantity_names() {
  std::vector<std::string> names;
  for (const BorePair& p : bore_pairs()) names.push_back(bore_pair_name(p));
  for (Bore b : {Bore::FrameA, Bore::FrameB, Bore::FrameC}) {
    names.push_back(bore_name(b) + " x");
    names.push_back(bore_name(b) + " y");
  }
  return names;
}

// d(quantities)/d(bore coordinates) at the given bores.
Eigen::MatrixXd quantity_jacobian(const std::array<Vec2, kBoreCount>& bores) {
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(kQuantityCount, kBoreParameterCount);
  Q.topRows(kBorePairCount) = link_length_jacobian(bores);
  int row = kBorePairCount;
  for (Bore b : {Bore::FrameA, Bore::FrameB, Bore::FrameC}) {
    Q(row++, 2 * index(b)) = 1.0;
    Q(row++, 2 * index(b) + 1) = 1.0;
  }
  return Q;
}

std::unique_ptr<ceres::LossFunction> make_loss(const CalibrationOptions& o) {
  switch (o.loss) {
    case RobustLoss::None: return nullptr;
    case RobustLoss::Huber: return std::make_unique<ceres::HuberLoss>(o.loss_scale);
    case RobustLoss::Cauchy: return std::make_unique<ceres::CauchyLoss>(o.loss_scale);
  }
  return nullptr;
}

struct ResidualStats {
  double whitened_rms = 0.0;
  std::optional<double> point_rms_mm, angle_rms_deg;
};

ResidualStats stats_of(const MeasurementSet& m, const Eigen::VectorXd& whitened) {
  ResidualStats s;
  double all = 0.0, points = 0.0, angles = 0.0;
  int n_points = 0, n_angles = 0, row = 0;
  for (const Observation& o : m.observations) {
    const int n = detail::residual_count(o);
    for (int k = 0; k < n; ++k) {
      const double w = whitened[row + k];
      all += w * w;
      const double raw = w * o.sigma;
      if (o.kind == ObservationKind::Point) {
        points += raw * raw;
        ++n_points;
      } else {
        angles += raw * raw;
        ++n_angles;
      }
    }
    row += n;
  }
  s.whitened_rms = std::sqrt(all / std::max(1, row));
  if (n_points) s.point_rms_mm = std::sqrt(points / n_points);
  if (n_angles) s.angle_rms_deg = std::sqrt(angles / n_angles);
  return s;
}


constexpr double kMinSeenForScale = 5.0;

std::unique_ptr<ceres::Problem> build_problem(const detail::ObservationContext& context, const MeasurementSet& m,
                                              const CalibrationOptions& options, const Eigen::VectorXd& prior_sigma,
                                              std::vector<double>& geometry, std::array<double, kOffsetCount>& offsets) {
  auto problem = std::make_unique<ceres::Problem>();
  for (const Observation& o : m.observations)
    problem->AddResidualBlock(detail::make_observation_cost(context, m.poses[o.pose], o), make_loss(options).release(),
                              geometry.data(), offsets.data());
  const int G = static_cast<int>(geometry.size());
  ceres::Matrix A = ceres::Matrix::Zero(G, G);
  for (int i = 0; i < G; ++i) A(i, i) = 1.0 / prior_sigma[i];
  problem->AddResidualBlock(new ceres::NormalPrior(A, ceres::Vector::Zero(G)), nullptr, geometry.data());
  if (!options.fit_sensor_offsets) problem->SetParameterBlockConstant(offsets.data());
  return problem;
}

void solve(ceres::Problem& problem, const CalibrationOptions& options, ceres::Solver::Summary& cs) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = options.function_tolerance;
  so.gradient_tolerance = options.gradient_tolerance;
  so.parameter_tolerance = options.parameter_tolerance;
  so.logging_type = ceres::SILENT;
  so.num_threads = 1;
  ceres::Solve(so, &problem, &cs);
}

// The prior scale that maximises the evidence p(data | scale) of the model linearised at the
// current estimate: z = J theta + e, e ~ N(0, I) (whitened, robust weights applied),
// theta ~ N(0, diag(scale^2 sigma^2)) for the geometry and a wide N(0, (100 mm)^2) for the
// offsets. Parameter-space form, so the cost does not grow with the number of observations:
//   -2 log p = z'z - b'(L^-1 + H)^-1 b + log det(I + L^1/2 H L^1/2),  H = J'J, b = J'z.
// Searched on [1, 10]: never narrower than the drawing.
double evidence_scale(const MeasurementSet& m, const Eigen::MatrixXd& J_full, const Eigen::VectorXd& r,
                      const std::vector<double>& geometry,
                      const CalibrationOptions& options, const Eigen::VectorXd& tolerance_sigma, int G, int n_offsets) {
  const int P = G + n_offsets;
  Eigen::MatrixXd J = J_full.leftCols(P);
  Eigen::VectorXd theta(P);
  for (int i = 0; i < G; ++i) theta[i] = geometry[static_cast<std::size_t>(i)];
  theta.tail(n_offsets).setZero();  // the offsets' wide prior is centred anywhere: take 0
  // The linear model's pseudo-observations: r(theta) ~ r_hat + J (theta - theta_hat) = J theta - z.
  Eigen::VectorXd z = J * theta - r;
  if (options.loss != RobustLoss::None) {
    const auto loss = make_loss(options);
    int row = 0;
    for (const Observation& o : m.observations) {  // the rows of one observation share its weight
      const int n = detail::residual_count(o);
      double rho[3];
      loss->Evaluate(r.segment(row, n).squaredNorm(), rho);
      const double w = std::sqrt(std::max(0.0, rho[1]));
      J.middleRows(row, n) *= w;
      z.segment(row, n) *= w;
      row += n;
    }
  }
  const Eigen::MatrixXd H = J.transpose() * J;
  const Eigen::VectorXd b = J.transpose() * z;
  constexpr double kOffsetPriorMm = 100.0;
  auto minus_two_log_evidence = [&](double log_scale) {
    Eigen::VectorXd s(P);
    s.head(G) = tolerance_sigma * std::exp(log_scale);
    s.tail(n_offsets).setConstant(kOffsetPriorMm);
    const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(P, P) + s.asDiagonal() * H * s.asDiagonal();
    const Eigen::LLT<Eigen::MatrixXd> llt(A);
    // (L^-1 + H)^-1 = S (I + S H S)^-1 S with S = L^1/2.
    const Eigen::VectorXd sb = s.asDiagonal() * b;
    const double quad = sb.dot(llt.solve(sb));
    return z.squaredNorm() - quad + 2.0 * llt.matrixLLT().diagonal().array().log().sum();
  };
  // The scale is only worth estimating when the data determine enough combinations of the
  // geometry (effective number sum lambda/(1+lambda) of the prior-whitened information at
  // scale 1, offsets aside); from a handful, the evidence is too flat to trust.
  {
    Eigen::VectorXd s(P);
    s.head(G) = tolerance_sigma;
    s.tail(n_offsets).setConstant(kOffsetPriorMm);
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> e(s.asDiagonal() * H * s.asDiagonal());
    double seen = -n_offsets;
    for (int i = 0; i < P; ++i) seen += std::max(0.0, e.eigenvalues()[i]) / (1.0 + std::max(0.0, e.eigenvalues()[i]));
    if (seen < kMinSeenForScale) return 1.0;
  }
  // Golden-section search on log(scale).
  double lo = 0.0, hi = std::log(10.0);
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
  double f1 = minus_two_log_evidence(x1), f2 = minus_two_log_evidence(x2);
  for (int it = 0; it < 60 && hi - lo > 1e-4; ++it) {
    if (f1 < f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - g * (hi - lo);
      f1 = minus_two_log_evidence(x1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + g * (hi - lo);
      f2 = minus_two_log_evidence(x2);
    }
  }
  const double best = 0.5 * (lo + hi);
  // The boundary itself can be better than the bracket's interior.
  return minus_two_log_evidence(0.0) <= minus_two_log_evidence(best) ? 1.0 : std::exp(best);
}

// The checks before any solve: the data must be able to fit what is asked. Returns the
// whitened residuals at the prior (the "before" of the report).
Eigen::VectorXd refuse_unfittable(const detail::ObservationContext& context, const MeasurementSet& m, const Model& prior,
                                  const CalibrationOptions& options, int G, int n_offsets) {
  if (m.observations.empty())
    throw CalibrationRefused("no observations in " + m.source + ": there is nothing to calibrate against");
  require_poses_assemble(m, prior);
  const int values = m.value_count();
  if (values <= n_offsets)
    throw CalibrationRefused(
        "too few observations: " + std::to_string(values) + " measured value(s) cannot fit the " +
        std::to_string(n_offsets) +
        " stroke-sensor offsets, which have no prior, and leave a degree of freedom to check the fit; measure at "
        "least " + std::to_string(n_offsets + 1) + " values (a point counts two) or fix the offsets at zero");

  const std::vector<double> geometry(static_cast<std::size_t>(G), 0.0);
  const std::array<double, kOffsetCount> offsets{0.0, 0.0};
  Eigen::VectorXd r_before;
  Eigen::MatrixXd J_start;
  if (!detail::evaluate_observations(context, m.poses, m.observations, geometry.data(), offsets.data(), r_before,
                                     &J_start))
    throw std::logic_error("calibration: a pose that assembles does not evaluate");
  // Each offset to be fitted needs an observation that depends on its cylinder.
  if (options.fit_sensor_offsets) {
    const char* which[2] = {"boom", "bucket"};
    const char* seen_by[2] = {"any point D..I or any body angle",
                              "the pins G, H or I, or the bell crank, bucket link or bucket angle"};
    for (int k = 0; k < kOffsetCount; ++k)
      if (!(J_start.col(G + k).norm() > 1e-12))
        throw CalibrationRefused(std::string("too few observations: the ") + which[k] +
                                 " stroke-sensor offset cannot be fitted, because no observation depends on the " +
                                 which[k] + " cylinder; measure " + seen_by[k] + ", or fix the offsets at zero");
  }
  return r_before;
}

// The MAP fit, with its prior scale: given, or estimated by solving, re-estimating the scale
// at the estimate and solving again until it settles (it moves little after the first round)
// or the rounds run out. The scale reported is the one the last solve, and so the posterior
// covariance, used: a re-estimate that no solve used is dropped.
struct Fit {
  std::unique_ptr<ceres::Problem> problem;
  ceres::Solver::Summary solver;
  double prior_scale = 1.0;
  int total_iterations = 0, solves = 0;  // over every round of the prior-scale estimate
};

Fit fit(const detail::ObservationContext& context, const MeasurementSet& m, const CalibrationOptions& options,
        const Eigen::VectorXd& tolerance_sigma, std::vector<double>& geometry, std::array<double, kOffsetCount>& offsets,
        int G, int n_offsets) {
  const bool estimate_scale = options.prior_scale == 0.0;
  double kappa = estimate_scale ? 1.0 : options.prior_scale;
  Fit f;
  for (int round = 0; round < options.prior_scale_rounds; ++round) {
    f.problem = build_problem(context, m, options, tolerance_sigma * kappa, geometry, offsets);
    f.prior_scale = kappa;
    solve(*f.problem, options, f.solver);
    f.total_iterations += f.solver.num_successful_steps + f.solver.num_unsuccessful_steps;
    ++f.solves;
    if (!estimate_scale || f.solver.termination_type == ceres::FAILURE ||
        f.solver.termination_type == ceres::USER_FAILURE)
      break;
    Eigen::VectorXd r;
    Eigen::MatrixXd J;
    if (!detail::evaluate_observations(context, m.poses, m.observations, geometry.data(), offsets.data(), r, &J)) break;
    const double next = evidence_scale(m, J, r, geometry, options, tolerance_sigma, G, n_offsets);
    if (std::abs(next - kappa) <= 0.01 * kappa) break;  // settled: within 1% of the scale just used
    kappa = next;
  }
  return f;
}

// The posterior covariance (ceres::Covariance) and what is read off it: parameters,
// correlations, offsets and the as-built bores. False when the covariance cannot be computed.
bool fill_posterior(ceres::Problem& problem, const Machine& machine, const detail::ParameterLayout& layout,
                    const CalibrationOptions& options, std::vector<double>& geometry,
                    std::array<double, kOffsetCount>& offsets, CalibrationSummary& s) {
  const int G = layout.geometry_count;
  const int n_offsets = options.fit_sensor_offsets ? kOffsetCount : 0;
  const int P = G + n_offsets;
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.num_threads = 1;
  ceres::Covariance covariance(co);
  std::vector<const double*> blocks{geometry.data()};
  if (options.fit_sensor_offsets) blocks.push_back(offsets.data());
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> cov(P, P);
  if (!covariance.Compute(blocks, &problem) || !covariance.GetCovarianceMatrix(blocks, cov.data())) return false;
  s.covariance = cov;
  s.parameters.resize(P);
  for (int i = 0; i < G; ++i) s.parameters[i] = geometry[static_cast<std::size_t>(i)];
  for (int k = 0; k < n_offsets; ++k) s.parameters[G + k] = offsets[static_cast<std::size_t>(k)];
  s.parameter_names = layout.geometry_names;
  if (options.fit_sensor_offsets) {
    s.parameter_names.push_back("offset:boom");
    s.parameter_names.push_back("offset:bucket");
  }
  const Eigen::VectorXd std_dev = s.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  s.correlation = s.covariance;
  for (int i = 0; i < P; ++i)
    for (int j = 0; j < P; ++j)
      s.correlation(i, j) = std_dev[i] > 0 && std_dev[j] > 0 ? s.covariance(i, j) / (std_dev[i] * std_dev[j]) : 0.0;
  s.boom_offset = {options.fit_sensor_offsets, offsets[0], options.fit_sensor_offsets ? std_dev[G] : 0.0};
  s.bucket_offset = {options.fit_sensor_offsets, offsets[1], options.fit_sensor_offsets ? std_dev[G + 1] : 0.0};

  s.as_built = machine;
  for (int b = 0; b < kBoreCount; ++b) {
    const int col = layout.column_of[b];
    s.as_built.bores[b] = machine.bores[b] + Vec2(geometry[static_cast<std::size_t>(col)],
                                                  geometry[static_cast<std::size_t>(col + 1)]);
    s.as_built.bore_is_as_built[b] = true;
    s.bore_std_mm[b] = Vec2(std_dev[col], std_dev[col + 1]);
  }
  return true;
}

// Every link length with its posterior, prior and tolerance std, and the combinations of
// lengths and frame-bore coordinates the data do not see.
void fill_lengths(const Machine& machine, const detail::ParameterLayout& layout, const CalibrationOptions& options,
                  const Eigen::VectorXd& tolerance_sigma, const Eigen::VectorXd& prior_sigma, CalibrationSummary& s) {
  const int G = layout.geometry_count;
  const Eigen::MatrixXd Mq = quantity_jacobian(s.as_built.bores) * layout.selection;  // kQuantityCount x G
  const Eigen::MatrixXd prior_cov = prior_sigma.array().square().matrix().asDiagonal();
  const Eigen::MatrixXd tolerance_cov = tolerance_sigma.array().square().matrix().asDiagonal();
  const Eigen::MatrixXd Tq = Mq * tolerance_cov * Mq.transpose();
  const Eigen::MatrixXd Pq = Mq * prior_cov * Mq.transpose();
  const Eigen::MatrixXd Cq = Mq * s.covariance.topLeftCorner(G, G) * Mq.transpose();
  const auto nominal = machine.nominal_bores();
  for (int i = 0; i < kBorePairCount; ++i) {
    const BorePair& p = bore_pairs()[static_cast<std::size_t>(i)];
    LengthEstimate& L = s.lengths[static_cast<std::size_t>(i)];
    L.key = bore_pair_name(p);
    L.nominal_mm = (nominal[index(p.first)] - nominal[index(p.second)]).norm();
    L.prior_mm = (machine.bores[index(p.first)] - machine.bores[index(p.second)]).norm();
    L.estimate_mm = (s.as_built.bores[index(p.first)] - s.as_built.bores[index(p.second)]).norm();
    L.std_mm = std::sqrt(std::max(0.0, Cq(i, i)));
    L.prior_std_mm = std::sqrt(std::max(0.0, Pq(i, i)));
    L.tolerance_std_mm = std::sqrt(std::max(0.0, Tq(i, i)));
    L.identified = L.std_mm < options.unidentifiable_std_ratio * L.prior_std_mm;
    if (!L.identified) s.unidentifiable_lengths.push_back(L.key);
  }
  {
    // Whiten the quantities by their prior (on the range of Pq: some are functions of
    // others), then the posterior-to-prior variance ratio of every combination is an
    // eigenvalue of the whitened posterior; ratios near 1 are what the data do not see.
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> pe(Pq);
    const double floor = 1e-10 * pe.eigenvalues().maxCoeff();
    std::vector<int> kept;
    for (int i = 0; i < kQuantityCount; ++i)
      if (pe.eigenvalues()[i] > floor) kept.push_back(i);
    const int r = static_cast<int>(kept.size());
    Eigen::MatrixXd U(kQuantityCount, r);
    Eigen::VectorXd lambda(r);
    for (int k = 0; k < r; ++k) {
      U.col(k) = pe.eigenvectors().col(kept[static_cast<std::size_t>(k)]);
      lambda[k] = pe.eigenvalues()[kept[static_cast<std::size_t>(k)]];
    }
    const Eigen::MatrixXd W = lambda.cwiseSqrt().cwiseInverse().asDiagonal() * U.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> re(W * Cq * W.transpose());
    const std::vector<std::string> names = quantity_names();
    const double threshold = options.unidentifiable_std_ratio * options.unidentifiable_std_ratio;
    std::vector<int> unseen;
    for (int k = r - 1; k >= 0 && re.eigenvalues()[k] >= threshold; --k) unseen.push_back(k);
    const int nu = static_cast<int>(unseen.size());
    // Each unseen combination, as a one-prior-sigma move (mm of every quantity).
    Eigen::MatrixXd D(kQuantityCount, nu);
    Eigen::VectorXd mu(nu);
    for (int c = 0; c < nu; ++c) {
      D.col(c) = U * lambda.cwiseSqrt().asDiagonal() * re.eigenvectors().col(unseen[static_cast<std::size_t>(c)]);
      mu[c] = re.eigenvalues()[unseen[static_cast<std::size_t>(c)]];
    }
    // Eigenvectors of a (nearly) degenerate unseen space are arbitrary mixtures. Name it in a
    // basis that reads: first the direction that moves the most-unseen quantity the most,
    // then the same within what is left (orthogonal in prior-whitened terms), and so on.
    Eigen::MatrixXd Gm = D;  // row i: how each unseen coefficient moves quantity i
    for (int step = 0; step < nu; ++step) {
      int pivot = 0;
      Gm.rowwise().norm().maxCoeff(&pivot);
      const double norm = Gm.row(pivot).norm();
      if (!(norm > 1e-9)) break;
      const Eigen::VectorXd c = Gm.row(pivot).transpose() / norm;
      const Eigen::VectorXd d = Gm * c;
      UnseenDirection u;
      u.std_ratio = std::sqrt(std::clamp(c.dot(mu.cwiseProduct(c)) / c.squaredNorm(), 0.0, 1.0));
      std::vector<int> order(kQuantityCount);
      for (int i = 0; i < kQuantityCount; ++i) order[static_cast<std::size_t>(i)] = i;
      std::sort(order.begin(), order.end(), [&](int x, int y) { return std::abs(d[x]) > std::abs(d[y]); });
      const double sign = d[order[0]] >= 0 ? 1.0 : -1.0;  // the largest component positive
      for (int i : order)
        if (std::abs(d[i]) >= 0.25 * std::abs(d[order[0]]) && u.components.size() < 6)
          u.components.emplace_back(names[static_cast<std::size_t>(i)], sign * d[i]);
      s.unidentifiable.push_back(std::move(u));
      Gm -= d * c.transpose();  // deflate: what is left is orthogonal to c
    }
  }

}

// Residuals before and after per observation, the whitened Jacobian's spectrum, and the
// chi-square of the fit.
void fill_residuals(const detail::ObservationContext& context, const MeasurementSet& m,
                    const CalibrationOptions& options, const Eigen::VectorXd& prior_sigma,
                    const std::vector<double>& geometry, const std::array<double, kOffsetCount>& offsets,
                    const Eigen::VectorXd& r_before, CalibrationSummary& s) {
  const int G = context.layout->geometry_count;
  const int n_offsets = options.fit_sensor_offsets ? kOffsetCount : 0;
  const int P = G + n_offsets;
  Eigen::VectorXd r_after;
  Eigen::MatrixXd J;
  if (!detail::evaluate_observations(context, m.poses, m.observations, geometry.data(), offsets.data(), r_after, &J))
    throw std::logic_error("calibration: the estimate does not assemble although the solver accepted it");
  const auto loss = make_loss(options);
  int row = 0;
  const int n_rows = static_cast<int>(r_after.size());
  Eigen::MatrixXd Jw = Eigen::MatrixXd::Zero(n_rows + G, P);
  for (std::size_t i = 0; i < m.observations.size(); ++i) {
    const Observation& o = m.observations[i];
    const int n = detail::residual_count(o);
    ObservationResidual res;
    res.observation = i;
    res.line = o.line;
    res.before = Vec2(r_before[row] * o.sigma, n == 2 ? r_before[row + 1] * o.sigma : 0.0);
    res.after = Vec2(r_after[row] * o.sigma, n == 2 ? r_after[row + 1] * o.sigma : 0.0);
    res.whitened_before = r_before.segment(row, n).norm();
    res.whitened_after = r_after.segment(row, n).norm();
    if (loss) {
      double rho[3];
      loss->Evaluate(res.whitened_after * res.whitened_after, rho);
      res.weight = rho[1];
      res.suspected_outlier = res.whitened_after > options.loss_scale;
      if (res.suspected_outlier) s.suspected_outliers.push_back(i);
    }
    // Rows carry the weight the robust loss gives them (iteratively reweighted view).
    Jw.block(row, 0, n, P) = std::sqrt(res.weight) * J.block(row, 0, n, P);
    s.residuals.push_back(res);
    row += n;
  }
  for (int i = 0; i < G; ++i) Jw(n_rows + i, i) = 1.0 / prior_sigma[i];
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Jw);
  s.singular_values = svd.singularValues();
  s.condition_number = s.singular_values[0] / s.singular_values[P - 1];
  {
    // Data-only information in prior-whitened geometry coordinates.
    const Eigen::MatrixXd Jg = Jw.topLeftCorner(n_rows, G) * prior_sigma.asDiagonal();
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> fe(Jg.transpose() * Jg);
    const double top = std::max(1e-300, fe.eigenvalues().maxCoeff());
    for (int i = 0; i < G; ++i)
      if (fe.eigenvalues()[i] < 1e-9 * top) ++s.data_null_directions;
  }

  const ResidualStats before = stats_of(m, r_before), after = stats_of(m, r_after);
  s.rms_before = before.whitened_rms;
  s.rms_after = after.whitened_rms;
  s.point_rms_mm_before = before.point_rms_mm;
  s.point_rms_mm_after = after.point_rms_mm;
  s.angle_rms_deg_before = before.angle_rms_deg;
  s.angle_rms_deg_after = after.angle_rms_deg;
  double prior_terms = 0.0;
  for (int i = 0; i < G; ++i) prior_terms += std::pow(geometry[static_cast<std::size_t>(i)] / prior_sigma[i], 2);
  s.chi_square = r_after.squaredNorm() + prior_terms;
  s.degrees_of_freedom = s.value_count - n_offsets;
  s.chi_square_per_dof = s.chi_square / s.degrees_of_freedom;
}

}  // namespace

CalibrationSummary calibrate(const Model& prior, const MeasurementSet& m, const CalibrationOptions& options) {
  options.validate();
  const Machine& machine = prior.machine();
  const detail::ParameterLayout layout(machine);
  const detail::ObservationContext context = detail::ObservationContext::around(prior, layout);
  const int G = layout.geometry_count;
  const int n_offsets = options.fit_sensor_offsets ? kOffsetCount : 0;
  const Eigen::VectorXd r_before = refuse_unfittable(context, m, prior, options, G, n_offsets);

  std::vector<double> geometry(static_cast<std::size_t>(G), 0.0);
  std::array<double, kOffsetCount> offsets{0.0, 0.0};
  const Eigen::VectorXd tolerance_sigma = layout.prior_sigma_mm;
  Fit f = fit(context, m, options, tolerance_sigma, geometry, offsets, G, n_offsets);
  const ceres::Solver::Summary& cs = f.solver;
  const Eigen::VectorXd prior_sigma = tolerance_sigma * f.prior_scale;

  CalibrationSummary s;
  s.ceres_brief_report = cs.BriefReport();
  s.ceres_full_report = cs.FullReport();
  // Counted as Ceres's own report counts them, so the two never disagree.
  s.iterations = cs.num_successful_steps + cs.num_unsuccessful_steps;
  s.total_iterations = f.total_iterations;
  s.solves = f.solves;
  s.loss = name(options.loss);
  s.prior_scale = f.prior_scale;
  s.prior_scale_estimated = options.prior_scale == 0.0;
  s.observation_count = static_cast<int>(m.observations.size());
  s.value_count = m.value_count();
  if (cs.termination_type == ceres::CONVERGENCE) {
    s.status = CalibrationStatus::Converged;
  } else if (cs.termination_type == ceres::NO_CONVERGENCE) {
    s.status = CalibrationStatus::NoConvergence;
    s.message = "the iteration limit (" + std::to_string(options.max_iterations) + ") was reached: " + cs.message;
  } else {
    s.status = CalibrationStatus::Failed;
    s.message = "the solver failed: " + cs.message;
    return s;
  }
  if (!fill_posterior(*f.problem, machine, layout, options, geometry, offsets, s)) {
    s.status = CalibrationStatus::Failed;
    s.message = "ceres::Covariance could not invert the information matrix";
    return s;
  }
  fill_lengths(machine, layout, options, tolerance_sigma, prior_sigma, s);
  fill_residuals(context, m, options, prior_sigma, geometry, offsets, r_before, s);

  // The misfit test, on the rows the fit keeps: with a robust loss the rows it down-weights
  // are reported, and must not make a good fit of the others a misfit.
  s.kept_chi_square = 0.0;  // the prior's terms, as in chi_square
  for (int i = 0; i < G; ++i) s.kept_chi_square += std::pow(geometry[static_cast<std::size_t>(i)] / prior_sigma[i], 2);
  int kept_values = 0;
  for (const ObservationResidual& res : s.residuals) {
    if (res.suspected_outlier) continue;
    s.kept_chi_square += res.whitened_after * res.whitened_after;
    kept_values += detail::residual_count(m.observations[res.observation]);
  }
  s.kept_degrees_of_freedom = kept_values - n_offsets;
  if (options.misfit_probability > 0.0 && s.kept_degrees_of_freedom > 0 && s.status == CalibrationStatus::Converged) {
    const boost::math::chi_squared_distribution<double> chi2(s.kept_degrees_of_freedom);
    s.misfit_chi_square_limit = boost::math::quantile(boost::math::complement(chi2, options.misfit_probability));
    if (s.kept_chi_square > s.misfit_chi_square_limit) {
      s.status = CalibrationStatus::Misfit;
      std::ostringstream why;
      why << "the residuals are far beyond their sigmas: chi-square " << fixed(s.kept_chi_square, 1) << " on "
          << s.kept_degrees_of_freedom << " degrees of freedom (" << fixed(s.kept_chi_square / s.kept_degrees_of_freedom, 2)
          << " per dof), where correct data would exceed " << fixed(s.misfit_chi_square_limit, 1)
          << " with probability " << num(options.misfit_probability) << "; ";
      if (options.loss == RobustLoss::None) {
        // Name the rows that carry the misfit: a least-squares fit spreads one wrong row over
        // all the others, a robust refit from the prior leaves it standing out.
        CalibrationOptions diagnostic = options;
        diagnostic.loss = RobustLoss::Huber;
        diagnostic.misfit_probability = 0.0;
        const CalibrationSummary d = calibrate(prior, m, diagnostic);
        for (std::size_t i : d.suspected_outliers) {
          s.residuals[i].suspected_outlier = true;
          s.suspected_outliers.push_back(i);
        }
        if (!s.suspected_outliers.empty()) {
          why << "a robust (huber) refit puts " << s.suspected_outliers.size() << " row(s) beyond "
              << num(options.loss_scale) << " sigma, which carry the misfit: line";
          for (std::size_t k = 0; k < s.suspected_outliers.size() && k < 10; ++k)
            why << (k ? ", " : " ") << d.residuals[s.suspected_outliers[k]].line;
          if (s.suspected_outliers.size() > 10) why << ", ...";
          why << "; correct or remove them, or fit with a robust loss (huber or cauchy) to down-weight them";
          if (d.kept_degrees_of_freedom > 0 && d.misfit_chi_square_limit > 0.0 &&
              d.kept_chi_square > d.misfit_chi_square_limit)
            why << "; even without them the rest does not fit (chi-square " << fixed(d.kept_chi_square, 1) << " on "
                << d.kept_degrees_of_freedom << "): the sigmas may be too small or the machine file not this machine's";
        } else {
          why << "no few rows carry it (a robust refit down-weights none): the sigmas may be too small, or the "
                 "machine file not this machine's";
        }
      } else {
        why << "besides the " << s.suspected_outliers.size() << " row(s) the " << s.loss
            << " loss down-weights, the rest does not fit: the sigmas may be too small, or the machine file not "
               "this machine's";
      }
      s.message = why.str();
    }
  }
  return s;
}

std::string CalibrationSummary::BriefReport() const {
  std::ostringstream os;
  os << "Calibration: " << name(status) << " after " << iterations << " iterations";
  if (solves > 1) os << " (" << total_iterations << " over " << solves << " solves as the prior scale settled)";
  os << "; " << observation_count << " observations (" << value_count << " values), residual RMS "
     << fixed(rms_before, 3) << " -> " << fixed(rms_after, 3) << " sigma, chi2/dof " << fixed(chi_square_per_dof, 3);
  if (!suspected_outliers.empty() && loss != "none" && kept_degrees_of_freedom > 0)
    os << " (" << fixed(kept_chi_square / kept_degrees_of_freedom, 3) << " without the suspected outliers)";
  os << ", " << unidentifiable_lengths.size() << " of " << kBorePairCount << " lengths unidentifiable";
  if (!suspected_outliers.empty()) os << ", " << suspected_outliers.size() << " suspected outlier(s)";
  if (status == CalibrationStatus::Misfit)
    os << " (chi-square " << fixed(kept_chi_square, 1) << " beyond " << fixed(misfit_chi_square_limit, 1)
       << ": not a result)";
  else if (!message.empty())
    os << " (" << message << ")";
  return os.str();
}

std::string CalibrationSummary::OutlierReport() const {
  std::ostringstream os;
  if (suspected_outliers.empty()) return std::string();
  os << (loss == "none" ? "rows a robust refit puts far beyond their sigmas (the fit kept them)"
                        : "suspected outliers (robust loss " + loss + ")");
  for (std::size_t i : suspected_outliers) {
    os << "\n  line " << residuals[i].line << ": " << fixed(residuals[i].whitened_after, 2) << " sigma";
    os << (loss != "none" ? ", weight " + fixed(residuals[i].weight, 3) : std::string(" in this fit"));
  }
  return os.str() + "\n";
}

std::string CalibrationSummary::FullReport() const {
  std::ostringstream os;
  os << BriefReport() << "\n\n";
  if (status == CalibrationStatus::Failed) return os.str() + ceres_full_report;
  char line[256];
  os << "link length            nominal mm   estimate mm    shift mm     std mm   prior std   identified\n";
  for (const LengthEstimate& L : lengths) {
    std::snprintf(line, sizeof line, "  %-18s %12.4f %13.4f %11.4f %10.4f %11.4f   %s\n", L.key.c_str(), L.nominal_mm,
                  L.estimate_mm, L.estimate_mm - L.prior_mm, L.std_mm, L.prior_std_mm, L.identified ? "yes" : "no");
    os << line;
  }
  os << "\nprior: tolerance zones x " << fixed(prior_scale, 3)
     << (prior_scale_estimated ? (prior_scale > 1.0 ? " (estimated: the data show the machine outside its tolerance)"
                                                    : " (estimated: the data agree with the tolerance)")
                               : " (given)")
     << "\n";
  os << "\nstroke-sensor offsets (true length = reading + offset)\n";
  for (auto [label, o] : {std::pair{"boom", &boom_offset}, std::pair{"bucket", &bucket_offset}}) {
    if (o->fitted)
      std::snprintf(line, sizeof line, "  %-7s %10.4f mm  std %.4f mm\n", label, o->estimate_mm, o->std_mm);
    else
      std::snprintf(line, sizeof line, "  %-7s fixed at 0 mm\n", label);
    os << line;
  }
  os << "\nresidual RMS (whitened) " << fixed(rms_before, 4) << " -> " << fixed(rms_after, 4) << " sigma";
  if (point_rms_mm_before)
    os << "; points " << fixed(*point_rms_mm_before, 4) << " -> " << fixed(*point_rms_mm_after, 4) << " mm";
  if (angle_rms_deg_before)
    os << "; angles " << fixed(*angle_rms_deg_before, 4) << " -> " << fixed(*angle_rms_deg_after, 4) << " deg";
  os << "\nchi-square " << fixed(chi_square, 3) << " on " << degrees_of_freedom << " degrees of freedom ("
     << fixed(chi_square_per_dof, 4) << " per dof)\n";
  os << "\nwhitened Jacobian: condition number " << fixed(condition_number, 2) << "; singular values";
  for (int i = 0; i < singular_values.size(); ++i) os << (i % 10 == 0 ? "\n  " : " ") << fixed(singular_values[i], 4);
  os << "\ndata-only null directions (rigid motions of a body's bores in its own frame and the like): "
     << data_null_directions << "\n";
  os << "\nunidentifiable directions (posterior std >= prior std x ratio):";
  if (unidentifiable.empty()) os << " none";
  for (const UnseenDirection& u : unidentifiable) os << "\n  " << u.description();
  if (!suspected_outliers.empty()) os << "\n\n" << OutlierReport();
  os << "\n\n" << ceres_full_report;
  return os.str();
}

}  // namespace zbar::calibration
