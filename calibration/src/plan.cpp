#include "zbar/calibration/plan.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "observation_model.hpp"
#include "zbar/kinematics/linearised.hpp"
#include "zbar/kinematics/number_text.hpp"

namespace zbar::calibration {

bool PlanOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  auto v = [](double x) { return message_text(x); };
  if (poses < 1) return fail("poses: value " + std::to_string(poses) + " must be at least 1");
  if (grid < 2) return fail("grid: value " + std::to_string(grid) + " must be at least 2");
  if (kind == ObservationKind::Point && point_targets.empty())
    return fail("point_targets: empty list for kind point");
  if (kind == ObservationKind::Angle && angle_targets.empty())
    return fail("angle_targets: empty list for kind angle");
  for (Body b : angle_targets)
    if (b == Body::Frame) return fail("angle_targets: the frame does not turn");
  if (!(sigma_mm > 0.0) || !std::isfinite(sigma_mm))
    return fail("sigma_mm: value " + v(sigma_mm) + " must be positive");
  if (!(sigma_deg > 0.0) || !std::isfinite(sigma_deg))
    return fail("sigma_deg: value " + v(sigma_deg) + " must be positive");
  if (!(min_transmission_deg >= 0.0 && min_transmission_deg < 90.0))
    return fail("min_transmission_deg: value " + v(min_transmission_deg) + " must lie in [0, 90)");
  if (!(offset_prior_mm > 0.0) || !std::isfinite(offset_prior_mm))
    return fail("offset_prior_mm: value " + v(offset_prior_mm) + " must be positive");
  return true;
}

void PlanOptions::validate() const {
  if (std::string why; !IsValid(&why)) throw std::invalid_argument(why);
}

namespace {
double log_det(const Eigen::MatrixXd& A) {
  const Eigen::LLT<Eigen::MatrixXd> llt(A);
  return 2.0 * llt.matrixLLT().diagonal().array().log().sum();
}
}  // namespace

