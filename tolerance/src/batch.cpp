#include "batch.hpp"

#include <algorithm>
#include <limits>

#include "zbar/kinematics/statics.hpp"

namespace zbar::tolerance::detail {

namespace {
constexpr std::array<Body, kMovingBodyCount> kMovingBodies{Body::Boom, Body::BellCrank, Body::BucketLink,
                                                           Body::Bucket};

const LocalBody<double>& local_body(const PreparedGeometry<double>& g, Body b) {
  switch (b) {
    case Body::BellCrank: return g.bell_crank;
    case Body::BucketLink: return g.bucket_link;
    case Body::Bucket: return g.bucket;
    default: return g.boom;
  }
}
}  // namespace

void GeometryBatch::store(int l) {
  const PreparedGeometry<double>& g = lane[l];
  auto put = [&](int f, double v) { field[f][l] = v; };
  put(kAx, g.frame_A.x());
  put(kAy, g.frame_A.y());
  put(kBx, g.frame_B.x());
  put(kBy, g.frame_B.y());
  put(kCx, g.frame_C.x());
  put(kCy, g.frame_C.y());
  put(kBoomLength, g.boom.length);
  put(kBoomInverseLength, g.boom.inverse_length);
  put(kBoomCgX, g.boom.cg.x());
  put(kBoomCgY, g.boom.cg.y());
  put(kBoomEX, g.boom_E.x());
  put(kBoomEY, g.boom_E.y());
  put(kBoomFX, g.boom_F.x());
  put(kBoomFY, g.boom_F.y());
  put(kBellCrankLength, g.bell_crank.length);
  put(kBellCrankInverseLength, g.bell_crank.inverse_length);
  put(kBellCrankCgX, g.bell_crank.cg.x());
  put(kBellCrankCgY, g.bell_crank.cg.y());
  put(kBellCrankGX, g.bell_crank_G.x());
  put(kBellCrankGY, g.bell_crank_G.y());
  put(kBucketLength, g.bucket.length);
  put(kBucketInverseLength, g.bucket.inverse_length);
  put(kBucketCgX, g.bucket.cg.x());
  put(kBucketCgY, g.bucket.cg.y());
  put(kPayloadCgX, g.payload_cg.x());
  put(kPayloadCgY, g.payload_cg.y());
  put(kLinkLength, g.bucket_link.length);
  put(kLinkInverseLength, g.bucket_link.inverse_length);
  put(kLinkCgX, g.bucket_link.cg.x());
  put(kLinkCgY, g.bucket_link.cg.y());
  for (int k = 0; k < kMovingBodyCount; ++k) {
    const Vec2& u = local_body(g, kMovingBodies[k]).reference_axis;
    put(kReferenceAxisX0 + k, u.x());
    put(kReferenceAxisY0 + k, u.y());
  }
}

void evaluate_batch_scalar(const GeometryBatch& batch, const PoseConstants& pc, int lanes, BatchOutputs& out) {
  // The statics read only the masses and the lift's boom force; a Machine with those.
  PoseData<double> d;
  for (int l = 0; l < lanes; ++l) {
    const PreparedGeometry<double>& g = batch.lane[l];
    const bool assembled = solve_pose(g, pc.boom_cyl_mm, pc.bucket_cyl_mm, d) == PoseStatus::Ok;
    out.assembled[l] = assembled;
    out.lift_ok[l] = 0;
    if (!assembled) continue;
    solve_load_rates(g, pc.boom_cyl_mm, pc.bucket_cyl_mm, d);  // all that the statics read
    for (int j = 3; j < kJointCount; ++j) {
      const Vec2 dev = d.joints[j] - pc.nominal_joints[j];
      out.dev[2 * j][l] = dev.x();
      out.dev[2 * j + 1][l] = dev.y();
    }
    for (int k = 0; k < kMovingBodyCount; ++k) {
      const Vec2& u0 = local_body(g, kMovingBodies[k]).reference_axis;
      const Vec2& axis = d.axis[index(kMovingBodies[k])];
      const double c = u0.x() * axis.x() + u0.y() * axis.y();
      const double s = u0.x() * axis.y() - u0.y() * axis.x();
      const double dc = c * pc.nominal_cos_sin[k].x() + s * pc.nominal_cos_sin[k].y();
      const double ds = s * pc.nominal_cos_sin[k].x() - c * pc.nominal_cos_sin[k].y();
      out.rotation_dc[k][l] = dc;
      out.rotation_ds[k][l] = ds;
      out.rotation_deg[k][l] =
          rotation_series_applies(dc, ds) ? rotation_series_deg(dc, ds) : std::atan2(ds, dc) * kToDeg;
    }
    // cylinder_forces and lift_capacity_kg, on the engine's constants.
    double force[2];
    for (int k = 0; k < 2; ++k) {
      double sum = d.payload_cg_rate[k].y() * pc.payload_kg;
      for (int b = 0; b < kMovingBodyCount; ++b) sum += d.cg_rate[k][index(kMovingBodies[b])].y() * pc.mass_kg[b];
      force[k] = sum * kStandardGravity;
    }
    out.boom_force_N[l] = force[0];
    out.bucket_force_N[l] = force[1];
    const double per_kg = d.payload_cg_rate[0].y() * kStandardGravity;
    if (pc.lift_defined && per_kg > 1e-9) {
      double sum = d.payload_cg_rate[0].y() * 0.0;
      for (int b = 0; b < kMovingBodyCount; ++b) sum += d.cg_rate[0][index(kMovingBodies[b])].y() * pc.mass_kg[b];
      out.lift_kg[l] = (pc.boom_max_force_N - sum * kStandardGravity) / per_kg;
      out.lift_ok[l] = 1;
    }
  }
}

}  // namespace zbar::tolerance::detail

