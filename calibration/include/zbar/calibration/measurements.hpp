#pragma once
// Measurements of one machine for calibration, as the CSV file holds them:
//   pose,boom_cyl_mm,bucket_cyl_mm,kind,target,x_mm,y_mm,angle_deg,sigma
// one observation a row. kind "point": the pin centre of joint `target` (A..I) in frame
// coordinates, x_mm and y_mm set, sigma in mm. kind "angle": the rotation of body `target`
// (boom, bell_crank, bucket_link, bucket) from its reference orientation, counter-clockwise,
// angle_deg set, sigma in degrees. The fields a kind does not use stay empty.
// Cylinder readings are the stroke sensors' pin-to-pin lengths (mm): true = reading + offset.

#include <array>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "zbar/kinematics/model.hpp"

namespace zbar::calibration {

// A measurement file that cannot be used. what() reads "FILE:LINE: message".
class MeasurementFileError : public std::runtime_error {
 public:
  MeasurementFileError(std::string source, int line, const std::string& message);
  const std::string& source() const { return source_; }
  int line() const { return line_; }  // 0 when the problem has no line

 private:
  std::string source_;
  int line_;
};

enum class ObservationKind { Point, Angle };
inline constexpr std::array kObservationKinds{ObservationKind::Point, ObservationKind::Angle};
const char* ToString(ObservationKind k);  // "point", "angle": the CSV's kind column, options, documents
bool FromString(std::string_view name, ObservationKind* k);  // false (and *k unchanged) when unknown
inline const char* name(ObservationKind k) { return ToString(k); }

struct MeasuredPose {
  std::string id;
  double boom_cyl_mm = 0.0;    // sensor readings
  double bucket_cyl_mm = 0.0;
  int line = 0;  // first row of the pose
};

struct Observation {
  std::size_t pose = 0;  // index into MeasurementSet::poses
  ObservationKind kind = ObservationKind::Point;
  Joint joint = Joint::A;  // kind Point
  Body body = Body::Boom;  // kind Angle
  Vec2 point_mm = Vec2::Zero();
  double angle_deg = 0.0;
  double sigma = 0.0;  // mm (point, per axis) or deg (angle)
  int line = 0;

  std::string target() const;  // "F" or "bucket"
};

struct MeasurementSet {
  std::string source;  // names the file in messages
  std::vector<MeasuredPose> poses;
  std::vector<Observation> observations;

  // Scalar values measured: 2 per point, 1 per angle.
  int value_count() const;
};

// Strict reading: every column present once and no other, fields of the right kind set and
// the others empty, finite numbers, positive sigmas, one pair of readings per pose.
// Throws MeasurementFileError naming the file and line.
MeasurementSet parse_measurements(std::string_view csv_text, const std::string& source);
MeasurementSet read_measurements(const std::filesystem::path& path);

// Throws MeasurementFileError naming the pose's first line when a pose does not assemble for
// `model` (the prior machine, sensor offsets taken as zero).
void require_poses_assemble(const MeasurementSet& m, const Model& model);

// The file text, in the column order above, with a header; numbers round-trip exactly.
std::string to_csv(const MeasurementSet& m);

}  // namespace zbar::calibration
