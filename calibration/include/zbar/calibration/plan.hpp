#pragma once
// Pose planning: which poses of the stroke grid a technician should measure so that the
// calibration identifies the most. Bayesian D-optimal design on the whitened Jacobian at the
// prior machine: maximise log det(prior information + data information), greedily, then
// improved by exchanges until no swap of a chosen pose for another candidate helps.
//
// Units: mm, deg.

#include <array>
#include <string>
#include <vector>

#include "zbar/calibration/measurements.hpp"
#include "zbar/kinematics/model.hpp"

namespace zbar::calibration {

struct PlanOptions {
  int poses = 12;
  ObservationKind kind = ObservationKind::Point;
  std::vector<Joint> point_targets{Joint::D, Joint::E, Joint::F, Joint::G, Joint::H, Joint::I};
  std::vector<Body> angle_targets{Body::Boom, Body::BellCrank, Body::Bucket};
  double sigma_mm = 0.02;   // of each planned point measurement, per axis
  double sigma_deg = 0.05;  // of each planned angle
  int grid = 9;             // candidate cylinder lengths per stroke, ends included
  // Candidates where a dyad transmits worse than this are left out (near-singular poses
  // would be measured at a point where small errors swing the linkage).
  double min_transmission_deg = 15.0;
  bool fit_sensor_offsets = true;
  // The offsets have no prior in the fit; for the determinant they get this wide one, mm.
  double offset_prior_mm = 10.0;

  // Ceres-style: true, or false with the reason (naming the field and its value) in *error.
  bool IsValid(std::string* error) const;
  // Throws std::invalid_argument with IsValid's reason.
  void validate() const;
};

struct PlannedPose {
  double boom_cyl_mm = 0.0;
  double bucket_cyl_mm = 0.0;
  double boom_angle_deg = 0.0;    // rotation from the reference pose, for the technician
  double bucket_angle_deg = 0.0;
};

struct PlanSummary {
  std::vector<PlannedPose> poses;
  int candidates = 0;     // grid poses that assemble and transmit well enough
  double log_det_gain = 0.0;  // log det(posterior information / prior information)
  // Linearised link-length std with and without the planned measurements, bore_pairs() order.
  std::array<std::string, kBorePairCount> length_keys;
  std::array<double, kBorePairCount> prior_std_mm{}, planned_std_mm{};
  std::string BriefReport() const;
  std::string FullReport() const;
};

// Throws std::invalid_argument for bad options, or when fewer candidates than poses remain.
PlanSummary plan_poses(const Model& prior, const PlanOptions& options);

}  // namespace zbar::calibration
