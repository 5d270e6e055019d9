#pragma once
// The documents calibration writes, in the one place that defines them: `zbar calibrate
// --json` (and the page of `zbar calibrate --report`) is to_json(summary, ...); `zbar calibrate
// --plan --json` is to_json(plan, ...). zbar::reports reads the first back to re-plot it.
// Keys are written in the order below (nlohmann::ordered_json); numbers are finite.
//
// "zbar.calibration/1" (units: mm, deg; residuals in sigmas unless the key says mm or deg):
//   format                "zbar.calibration/1"
//   machine               the prior machine's name
//   measurements          the measurement file as given
//   status                "converged" | "no convergence" | "failed" | "misfit" (ToString(CalibrationStatus))
//   message               why, when the status is not "converged" (empty otherwise)
//   iterations            the last solve's iterations, as Ceres counts them
//   total_iterations      over every solve of the prior-scale estimate
//   misfit_test           {chi_square, degrees_of_freedom, limit, rows}: the chi-square test of the fit
//   loss                  "none" | "huber" | "cauchy"
//   prior_scale           {value, estimated}: the scale the posterior covariance was computed with
//   link_lengths_mm       {"<body>:<J1>-<J2>": {nominal, prior, estimate, shift, std, prior_std,
//                          tolerance_std, identified}} in bore_pairs() order
//   sensor_offsets_mm     {boom, bucket}: {estimate, std, fitted} (true length = reading + offset)
//   residual_rms          {before, after, unit: "sigma"}
//   residual_rms_mm       {before, after} of the point rows, or null without points
//   residual_rms_deg      {before, after} of the angle rows, or null without angles
//   chi_square, degrees_of_freedom, chi_square_per_dof, condition_number, singular_values
//   unidentifiable        [{std_ratio, components_mm: {quantity: mm}, description}]
//   unidentifiable_lengths, data_null_directions
//   bores_mm              {"<body>:<J>": {prior: [x, y], estimate: [x, y], std: [x, y]}}
//   parameters            {names, estimate, std, correlation (rows)}
//   poses                 [{pose, line, boom_cyl_mm, bucket_cyl_mm, rms_before, rms_after,
//                          observations: [{line, kind, target, sigma, residual_before,
//                          residual_after, whitened_before, whitened_after, weight,
//                          suspected_outlier}]}]; a point's residuals are [x, y] mm, an
//                          angle's a number in deg
//   suspected_outliers    [{line, pose, kind, target, whitened_after, weight}]
//   ceres                 {brief_report}
//
// "zbar.calibration-plan/1":
//   format, machine, kind ("point" | "angle"), candidates, log_det_gain,
//   poses [{boom_cyl_mm, bucket_cyl_mm, boom_angle_deg, bucket_angle_deg}],
//   link_lengths_mm {"<body>:<J1>-<J2>": {prior_std, planned_std}}


#include <nlohmann/json.hpp>

#include "zbar/calibration/calibrate.hpp"
#include "zbar/calibration/measurements.hpp"
#include "zbar/calibration/plan.hpp"
#include "zbar/kinematics/model.hpp"

namespace zbar::calibration {

inline constexpr char kCalibrationFormat[] = "zbar.calibration/1";
inline constexpr char kPlanFormat[] = "zbar.calibration-plan/1";

// The calibration of `measurements` against `prior` as a "zbar.calibration/1" document.
nlohmann::ordered_json to_json(const CalibrationSummary& summary, const MeasurementSet& measurements,
                               const Model& prior);

// A pose plan for `prior` as a "zbar.calibration-plan/1" document.
nlohmann::ordered_json to_json(const PlanSummary& plan, const Model& prior, ObservationKind kind);

}  // namespace zbar::calibration
