#pragma once
// The measurement model shared by the fit and the pose planner: what each observation
// predicts from the geometry parameters and the sensor offsets, whitened by its sigma.
//
// Parameters: a geometry block of deviations from the prior bores (mm) and an offset block
// (boom, bucket; mm, true length = reading + offset). In the bore tolerance model every bore
// has its own (x, y); in the joint model the bores of a joint share one, as the model says.

#include <array>
#include <cmath>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include <ceres/ceres.h>
#include <ceres/normal_prior.h>
#include <Eigen/Core>

#include "zbar/calibration/measurements.hpp"
#include "zbar/calibration/prior.hpp"
#include "zbar/kinematics/model.hpp"
#include "zbar/kinematics/pose.hpp"
#include "zbar/kinematics/tolerance_zone.hpp"

namespace zbar::calibration::detail {

inline constexpr int kOffsetCount = 2;
inline constexpr int kMaxGeometryCount = kBoreParameterCount;

struct ParameterLayout {
  BoreParameterLayout inputs;               // which geometry input moves each bore
  int geometry_count = 0;                  // 28 (bore model) or 18 (joint model)
  std::array<int, kBoreCount> column_of{};  // first geometry column of each bore
  std::vector<std::string> geometry_names;  // "boom:F x" or "joint:F x"
  Eigen::VectorXd prior_sigma_mm;           // per geometry column
  // bore coordinates = prior bores + selection * geometry (kBoreParameterCount x geometry_count)
  Eigen::MatrixXd selection;

  explicit ParameterLayout(const Machine& m) : inputs(BoreParameterLayout::of(m.tolerance.model)) {
    const bool joint_model = m.tolerance.model == ToleranceModel::Joint;
    geometry_count = inputs.parameter_count();
    prior_sigma_mm.resize(geometry_count);
    selection = inputs.selection();
    for (int b = 0; b < kBoreCount; ++b) column_of[b] = 2 * inputs.input_of_bore[b];
    geometry_names.resize(static_cast<std::size_t>(geometry_count));
    for (int k = 0; k < inputs.input_count; ++k) {
      prior_sigma_mm[2 * k] = prior_sigma_mm[2 * k + 1] = zone_sigma_mm(m.tolerance, inputs.joint_of_input(k));
      const std::string label = (joint_model ? "joint:" : "") + inputs.input_name(k);
      geometry_names[static_cast<std::size_t>(2 * k)] = label + " x";
      geometry_names[static_cast<std::size_t>(2 * k + 1)] = label + " y";
    }
  }
};

// What every observation needs besides its own row; outlives the Ceres problem.
struct ObservationContext {
  const Machine* machine = nullptr;
  Branches branches;
  std::array<Vec2, kBoreCount> prior_bores{};
  const ParameterLayout* layout = nullptr;

  // The context of a fit or a plan around `prior`; both must outlive it.
  static ObservationContext around(const Model& prior, const ParameterLayout& layout) {
    ObservationContext c;
    c.machine = &prior.machine();
    c.branches = prior.branches();
    c.prior_bores = prior.machine().bores;
    c.layout = &layout;
    return c;
  }
};

inline double scalar_of(double x) { return x; }
template <class J>
double scalar_of(const J& j) {
  return j.a;
}

// Predicted value(s) of an observation: the pin centre (mm) or the body rotation (deg).
template <class T>
bool predict(const ObservationContext& c, const T* geometry, const T* offsets, double boom_reading_mm,
             double bucket_reading_mm, const Observation& o, T* out) {
  BoreArray<T> bores;
  for (int b = 0; b < kBoreCount; ++b) {
    const int col = c.layout->column_of[b];
    bores[b] = Vec2T<T>(T(c.prior_bores[b].x()) + geometry[col], T(c.prior_bores[b].y()) + geometry[col + 1]);
  }
  const PreparedGeometry<T> g = prepare<T>(bores, *c.machine, c.branches);
  PoseData<T> d;
  const T boom = T(boom_reading_mm) + offsets[0];
  const T bucket = T(bucket_reading_mm) + offsets[1];
  if (solve_pose(g, boom, bucket, d) != PoseStatus::Ok) return false;
  if (o.kind == ObservationKind::Point) {
    out[0] = d.joints[index(o.joint)].x();
    out[1] = d.joints[index(o.joint)].y();
  } else {
    out[0] = body_angle(g, d, o.body) * (180.0 / std::numbers::pi);
  }
  return true;
}

// Whitened residual (predicted - measured) / sigma; angles wrapped into (-180, 180] deg.
template <int kGeometry, int kResiduals>
struct ObservationResidual {
  const ObservationContext* context;
  double boom_reading_mm, bucket_reading_mm;
  Observation observation;

