#pragma once
// Synthetic measurements of a known machine, for examples and tests: what a laser tracker
// or inclinometers would read on `truth`, with noise and stroke-sensor offsets.
//
// Units: mm, deg. Frame: front-frame system (machine.hpp).

#include <cstdint>
#include <vector>

#include "zbar/calibration/measurements.hpp"

namespace zbar::calibration {

struct SimulationOptions {
  int poses = 12;
  bool points = true;   // pin centres of point_targets
  bool angles = false;  // rotations of angle_targets
  std::vector<Joint> point_targets{Joint::D, Joint::E, Joint::F, Joint::G, Joint::H, Joint::I};
  std::vector<Body> angle_targets{Body::Boom, Body::BellCrank, Body::Bucket};
  double noise_mm = 0.02;   // standard deviation per axis; also the sigma written
  double noise_deg = 0.05;
  // true pin-to-pin length = reading + offset, mm
  double boom_offset_mm = 0.0;
  double bucket_offset_mm = 0.0;
  std::uint64_t seed = 1;  // poses and noise
  // Poses are drawn uniformly over both strokes and kept only where every dyad of both the
  // truth and the prior machine transmits at least this well, so that none sits on a singularity.
  double min_transmission_deg = 15.0;
  // Sensor readings (boom, bucket; mm) to measure at instead of random ones, e.g. a pose
  // plan (plan.hpp); `poses` is then ignored.
  std::vector<std::pair<double, double>> readings;

  // Ceres-style: true, or false with the reason (naming the field and its value) in *error.
  bool IsValid(std::string* error) const;
  // Throws std::invalid_argument with IsValid's reason.
  void validate() const;
};

// Poses `truth` at random cylinder lengths within the strokes of `prior` and reports what
// the instruments read. Pose ids are "p1", "p2", ...; `source` names the set in messages.
MeasurementSet simulate_measurements(const Model& truth, const Model& prior, const SimulationOptions& options);

}  // namespace zbar::calibration
