#pragma once
// One batch of perturbed machines posed at one pose (internal to the study engine).
//
// The engine draws kBatchLanes samples, prepares their geometries, then poses the whole
// batch at each pose and accumulates the lanes in sample order. Posing a batch has two
// implementations that give the same bits:
//   - evaluate_batch_scalar: the reference, lane by lane: the kinematics library's solve_pose /
//     solve_load_rates / cylinder_forces / lift_capacity_kg restated on the batch's fields,
//     with what depends on the sample only computed once per sample and one reciprocal per
//     denominator that the library divides by twice (so its last bits may differ from the
//     library's own, the same in every path);
//   - evaluate_batch_simd (batch_simd.cpp): Google Highway over structure-of-arrays lanes,
//     the same expressions in the same order, each operation IEEE-rounded (add, sub, mul,
//     div, sqrt; no fused multiply-add: the file is built with -ffp-contract=off), chosen at
//     run time among the targets the processor has (SSE4, AVX2, AVX-512, ...).
// Statistics never see which one ran: the lanes come out identical, and each path accumulates
// them in the same fixed order (accumulate_lanes_scalar / accumulate_lanes_simd: virtual lanes;
// the regression and the pose-invariant sums: sample order).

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
  // What the pose reads that depends on the sample only, computed once per sample rather than at
  // every pose: the boom dyad's B - A, |B - A|^2, its reciprocal and boom length^2 * |B - A|^2
  // (the same operations as the dyad's own, so the same bits); the bodies' squared lengths
  // (the dyads' r * r); and 1 / (link length * link length), which the link's rate multiplies by.
  kAbDx, kAbDy, kAbDd, kAbInverseDd, kBoomLength2Dd,
  kBoomLength2, kBellCrankLength2, kBucketLength2, kLinkLength2, kLinkInverseLength2,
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
  double boom_cyl_mm2 = 0.0, bucket_cyl_mm2 = 0.0;  // their squares (the dyads' r2 * r2)
  Branches branches;
  std::array<Vec2, kJointCount> nominal_joints{};
  std::array<Vec2, kMovingBodyCount> nominal_cos_sin{};
  std::array<double, kMovingBodyCount> mass_kg{};  // boom, bell crank, bucket link, bucket
  double payload_kg = 0.0;
  double boom_max_force_N = 0.0;
  bool lift_defined = false;
  // What the accumulation subtracts and bins: the nominal outputs and the lift histogram.
  double nominal_boom_force_N = 0.0, nominal_bucket_force_N = 0.0, nominal_lift_kg = 0.0;
  double histogram_lo = 0.0, histogram_hi = 1.0;
  int histogram_bins = 16;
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
  // The same as 1.0 / 0.0, for the SIMD accumulation's masks (filled by evaluate_batch_simd only).
  alignas(64) double assembled_mask[kBatchLanes];
  alignas(64) double lift_ok_mask[kBatchLanes];
  // Whether some lane's rotation is outside the series' range (evaluate_batch_simd only).
  bool rotation_fallback = false;
};

// Every lane's bores (body reference-pose frames), coordinate by coordinate.
struct BoreBatch {
  alignas(64) double x[kBoreCount][kBatchLanes];
  alignas(64) double y[kBoreCount][kBatchLanes];
};
// What preparing a geometry reads beside the bores: the moving bodies' CGs (kMovingBodies
// order: boom, bell crank, bucket link, bucket) and the payload's, in their bodies' frames.
struct PrepareConstants {
  std::array<Vec2, kMovingBodyCount> cg{};
  Vec2 payload_cg = Vec2::Zero();
};
// prepare<double> (kinematics/pose.hpp) and link_lengths (linearised.cpp) of all kBatchLanes
// lanes in SIMD lanes, the same operations in the same order: g.field (not g.lane) and the
// link lengths, pair by pair (bore_pairs() order).
void prepare_batch_simd(const BoreBatch& bores, const PrepareConstants& pc, GeometryBatch& g,
                        double (*links)[kBatchLanes]);

// Random123's Philox4x64-10 in SIMD lanes: a vectorised re-statement of its rounds
// (r123::Philox4x64: mulhilo64 by the multipliers PHILOX_M4x64_0/1, the Weyl key bumps
// PHILOX_W64_0/1), bit for bit its output, not a different generator. Lane l of the batch
// takes counter (first + l, block, 0, 0) under key (key0, key1); word k of block b goes through
// r123::u01fixedpt<double> into unit[4 b + k][l], for blocks [0, blocks) (blocks <= 8).
void philox_units_simd(std::uint64_t key0, std::uint64_t key1, std::uint64_t first, int blocks,
                       double (*unit)[kBatchLanes]);
// The same words, unconverted (for the test against Random123): word k of block b at words[4 b + k][l].
void philox_words_simd(std::uint64_t key0, std::uint64_t key1, std::uint64_t first, int blocks,
                       std::uint64_t (*words)[kBatchLanes]);

// The first `lanes` lanes (the rest may be left untouched).
void evaluate_batch_scalar(const GeometryBatch& g, const PoseConstants& pc, int lanes, BatchOutputs& out);
// All kBatchLanes lanes (unused ones must hold a valid geometry, e.g. a copy of lane 0).
void evaluate_batch_simd(const GeometryBatch& g, const PoseConstants& pc, BatchOutputs& out);

