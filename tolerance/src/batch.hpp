#pragma once
// One batch of perturbed machines posed at one pose (internal to the study engine).
//
// The engine draws kBatchLanes samples, prepares their geometries, then poses the whole
// batch at each pose and accumulates the lanes in sample order. Posing a batch has two
// implementations that give the same bits:
//   - evaluate_batch_scalar: the reference, lane by lane through the kinematics library's
//     own solve_pose / solve_load_rates / cylinder_forces / lift_capacity_kg;
//   - evaluate_batch_simd (batch_simd.cpp): Google Highway over structure-of-arrays lanes,
//     the same expressions in the same order, each operation IEEE-rounded (add, sub, mul,
//     div, sqrt; no fused multiply-add: the file is built with -ffp-contract=off), chosen at
//     run time among the targets the processor has (SSE4, AVX2, AVX-512, ...).
// Statistics never see which one ran: the lanes come out identical and are accumulated in
// sample order by the same scalar code.

#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "accumulators.hpp"
#include "zbar/kinematics/model.hpp"
#include "zbar/kinematics/pose.hpp"
#include "zbar/tolerance/study.hpp"

namespace zbar::tolerance::detail {

// A multiple of every target's double lane count (AVX-512: 8).
inline constexpr int kBatchLanes = 16;

// The geometry of each lane, field by field (structure of arrays).
enum GeometryField : int {
  kAx, kAy, kBx, kBy, kCx, kCy,
  kBoomLength, kBoomInverseLength, kBoomCgX, kBoomCgY, kBoomEX, kBoomEY, kBoomFX, kBoomFY,
  kBellCrankLength, kBellCrankInverseLength, kBellCrankCgX, kBellCrankCgY, kBellCrankGX, kBellCrankGY,
  kBucketLength, kBucketInverseLength, kBucketCgX, kBucketCgY, kPayloadCgX, kPayloadCgY,
  kLinkLength, kLinkInverseLength, kLinkCgX, kLinkCgY,
  // Reference axes of the moving bodies, in kMovingBodies order (boom, bell crank, bucket link, bucket).
  kReferenceAxisX0, kReferenceAxisY0 = kReferenceAxisX0 + kMovingBodyCount,
  kGeometryFieldCount = kReferenceAxisY0 + kMovingBodyCount
};

struct GeometryBatch {
  std::array<PreparedGeometry<double>, kBatchLanes> lane;  // what the scalar reference poses
  alignas(64) double field[kGeometryFieldCount][kBatchLanes];

  // Copies lane l's geometry into the arrays.
  void store(int l);
};

// What one pose shares between all samples.
struct PoseConstants {
  double boom_cyl_mm = 0.0, bucket_cyl_mm = 0.0;
  Branches branches;
  std::array<Vec2, kJointCount> nominal_joints{};
  std::array<Vec2, kMovingBodyCount> nominal_cos_sin{};
  std::array<double, kMovingBodyCount> mass_kg{};  // boom, bell crank, bucket link, bucket
  double payload_kg = 0.0;
  double boom_max_force_N = 0.0;
  bool lift_defined = false;
};

// Outputs of every lane at one pose. Lanes that did not assemble hold garbage (never NaN
// checked, never read).
struct BatchOutputs {
  alignas(64) double dev[2 * kJointCount][kBatchLanes];  // joint j's x at 2j, y at 2j+1; D..I only
  alignas(64) double rotation_deg[kMovingBodyCount][kBatchLanes];
  // The complex product's parts, kept for the lanes the series does not cover.
  alignas(64) double rotation_dc[kMovingBodyCount][kBatchLanes];
  alignas(64) double rotation_ds[kMovingBodyCount][kBatchLanes];
  alignas(64) double boom_force_N[kBatchLanes];
  alignas(64) double bucket_force_N[kBatchLanes];
  alignas(64) double lift_kg[kBatchLanes];
  alignas(64) std::uint8_t assembled[kBatchLanes];
  alignas(64) std::uint8_t lift_ok[kBatchLanes];
};

// The first `lanes` lanes (the rest may be left untouched).
void evaluate_batch_scalar(const GeometryBatch& g, const PoseConstants& pc, int lanes, BatchOutputs& out);
// All kBatchLanes lanes (unused ones must hold a valid geometry, e.g. a copy of lane 0).
void evaluate_batch_simd(const GeometryBatch& g, const PoseConstants& pc, BatchOutputs& out);

// What one batch adds to one pose's accumulator beyond the scalar bookkeeping: the
// pose-dependent power sums of some lanes and the regression cross moments of others.
struct BatchAccumulation {
  const std::array<std::array<double, kScalarCount>, kBatchLanes>* v = nullptr;       // scalar rows
  const std::array<std::array<double, kRegressionStride>, kBatchLanes>* x = nullptr;  // input rows
  std::array<std::array<double, kRegressionOutputCount>, kBatchLanes> y{};           // output rows
  std::array<std::uint8_t, kBatchLanes> scalar_lane{}, regression_lane{};  // lane indices, ascending
  int scalar_lanes = 0, regression_lanes = 0;
};
// Adds them in lane order, each element exactly as ScalarBank::add_range<kPoseInvariantScalarCount,
// kScalarCount> and the cross-moment loops do (dims input coordinates).
void accumulate_batch_simd(const BatchAccumulation& in, int dims, PoseAccumulator& a);

// Rotation of each moving body minus its nominal rotation, deg, from the complex product of
// the two rotations: the tangent half-angle series when small, atan2 otherwise.
inline constexpr double kToDeg = 180.0 / std::numbers::pi;
inline bool rotation_series_applies(double dc, double ds) { return dc > 0.0 && std::abs(ds) < 0.01; }
inline double rotation_series_deg(double dc, double ds) {
  const double t = ds / (1.0 + dc);
  const double t2 = t * t;
  return 2.0 * t * (1.0 - t2 * (1.0 / 3.0 - t2 * (1.0 / 5.0 - t2 / 7.0))) * kToDeg;
}

}  // namespace zbar::tolerance::detail
