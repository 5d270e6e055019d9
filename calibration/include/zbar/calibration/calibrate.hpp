#pragma once
// Calibration of one machine's as-built geometry: a maximum-a-posteriori fit of its bore
// positions and stroke-sensor offsets to measurements, the machine file's tolerance being
// the prior, solved by Ceres with automatic differentiation through the closed-form pose.
//
// Units: mm, deg. Frames: bores in their body's reference-pose frame, measurements in the
// front-frame system (machine.hpp, measurements.hpp).
//
// What the data can see: the pose depends on the frame bores (absolutely) and on the shape
// of each moving body, not on where a moving body's bores sit as a whole in its own frame;
// those rigid motions (three per moving body) are left to the prior. Inclinometers see the
// body frames' orientation but no absolute position, and hardly any scale.

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "zbar/calibration/measurements.hpp"
#include "zbar/kinematics/model.hpp"

namespace zbar::calibration {

enum class RobustLoss { None, Huber, Cauchy };
inline constexpr std::array kRobustLosses{RobustLoss::None, RobustLoss::Huber, RobustLoss::Cauchy};
const char* ToString(RobustLoss l);  // "none", "huber", "cauchy"
bool FromString(std::string_view name, RobustLoss* l);  // false (and *l unchanged) for an unknown name
inline const char* name(RobustLoss l) { return ToString(l); }

struct CalibrationOptions {
  RobustLoss loss = RobustLoss::None;
  // Whitened residual norm (in sigmas) beyond which the robust loss down-weights a row;
  // rows beyond it after the fit are listed as suspected outliers.
  double loss_scale = 3.0;
  // Every bore's prior sigma is the tolerance zone's times this scale. 0 (the default):
  // estimated from the data by maximising the evidence (marginal likelihood) of the
  // linearised model, and never below 1, so the drawing is trusted unless the measurements
  // show the machine outside its tolerance; then the prior widens instead of biasing the
  // fit. It stays 1 when the data determine fewer than 5 combinations of the geometry
  // (inclinometers alone): the evidence is then too flat to tell. A positive value fixes it
  // (1: exactly the drawing).
  double prior_scale = 0.0;
  // With an estimated prior scale: at most this many solves, each followed by a re-estimate of
  // the scale; the summary reports the scale of the last solve (the covariance's).
  int prior_scale_rounds = 6;
  // false: the stroke sensors are taken as exact (offsets fixed at zero).
  bool fit_sensor_offsets = true;
  int max_iterations = 100;
  double function_tolerance = 1e-12;
  double gradient_tolerance = 1e-12;
  double parameter_tolerance = 1e-12;
  // A length (or combination) whose posterior std is at least this fraction of its prior std
  // is reported as unidentifiable: the data barely improve on the tolerance drawing.
  double unidentifiable_std_ratio = 0.9;
  // A converged fit is a misfit (CalibrationStatus::Misfit) when the chi-square of the rows
  // it keeps (all rows without a robust loss; the suspected outliers left out with one) is
  // one that correct data with correct sigmas would exceed with less than this probability.
  // One wrong row (a target mistyped) or sigmas far too small then cannot pass as a result.
  // 0: never a misfit.
  double misfit_probability = 1e-6;

  // Ceres-style: true, or false with the reason (naming the field and its value) in *error.
  bool IsValid(std::string* error) const;
  // Throws std::invalid_argument with IsValid's reason.
  void validate() const;
};

// The data cannot fit what was asked (no observations, fewer values than offsets to fit, an
// offset that no observation depends on). The message explains what is missing.
class CalibrationRefused : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

enum class CalibrationStatus {
  Converged,
  NoConvergence,  // iteration limit reached; the estimate is the last iterate
  Misfit,         // converged, but the residuals are far beyond their sigmas: not a result
  Failed,         // the solver or the covariance failed; nothing is usable
};
inline constexpr std::array kCalibrationStatuses{CalibrationStatus::Converged, CalibrationStatus::NoConvergence,
                                                 CalibrationStatus::Misfit, CalibrationStatus::Failed};
const char* ToString(CalibrationStatus s);  // "converged", "no convergence", "misfit", "failed"
bool FromString(std::string_view name, CalibrationStatus* s);
inline const char* name(CalibrationStatus s) { return ToString(s); }

struct LengthEstimate {
  std::string key;  // "boom:A-F"
  double nominal_mm = 0.0;  // between the joints' nominal centres
  double prior_mm = 0.0;    // between the prior (nominal or earlier as-built) bores
  double estimate_mm = 0.0;
  double std_mm = 0.0;        // posterior, ceres::Covariance, linearised
  double prior_std_mm = 0.0;  // of the prior used (tolerance x prior_scale), linearised
  double tolerance_std_mm = 0.0;  // from the tolerance drawing alone: the tolerance study's spread
  bool identified = true;     // std_mm < unidentifiable_std_ratio * prior_std_mm
};

struct OffsetEstimate {
  bool fitted = false;
  double estimate_mm = 0.0;
  double std_mm = 0.0;
};

// One observation's residual (predicted - measured) before and after the fit: x, y in mm for
// a point, the angle in deg in x (y zero). whitened_*: the norm in sigmas.
struct ObservationResidual {
  std::size_t observation = 0;  // index into MeasurementSet::observations
  int line = 0;                 // its line in the measurement file
  Vec2 before = Vec2::Zero();
  Vec2 after = Vec2::Zero();
  double whitened_before = 0.0;
  double whitened_after = 0.0;
  double weight = 1.0;  // robust loss weight rho'(s) after the fit; 1 without a loss
  bool suspected_outlier = false;
};

// A combination of link lengths and frame-bore coordinates the data barely see: moving the
// geometry one prior standard deviation along it changes each named quantity by the amount
// given (mm), and its posterior std is std_ratio times its prior std.
struct UnseenDirection {
  double std_ratio = 1.0;
  std::vector<std::pair<std::string, double>> components;  // largest first; small ones left out
  std::string description() const;
};

struct CalibrationSummary {
  CalibrationStatus status = CalibrationStatus::Failed;
  std::string message;  // why, when not Converged
  std::string ceres_brief_report, ceres_full_report;  // of the last solve
  int iterations = 0;        // of the last solve, as Ceres counts them ("Minimizer iterations")
  int total_iterations = 0;  // over every solve (the prior-scale rounds)
  int solves = 0;
  std::string loss;
  double prior_scale = 1.0;         // used: given, or estimated
  bool prior_scale_estimated = false;