namespace zbar::tolerance::detail {

void LaneBank::reset() {
  constexpr double inf = std::numeric_limits<double>::infinity();
  for (int q = 0; q < kLaneQuantityCount; ++q)
    for (int v = 0; v < kVirtualLanes; ++v) {
      s1[q][v] = s2[q][v] = s3[q][v] = s4[q][v] = 0.0;
      lo[q][v] = inf;
      hi[q][v] = -inf;
    }
  for (int j = 0; j < kLaneJointXyCount; ++j)
    for (int v = 0; v < kVirtualLanes; ++v) xy[j][v] = 0.0;
}

void LaneBank::reduce_into(PoseAccumulator& a) const {
  auto sum = [](const double (&lanes)[kVirtualLanes]) {
    double s = 0.0;
    for (int v = 0; v < kVirtualLanes; ++v) s += lanes[v];
    return s;
  };
  auto reduce = [&](int q, double& t1, double& t2, double& t3, double& t4, double& tlo, double& thi) {
    t1 += sum(s1[q]);
    t2 += sum(s2[q]);
    t3 += sum(s3[q]);
    t4 += sum(s4[q]);
    for (int v = 0; v < kVirtualLanes; ++v) {
      tlo = std::min(tlo, lo[q][v]);
      thi = std::max(thi, hi[q][v]);
    }
  };
  ScalarBank& sb = a.scalars;
  for (int q = 0; q < kLaneScalarCount; ++q) {
    const int k = kPoseInvariantScalarCount + q;
    reduce(q, sb.s1[k], sb.s2[k], sb.s3[k], sb.s4[k], sb.lo[k], sb.hi[k]);
  }
  reduce(kLaneLift, a.lift.s1, a.lift.s2, a.lift.s3, a.lift.s4, a.lift.lo, a.lift.hi);
  for (int j = 0; j < kLaneJointXyCount; ++j) a.joint_xy[kFrameJointCount + j] += sum(xy[j]);
}

void accumulate_lanes_scalar(const BatchOutputs& out, const PoseConstants& pc, int lanes, LaneBank& bank,
                             LaneOutputs& lout) {
  auto add = [&bank](int q, int v, double d) {
    const double d2 = d * d;
    bank.s1[q][v] += d;
    bank.s2[q][v] += d2;
    bank.s3[q][v] += d2 * d;
    bank.s4[q][v] += d2 * d2;
    bank.lo[q][v] = std::min(bank.lo[q][v], d);
    bank.hi[q][v] = std::max(bank.hi[q][v], d);
  };
  // Lane l goes to virtual lane l % kVirtualLanes; lanes in ascending order, so each virtual
  // lane takes v before v + kVirtualLanes, as the SIMD kernel adds them.
  for (int l = 0; l < lanes; ++l) {
    if (!out.assembled[l]) continue;
    const int v = l % kVirtualLanes;
    for (int r = 2 * kFrameJointCount; r < 2 * kJointCount; ++r) add(r - 2 * kFrameJointCount, v, out.dev[r][l]);
    for (int j = 0; j < kLaneJointXyCount; ++j) {
      const int r = 2 * (kFrameJointCount + j);
      bank.xy[j][v] += out.dev[r][l] * out.dev[r + 1][l];
    }
    constexpr int kRotation = 2 * kLaneJointXyCount;
    for (int k = 0; k < kMovingBodyCount; ++k) add(kRotation + k, v, out.rotation_deg[k][l]);
    const double boom = out.boom_force_N[l] - pc.nominal_boom_force_N;
    const double bucket = out.bucket_force_N[l] - pc.nominal_bucket_force_N;
    add(kRotation + kMovingBodyCount, v, boom);
    add(kRotation + kMovingBodyCount + 1, v, bucket);
    lout.y[0][l] = 0.0;
    lout.y[1][l] = boom;
    lout.y[2][l] = bucket;
    if (out.lift_ok[l]) {
      const double lift = out.lift_kg[l] - pc.nominal_lift_kg;
      add(kLaneLift, v, lift);
      lout.y[0][l] = lift;
      lout.histogram_bin[l] = Histogram::bin_of(
          (out.lift_kg[l] - pc.histogram_lo) / (pc.histogram_hi - pc.histogram_lo) * pc.histogram_bins, pc.histogram_bins);
    }
  }
}

}  // namespace zbar::tolerance::detail
