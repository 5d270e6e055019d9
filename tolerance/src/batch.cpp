#include "batch.hpp"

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