  Machine as_built;  // the prior machine with the fitted bores, all marked as-built
  std::array<Vec2, kBoreCount> bore_std_mm{};  // posterior std of each bore's x and y
  std::array<LengthEstimate, kBorePairCount> lengths;
  OffsetEstimate boom_offset, bucket_offset;

  // Fitted parameters in order (geometry deviations, then fitted offsets), with the
  // posterior covariance and correlation from ceres::Covariance.
  std::vector<std::string> parameter_names;
  Eigen::VectorXd parameters;
  Eigen::MatrixXd covariance, correlation;

  // Of the whitened Jacobian at the estimate: data rows (robust weights applied) and the
  // prior rows, over the fitted parameters; descending.
  Eigen::VectorXd singular_values;
  double condition_number = 0.0;
  // Directions of the geometry the prior would have to be trusted for; empty when the data
  // see every length and frame-bore coordinate.
  std::vector<UnseenDirection> unidentifiable;
  std::vector<std::string> unidentifiable_lengths;  // keys of lengths with identified == false
  // Gauge: rigid motions of a moving body's bores in its own frame change no prediction of
  // point data; they are counted here (null directions of the data-only information).
  int data_null_directions = 0;

  int observation_count = 0, value_count = 0;
  double rms_before = 0.0, rms_after = 0.0;  // whitened data residuals, sigmas
  std::optional<double> point_rms_mm_before, point_rms_mm_after;
  std::optional<double> angle_rms_deg_before, angle_rms_deg_after;
  double chi_square = 0.0;  // data and prior terms at the estimate, no robust loss
  int degrees_of_freedom = 0;
  double chi_square_per_dof = 0.0;
  std::vector<ObservationResidual> residuals;  // one per observation
  // Indices into residuals. With a robust loss: the rows it down-weights (beyond loss_scale
  // after the fit). Without one, after a misfit: the rows a diagnostic robust (Huber) refit
  // puts beyond loss_scale, i.e. the rows that carry the misfit; the fit itself kept them.
  std::vector<std::size_t> suspected_outliers;
  // The misfit test: chi-square of the rows kept (data and prior terms) on its degrees of
  // freedom, and the value beyond which it is a misfit (0 when misfit_probability is 0).
  double kept_chi_square = 0.0;
  int kept_degrees_of_freedom = 0;
  double misfit_chi_square_limit = 0.0;

  // One line: status, iterations, residual RMS, chi2/dof, suspected outliers; why, when not
  // converged (a misfit: only the test; its message says which rows and what to do).
  std::string BriefReport() const;
  // Each suspected outlier's line and residual, one a line (empty without any).
  std::string OutlierReport() const;
  // Every table, then Ceres's full report of the last solve.
  std::string FullReport() const;
};

// Fits `prior`'s machine to the measurements. The prior of every bore is centred on the
// machine's current bores (nominal or as-built) with the zone's sigma (zone_sigma_mm).
// Throws std::invalid_argument for bad options, MeasurementFileError when a pose does not
// assemble for the prior machine, and CalibrationRefused when the data cannot fit the offsets.
CalibrationSummary calibrate(const Model& prior, const MeasurementSet& measurements, const CalibrationOptions& options);

}  // namespace zbar::calibration