// The pose-dependent statistics of one pose within one chunk, accumulated lane-wise in
// kVirtualLanes virtual lanes: virtual lane v sums batch lanes v and v + kVirtualLanes of every
// batch, in that order (the chunk's samples first + v, first + v + 8, first + v + 16, ...), so
// that the accumulation reads the structure-of-arrays outputs straight. At the end of the chunk
// reduce_into adds each quantity's virtual lanes in order 0..7 into the chunk's PoseAccumulator;
// chunks then merge in index order as before. The lanes and their order depend only on the chunk
// (the sample count), never on threads or the SIMD target.
// Quantities: the pose-dependent scalars (ScalarBank's [kPoseInvariantScalarCount, kScalarCount):
// joints D..I, rotations, both cylinder forces), then the lift capacity (lift_ok lanes only).
inline constexpr int kVirtualLanes = 8;
static_assert(kBatchLanes % kVirtualLanes == 0);
inline constexpr int kLaneScalarCount = kScalarCount - kPoseInvariantScalarCount;
inline constexpr int kLaneLift = kLaneScalarCount;
inline constexpr int kLaneQuantityCount = kLaneScalarCount + 1;
inline constexpr int kLaneJointXyCount = kJointCount - kFrameJointCount;  // D..I

struct LaneBank {
  alignas(64) double s1[kLaneQuantityCount][kVirtualLanes];
  alignas(64) double s2[kLaneQuantityCount][kVirtualLanes];
  alignas(64) double s3[kLaneQuantityCount][kVirtualLanes];
  alignas(64) double s4[kLaneQuantityCount][kVirtualLanes];
  alignas(64) double lo[kLaneQuantityCount][kVirtualLanes];
  alignas(64) double hi[kLaneQuantityCount][kVirtualLanes];
  alignas(64) double xy[kLaneJointXyCount][kVirtualLanes];  // sum of dx * dy of joints D..I

  LaneBank() { reset(); }
  void reset();
  // Adds every quantity's virtual lanes, in order, to a (lo, hi: their min and max).
  void reduce_into(PoseAccumulator& a) const;
};

// What the scalar bookkeeping and the regression read beside the posed outputs: the last three
// regression outputs (the lift capacity's deviation, 0 where it has none; both cylinder forces'
// deviations) and the lift's histogram bin.
struct LaneOutputs {
  alignas(64) double y[3][kBatchLanes];
  // Histogram::bin_of of each lane's lift capacity (0: underflow, bins + 1: overflow), as a
  // double; meaningful only where the lane has a lift capacity.
  alignas(64) double histogram_bin[kBatchLanes];
};
// Lanes [0, lanes) that assembled (and for the lift, have a lift capacity) are added to bank.
void accumulate_lanes_scalar(const BatchOutputs& out, const PoseConstants& pc, int lanes, LaneBank& bank,
                             LaneOutputs& lout);
void accumulate_lanes_simd(const BatchOutputs& out, const PoseConstants& pc, int lanes, LaneBank& bank,
                           LaneOutputs& lout);

// bank.add_range<0, kPoseInvariantScalarCount>(v[l]) for l in [0, lanes), in that order, in SIMD
// lanes across the scalars: the same bits.
void add_invariant_scalars_simd(const std::array<std::array<double, kScalarCount>, kBatchLanes>& v, int lanes,
                                ScalarBank& bank);

// The regression cross moments of some lanes of one batch, in lane (sample) order. Output r of
// lane l: frame_dev[r][l] for the frame joints A, B, C (r < 6), out->dev[r][l] for D..I, then
// y->y[r - kLiftOutput][l].
struct BatchRegression {
  const std::array<std::array<double, kRegressionStride>, kBatchLanes>* x = nullptr;  // input rows
  const double (*frame_dev)[kBatchLanes] = nullptr;
  const BatchOutputs* out = nullptr;
  const LaneOutputs* y = nullptr;
  std::array<std::uint8_t, kBatchLanes> lane{};  // lane indices, ascending
  int lanes = 0;
  double output(int r, int l) const {
    if (r < 2 * kFrameJointCount) return frame_dev[r][l];
    if (r < kLiftOutput) return out->dev[r][l];
    return y->y[r - kLiftOutput][l];
  }
};
// Adds them in lane order, each element exactly as the scalar cross-moment loops do (dims input
// coordinates): the sums of x and x^2 if with_x, then outputs [row_begin, row_end) (multiples of 3).
void accumulate_regression_simd(const BatchRegression& in, int dims, RegressionMoments& m, int row_begin,
                                int row_end, bool with_x);
// The regression sums that do not depend on the pose: those of x and x^2 and the frame joints'
// rows (outputs [0, kSharedRegressionRows)). While a pose regresses every sample that the chunk
// may regress, the engine sums these once for all poses (in sample order, so the same bits).
inline constexpr int kSharedRegressionRows = 2 * kFrameJointCount;
inline void copy_shared_regression(const RegressionMoments& from, RegressionMoments& to) {
  to.reg_x = from.reg_x;
  to.reg_xx = from.reg_xx;
  for (int r = 0; r < kSharedRegressionRows; ++r) {
    to.reg_y[r] = from.reg_y[r];
    to.reg_xy[r] = from.reg_xy[r];
  }
}

// Rotation of each moving body minus its nominal rotation, deg, from the complex product of
// the two rotations: the tangent half-angle series when small (t2 times 1/7 rather than t2 / 7:
// one division fewer), atan2 otherwise.
inline constexpr double kToDeg = 180.0 / std::numbers::pi;
inline bool rotation_series_applies(double dc, double ds) { return dc > 0.0 && std::abs(ds) < 0.01; }
inline double rotation_series_deg(double dc, double ds) {
  const double t = ds / (1.0 + dc);
  const double t2 = t * t;
  return 2.0 * t * (1.0 - t2 * (1.0 / 3.0 - t2 * (1.0 / 5.0 - t2 * (1.0 / 7.0)))) * kToDeg;
}

}  // namespace zbar::tolerance::detail