  template <class T>
  bool operator()(const T* geometry, const T* offsets, T* residual) const {
    T predicted[2];
    if (!predict(*context, geometry, offsets, boom_reading_mm, bucket_reading_mm, observation, predicted)) return false;
    const Observation& o = observation;
    if constexpr (kResiduals == 2) {
      residual[0] = (predicted[0] - o.point_mm.x()) / o.sigma;
      residual[1] = (predicted[1] - o.point_mm.y()) / o.sigma;
    } else {
      T diff = predicted[0] - o.angle_deg;
      diff -= 360.0 * std::round(scalar_of(diff) / 360.0);
      residual[0] = diff / o.sigma;
    }
    return true;
  }
};

template <int kGeometry>
ceres::CostFunction* make_cost(const ObservationContext& c, const MeasuredPose& p, const Observation& o) {
  if (o.kind == ObservationKind::Point)
    return new ceres::AutoDiffCostFunction<ObservationResidual<kGeometry, 2>, 2, kGeometry, kOffsetCount>(
        new ObservationResidual<kGeometry, 2>{&c, p.boom_cyl_mm, p.bucket_cyl_mm, o});
  return new ceres::AutoDiffCostFunction<ObservationResidual<kGeometry, 1>, 1, kGeometry, kOffsetCount>(
      new ObservationResidual<kGeometry, 1>{&c, p.boom_cyl_mm, p.bucket_cyl_mm, o});
}

// The observation's whitened residual as a Ceres cost (owned by the caller or a Problem).
inline ceres::CostFunction* make_observation_cost(const ObservationContext& c, const MeasuredPose& p,
                                                  const Observation& o) {
  if (c.layout->geometry_count == kBoreParameterCount) return make_cost<kBoreParameterCount>(c, p, o);
  return make_cost<2 * kJointCount>(c, p, o);
}

inline int residual_count(const Observation& o) { return o.kind == ObservationKind::Point ? 2 : 1; }

// Whitened residuals and their Jacobian [geometry | offsets] for every observation, stacked.
// Returns false when a pose does not assemble at these parameters.
inline bool evaluate_observations(const ObservationContext& c, const std::vector<MeasuredPose>& poses,
                                  const std::vector<Observation>& obs, const double* geometry, const double* offsets,
                                  Eigen::VectorXd& residuals, Eigen::MatrixXd* jacobian) {
  int rows = 0;
  for (const Observation& o : obs) rows += residual_count(o);
  const int G = c.layout->geometry_count;
  residuals.resize(rows);
  if (jacobian) jacobian->setZero(rows, G + kOffsetCount);
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  RowMajor jg(2, G), jo(2, kOffsetCount);
  int row = 0;
  for (const Observation& o : obs) {
    const std::unique_ptr<ceres::CostFunction> cost(make_observation_cost(c, poses[o.pose], o));
    const double* params[2] = {geometry, offsets};
    double* jacs[2] = {jg.data(), jo.data()};
    const int n = residual_count(o);
    if (!cost->Evaluate(params, residuals.data() + row, jacobian ? jacs : nullptr)) return false;
    if (jacobian) {
      jacobian->block(row, 0, n, G) = jg.topRows(n);
      jacobian->block(row, G, n, kOffsetCount) = jo.topRows(n);
    }
    row += n;
  }
  return true;
}

}  // namespace zbar::calibration::detail
