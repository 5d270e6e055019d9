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
  // The sample-only parts of the pose (PrepareBatch computes the same in SIMD lanes).
  const double ab_dx = g.frame_B.x() - g.frame_A.x();
  const double ab_dy = g.frame_B.y() - g.frame_A.y();
  const double ab_dd = ab_dx * ab_dx + ab_dy * ab_dy;
  const double boom_length2 = g.boom.length * g.boom.length;
  const double link_length2 = g.bucket_link.length * g.bucket_link.length;
  put(kAbDx, ab_dx);
  put(kAbDy, ab_dy);
  put(kAbDd, ab_dd);
  put(kAbInverseDd, 1.0 / ab_dd);
  put(kBoomLength2Dd, boom_length2 * ab_dd);
  put(kBoomLength2, boom_length2);
  put(kBellCrankLength2, g.bell_crank.length * g.bell_crank.length);
  put(kBucketLength2, g.bucket.length * g.bucket.length);
  put(kLinkLength2, link_length2);
  put(kLinkInverseLength2, 1.0 / link_length2);
}

void evaluate_batch_scalar(const GeometryBatch& batch, const PoseConstants& pc, int lanes, BatchOutputs& out) {
  // solve_pose, solve_load_rates, cylinder_forces and lift_capacity_kg (kinematics/pose.hpp,
  // statics.hpp) restated on the batch's fields, lane by lane: the kinematics library's
  // expressions but for what is computed once per sample (GeometryBatch::store), one
  // reciprocal where the library divides two numbers by the same denominator, the bucket
  // cylinder's rates without the boom's (zero) ones, and t2 * (1/7) in the rotation series.
  // EvaluateBatch (batch_simd.cpp) does these operations in this order in every SIMD target.
  struct P {
    double x, y;
  };
  for (int l = 0; l < lanes; ++l) {
    auto f = [&](int field) { return batch.field[field][l]; };
    auto f2 = [&](int fx, int fy) { return P{f(fx), f(fy)}; };
    auto sub = [](const P& a, const P& b) { return P{a.x - b.x, a.y - b.y}; };
    auto place = [](const P& o, const P& u, const P& q) {
      return P{o.x + u.x * q.x - u.y * q.y, o.y + u.y * q.x + u.x * q.y};
    };
    auto scale = [](const P& a, double s) { return P{a.x * s, a.y * s}; };
    auto perp_times = [](const P& r, double w) { return P{-r.y * w, r.x * w}; };
    auto add = [](const P& a, const P& b) { return P{a.x + b.x, a.y + b.y}; };
    auto dot = [](const P& a, const P& b) { return a.x * b.x + a.y * b.y; };
    // detail::solve_dyad from |P2 - P1|^2 (dd), its reciprocal and r1^2 * dd.
    auto dyad_from = [](const P& p1, double dx, double dy, double dd, double inv_dd, double r1r1_dd, double r1r1,
                        double r2r2, double branch, P& x) {
      if (!(dd > 0.0)) return false;
      const double a_times_dd = 0.5 * (r1r1 - r2r2 + dd);
      const double h2_times_dd = r1r1_dd - a_times_dd * a_times_dd;
      if (!(h2_times_dd > 0.0)) return false;
      const double h_times_d = std::sqrt(h2_times_dd);
      const double along = a_times_dd * inv_dd;
      const double across = branch * h_times_d * inv_dd;
      x.x = p1.x + dx * along - dy * across;
      x.y = p1.y + dy * along + dx * across;
      return true;
    };
    auto dyad = [&](const P& p1, double r1r1, const P& p2, double r2r2, double branch, P& x) {
      const double dx = p2.x - p1.x;
      const double dy = p2.y - p1.y;
      const double dd = dx * dx + dy * dy;
      if (!(dd > 0.0)) return false;
      return dyad_from(p1, dx, dy, dd, 1.0 / dd, r1r1 * dd, r1r1, r2r2, branch, x);
    };
    out.assembled[l] = 0;
    out.lift_ok[l] = 0;
    const P A = f2(kAx, kAy), C = f2(kCx, kCy);
    P D, H, I;
    if (!dyad_from(A, f(kAbDx), f(kAbDy), f(kAbDd), f(kAbInverseDd), f(kBoomLength2Dd), f(kBoomLength2),
                   pc.boom_cyl_mm2, pc.branches.boom, D))
      continue;
    const P u_boom = scale(sub(D, A), f(kBoomInverseLength));
    const P E = place(A, u_boom, f2(kBoomEX, kBoomEY));
    const P F = place(A, u_boom, f2(kBoomFX, kBoomFY));
    const P cg_boom = place(A, u_boom, f2(kBoomCgX, kBoomCgY));
    if (!dyad(E, f(kBellCrankLength2), C, pc.bucket_cyl_mm2, pc.branches.bell_crank, H)) continue;
    const P u_bc = scale(sub(H, E), f(kBellCrankInverseLength));
    const P G = place(E, u_bc, f2(kBellCrankGX, kBellCrankGY));
    const P cg_bc = place(E, u_bc, f2(kBellCrankCgX, kBellCrankCgY));
    if (!dyad(F, f(kBucketLength2), G, f(kLinkLength2), pc.branches.bucket, I)) continue;
    const P u_bk = scale(sub(I, F), f(kBucketInverseLength));
    const P cg_bk = place(F, u_bk, f2(kBucketCgX, kBucketCgY));
    const P payload = place(F, u_bk, f2(kPayloadCgX, kPayloadCgY));
    const P u_link = scale(sub(I, G), f(kLinkInverseLength));
    const P cg_link = place(G, u_link, f2(kLinkCgX, kLinkCgY));
    out.assembled[l] = 1;

    // solve_load_rates. Boom cylinder (k = 0): the bucket cylinder's length rate is zero.
    const P B = f2(kBx, kBy);
    const P DA = sub(D, A), DB = sub(D, B), HC = sub(H, C), HE = sub(H, E), IG = sub(I, G), IF = sub(I, F);
    const P EA = sub(E, A), FA = sub(F, A), GE = sub(G, E);
    const double boom_den = DA.x * DB.y - DA.y * DB.x;
    const double bc_den = HC.x * -HE.y + HC.y * HE.x;
    const double bk_den = IG.x * -IF.y + IG.y * IF.x;
    const double inv_bc = 1.0 / bc_den, inv_bk = 1.0 / bk_den, inv_link2 = f(kLinkInverseLength2);
    double cg_rate_y[2][kMovingBodyCount], payload_rate_y[2];
    {
      const double w_boom = pc.boom_cyl_mm / boom_den;
      const P v_E = perp_times(EA, w_boom);
      const P v_F = perp_times(FA, w_boom);
      const double w_bc = (0.0 - dot(HC, v_E)) * inv_bc;
      const P v_G = add(v_E, perp_times(GE, w_bc));
      const double w_bk = -dot(IG, sub(v_F, v_G)) * inv_bk;
      const P v_I = add(v_F, perp_times(IF, w_bk));
      const double w_link = dot(P{-IG.y, IG.x}, sub(v_I, v_G)) * inv_link2;
      cg_rate_y[0][0] = (cg_boom.x - A.x) * w_boom;
      cg_rate_y[0][1] = v_E.y + (cg_bc.x - E.x) * w_bc;
      cg_rate_y[0][2] = v_G.y + (cg_link.x - G.x) * w_link;
      cg_rate_y[0][3] = v_F.y + (cg_bk.x - F.x) * w_bk;
      payload_rate_y[0] = v_F.y + (payload.x - F.x) * w_bk;
    }
    {
      // Bucket cylinder (k = 1): the boom does not move, so E and F stand still.
      const double w_bc = pc.bucket_cyl_mm * inv_bc;
      const P v_G = perp_times(GE, w_bc);
      const double w_bk = dot(IG, v_G) * inv_bk;
      const P v_I = perp_times(IF, w_bk);
      const double w_link = dot(P{-IG.y, IG.x}, sub(v_I, v_G)) * inv_link2;
      cg_rate_y[1][0] = 0.0;
      cg_rate_y[1][1] = (cg_bc.x - E.x) * w_bc;
      cg_rate_y[1][2] = v_G.y + (cg_link.x - G.x) * w_link;
      cg_rate_y[1][3] = (cg_bk.x - F.x) * w_bk;
      payload_rate_y[1] = (payload.x - F.x) * w_bk;
    }
    // cylinder_forces at full-scale payload (the bucket cylinder's sum has no boom term), and
    // lift_capacity_kg.
    double force[2];
    for (int k = 0; k < 2; ++k) {
      double sum = payload_rate_y[k] * pc.payload_kg;
      for (int b = k; b < kMovingBodyCount; ++b) sum += cg_rate_y[k][b] * pc.mass_kg[b];
      force[k] = sum * kStandardGravity;
    }
    out.boom_force_N[l] = force[0];
    out.bucket_force_N[l] = force[1];
    const double per_kg = payload_rate_y[0] * kStandardGravity;
    if (pc.lift_defined && per_kg > 1e-9) {
      double sum = cg_rate_y[0][0] * pc.mass_kg[0];
      for (int b = 1; b < kMovingBodyCount; ++b) sum += cg_rate_y[0][b] * pc.mass_kg[b];
      out.lift_kg[l] = (pc.boom_max_force_N - sum * kStandardGravity) / per_kg;
      out.lift_ok[l] = 1;
    }

    const P* joints[kJointCount] = {&A, &B, &C, &D, &E, &F, &G, &H, &I};
    for (int j = 3; j < kJointCount; ++j) {
      out.dev[2 * j][l] = joints[j]->x - pc.nominal_joints[j].x();
      out.dev[2 * j + 1][l] = joints[j]->y - pc.nominal_joints[j].y();
    }
    const P* axes[kMovingBodyCount] = {&u_boom, &u_bc, &u_link, &u_bk};
    for (int k = 0; k < kMovingBodyCount; ++k) {
      const P u0{f(kReferenceAxisX0 + k), f(kReferenceAxisY0 + k)};
      const P& axis = *axes[k];
      const double c = u0.x * axis.x + u0.y * axis.y;
      const double s = u0.x * axis.y - u0.y * axis.x;
      const double dc = c * pc.nominal_cos_sin[k].x() + s * pc.nominal_cos_sin[k].y();
      const double ds = s * pc.nominal_cos_sin[k].x() - c * pc.nominal_cos_sin[k].y();
      out.rotation_dc[k][l] = dc;
      out.rotation_ds[k][l] = ds;
      out.rotation_deg[k][l] =
          rotation_series_applies(dc, ds) ? rotation_series_deg(dc, ds) : std::atan2(ds, dc) * kToDeg;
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
