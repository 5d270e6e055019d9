#pragma once
// A machine as its file describes it (Machine), and the immutable, validated model that
// every evaluation shares (Model).
//
// Units: lengths mm, masses kg, pressures MPa, forces N, areas mm^2 (MPa * mm^2 = N).
// Frame: front-frame system at the reference pose, x forward, y up. Body-fixed points
// (bores, centres of gravity) are given in the body's reference-pose frame, i.e. where
// they sit when the machine is at its reference pose.

#include <array>
#include <optional>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "zbar/kinematics/topology.hpp"

namespace zbar {

using Vec2 = Eigen::Matrix<double, 2, 1>;

// How bores deviate: each on its own (bore), or both bores of a joint together (joint).
enum class ToleranceModel { Bore, Joint };
inline constexpr std::array kToleranceModels{ToleranceModel::Bore, ToleranceModel::Joint};
const char* ToString(ToleranceModel model);  // "bore", "joint": machine files, options, documents
// false (and *model unchanged) for an unknown name.
bool FromString(std::string_view name, ToleranceModel* model);

enum class ToleranceDistribution { Normal, UniformDisk, UniformSquare };
inline constexpr std::array kToleranceDistributions{ToleranceDistribution::Normal, ToleranceDistribution::UniformDisk,
                                                    ToleranceDistribution::UniformSquare};
const char* ToString(ToleranceDistribution distribution);  // "normal", "uniform-disk", "uniform-square"
bool FromString(std::string_view name, ToleranceDistribution* distribution);

struct ToleranceSpec {
  ToleranceModel model = ToleranceModel::Bore;
  double radius_mm = 0.2;  // positional tolerance zone radius of every bore centre
  ToleranceDistribution distribution = ToleranceDistribution::Normal;
  double containment = 0.95;  // normal only: fraction of bore centres inside the zone
  // Per-joint zone radius; applies to every bore of that joint.
  std::array<std::optional<double>, kJointCount> joint_radius_mm{};

  double radius_of(Joint j) const { return joint_radius_mm[index(j)].value_or(radius_mm); }
};

struct MassProperties {
  double mass_kg = 0.0;
  Vec2 cg = Vec2::Zero();  // body reference-pose frame, mm
  // Rotational inertia about the CG, kg m^2. Optional in the file: only dynamics need it,
  // and each dynamic model documents the default it takes when it is absent.
  std::optional<double> inertia_kgm2;
};

// Stroke-sensor offsets of one machine, as `zbar calibrate` estimates them:
// true pin-to-pin length = retracted_mm + stroke_mm * reading_pct / 100 + offset_mm.
struct SensorOffsets {
  double boom_stroke_offset_mm = 0.0;
  double bucket_stroke_offset_mm = 0.0;
};

struct CylinderSpec {
  int count = 1;
  double bore_mm = 0.0;
  double rod_mm = 0.0;
  double retracted_mm = 0.0;  // pin-to-pin length fully retracted
  double stroke_mm = 0.0;
  double relief_MPa = 0.0;

  double extended_mm() const { return retracted_mm + stroke_mm; }
  double head_area_mm2() const;  // one cylinder
  double rod_side_area_mm2() const;  // one cylinder, annulus
};

// Everything a machine file holds. Plain data; Model::create validates it.
struct Machine {
  std::string name;
  double full_scale_payload_kg = 0.0;
  std::array<Vec2, kJointCount> joints{};  // nominal pin-bore centres at the reference pose
  // As-built bore centres; equal to the joint's nominal unless the file's [bores.<body>] says otherwise.
  std::array<Vec2, kBoreCount> bores{};
  std::array<bool, kBoreCount> bore_is_as_built{};  // written back as [bores.<body>]
  ToleranceSpec tolerance;
  // Indexed by Body; the frame's entry is unused (it does not move).
  std::array<MassProperties, kBodyCount> bodies{};
  Vec2 payload_cg = Vec2::Zero();  // carried by the bucket, bucket reference-pose frame
  CylinderSpec boom_cylinder;
  CylinderSpec bucket_cylinder;
  SensorOffsets sensors;  // [sensors]; zero when the file has none

  // The nominal bore positions: every bore at its joint's nominal centre.
  std::array<Vec2, kBoreCount> nominal_bores() const;
};

// The assembly branch of each closed-form dyad, taken from the reference pose, so that
// a pose never flips to the mirror solution across the stroke.
struct Branches {
  double boom = 1.0;        // D from triangle A-B
  double bell_crank = 1.0;  // H from triangle E-C
  double bucket = 1.0;      // I from triangle F-G
  double inverse_bell_crank = 1.0;  // G from triangle E-I (inverse kinematics only)
};

// The branch signs that the given bores take at the reference pose. Exposed because the
// tolerance engine and calibration pose perturbed bores with the nominal machine's branches.
Branches reference_branches(const std::array<Vec2, kBoreCount>& bores);

}  // namespace zbar