PlanSummary plan_poses(const Model& prior, const PlanOptions& o) {
  o.validate();
  const Machine& machine = prior.machine();
  const detail::ParameterLayout layout(machine);
  const detail::ObservationContext context = detail::ObservationContext::around(prior, layout);
  const int G = layout.geometry_count;
  const int P = G + (o.fit_sensor_offsets ? detail::kOffsetCount : 0);

  // The observations one candidate pose would give.
  std::vector<Observation> template_obs;
  if (o.kind == ObservationKind::Point) {
    for (Joint j : o.point_targets) {
      Observation ob;
      ob.kind = ObservationKind::Point;
      ob.joint = j;
      ob.sigma = o.sigma_mm;
      template_obs.push_back(ob);
    }
  } else {
    for (Body b : o.angle_targets) {
      Observation ob;
      ob.kind = ObservationKind::Angle;
      ob.body = b;
      ob.sigma = o.sigma_deg;
      template_obs.push_back(ob);
    }
  }

  // Information of every candidate, in prior-whitened parameters (so the prior is I).
  Eigen::VectorXd scale(P);
  scale.head(G) = layout.prior_sigma_mm;
  if (P > G) scale.tail(P - G).setConstant(o.offset_prior_mm);
  const double min_sin = std::sin(o.min_transmission_deg * std::numbers::pi / 180.0);
  const CylinderSpec& bc = prior.boom_cylinder();
  const CylinderSpec& kc = prior.bucket_cylinder();
  std::vector<MeasuredPose> candidates;
  std::vector<Eigen::MatrixXd> rows;  // whitened, scaled Jacobian rows per candidate
  const std::vector<double> zero_geometry(static_cast<std::size_t>(G), 0.0);
  const double zero_offsets[2] = {0.0, 0.0};
  PoseData<double> d;
  for (int i = 0; i < o.grid; ++i)
    for (int k = 0; k < o.grid; ++k) {
      MeasuredPose p{"", bc.retracted_mm + bc.stroke_mm * i / (o.grid - 1),
                     kc.retracted_mm + kc.stroke_mm * k / (o.grid - 1), 0};
      if (solve_pose(prior.geometry(), p.boom_cyl_mm, p.bucket_cyl_mm, d) != PoseStatus::Ok) continue;
      bool transmits = true;
      for (double s : d.transmission_sin) transmits = transmits && s >= min_sin;
      if (!transmits) continue;
      std::vector<MeasuredPose> one{p};
      std::vector<Observation> obs = template_obs;
      Eigen::VectorXd r;
      Eigen::MatrixXd J;
      if (!detail::evaluate_observations(context, one, obs, zero_geometry.data(), zero_offsets, r, &J)) continue;
      candidates.push_back(p);
      rows.push_back(J.leftCols(P) * scale.asDiagonal());
    }
  if (static_cast<int>(candidates.size()) < o.poses)
    throw std::invalid_argument("poses: " + std::to_string(o.poses) + " requested, but only " +
                                std::to_string(candidates.size()) + " poses of the " + std::to_string(o.grid) + "x" +
                                std::to_string(o.grid) + " stroke grid assemble and transmit better than " +
                                std::to_string(o.min_transmission_deg) + " deg");

  const int n = static_cast<int>(candidates.size());
  auto information = [&](const std::vector<int>& chosen) {
    Eigen::MatrixXd F = Eigen::MatrixXd::Identity(P, P);
    for (int c : chosen) F += rows[static_cast<std::size_t>(c)].transpose() * rows[static_cast<std::size_t>(c)];
    return F;
  };
  // Greedy: each step adds the candidate with the largest log det(I + J M^-1 J^T).
  std::vector<int> chosen;
  std::vector<bool> used(static_cast<std::size_t>(n), false);
  Eigen::MatrixXd F = information(chosen);
  while (static_cast<int>(chosen.size()) < o.poses) {
    const Eigen::LLT<Eigen::MatrixXd> llt(F);
    int best = -1;
    double best_gain = -std::numeric_limits<double>::infinity();
    for (int c = 0; c < n; ++c) {
      if (used[static_cast<std::size_t>(c)]) continue;
      const Eigen::MatrixXd& Jc = rows[static_cast<std::size_t>(c)];
      const Eigen::MatrixXd S = Eigen::MatrixXd::Identity(Jc.rows(), Jc.rows()) + Jc * llt.solve(Jc.transpose());
      const double gain = log_det(S);
      if (gain > best_gain) {
        best_gain = gain;
        best = c;
      }
    }
    chosen.push_back(best);
    used[static_cast<std::size_t>(best)] = true;
    F += rows[static_cast<std::size_t>(best)].transpose() * rows[static_cast<std::size_t>(best)];
  }
  // Exchange passes (Fedorov): swap a chosen pose for an unused one while that helps.
  double current = log_det(F);
  for (int pass = 0; pass < 10; ++pass) {
    bool improved = false;
    for (std::size_t slot = 0; slot < chosen.size(); ++slot)
      for (int c = 0; c < n; ++c) {
        if (used[static_cast<std::size_t>(c)]) continue;
        std::vector<int> trial = chosen;
        trial[slot] = c;
        const double value = log_det(information(trial));
        if (value > current + 1e-9) {
          used[static_cast<std::size_t>(chosen[slot])] = false;
          used[static_cast<std::size_t>(c)] = true;
          chosen = trial;
          current = value;
          improved = true;
        }
      }
    if (!improved) break;
  }
  F = information(chosen);

  PlanSummary s;
  s.candidates = n;
  s.log_det_gain = log_det(F);
  for (int c : chosen) {
    const MeasuredPose& p = candidates[static_cast<std::size_t>(c)];
    solve_pose(prior.geometry(), p.boom_cyl_mm, p.bucket_cyl_mm, d);
    s.poses.push_back(PlannedPose{p.boom_cyl_mm, p.bucket_cyl_mm,
                                  body_angle(prior.geometry(), d, Body::Boom) * 180.0 / std::numbers::pi,
                                  body_angle(prior.geometry(), d, Body::Bucket) * 180.0 / std::numbers::pi});
  }
  // Length std: covariance in whitened coordinates is F^-1; back to mm through the scale.
  const Eigen::MatrixXd C = scale.asDiagonal() * F.inverse() * scale.asDiagonal();
  const Eigen::MatrixXd C0 = scale.head(G).array().square().matrix().asDiagonal();
  const LinkLengthJacobian length_jacobian = link_length_jacobian(machine.bores);
  for (int i = 0; i < kBorePairCount; ++i) {
    const BorePair& bp = bore_pairs()[static_cast<std::size_t>(i)];
    const Eigen::RowVectorXd gl = length_jacobian.row(i) * layout.selection;
    s.length_keys[static_cast<std::size_t>(i)] = bore_pair_name(bp);
    s.prior_std_mm[static_cast<std::size_t>(i)] = std::sqrt((gl * C0 * gl.transpose())(0, 0));
    s.planned_std_mm[static_cast<std::size_t>(i)] = std::sqrt((gl * C.topLeftCorner(G, G) * gl.transpose())(0, 0));
  }
  return s;
}

std::string PlanSummary::BriefReport() const {
  std::ostringstream os;
  os << "Pose plan: " << poses.size() << " of " << candidates << " candidate poses, log det gain " << log_det_gain;
  return os.str();
}

std::string PlanSummary::FullReport() const {
  std::ostringstream os;
  os << BriefReport() << "\n\n  #   boom_cyl_mm  bucket_cyl_mm   boom deg  bucket deg\n";
  char line[200];
  for (std::size_t i = 0; i < poses.size(); ++i) {
    std::snprintf(line, sizeof line, "%3zu %12.1f %14.1f %10.2f %11.2f\n", i + 1, poses[i].boom_cyl_mm,
                  poses[i].bucket_cyl_mm, poses[i].boom_angle_deg, poses[i].bucket_angle_deg);
    os << line;
  }
  os << "\nlink length          prior std mm   planned std mm\n";
  for (int i = 0; i < kBorePairCount; ++i) {
    std::snprintf(line, sizeof line, "  %-18s %12.4f %16.4f\n", length_keys[static_cast<std::size_t>(i)].c_str(),
                  prior_std_mm[static_cast<std::size_t>(i)], planned_std_mm[static_cast<std::size_t>(i)]);
    os << line;
  }
  return os.str();
}

}  // namespace zbar::calibration
