// A batch of perturbed machines posed at one pose, in SIMD lanes (Google Highway, dynamic
// dispatch). The expressions and their order are solve_pose's, solve_load_rates',
// cylinder_forces' and lift_capacity_kg's (kinematics/include/zbar/kinematics/pose.hpp and
// statics.hpp), one IEEE operation at a time, so every lane is bit-for-bit the scalar
// reference (evaluate_batch_scalar); this file is built with -ffp-contract=off so that no
// target fuses a multiply and an add.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "batch_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include <algorithm>
#include <type_traits>

#include "batch.hpp"
#include "normal_quantile.hpp"
#include "zbar/kinematics/counter_random.hpp"  // Random123's philox.h: the multipliers and key bumps
#include "zbar/kinematics/statics.hpp"

// GCC left the power sums' lambdas out of line (a call per quantity and batch).
#ifndef HWY_ATTR_INLINE_LAMBDA
#if defined(__GNUC__)
#define HWY_ATTR_INLINE_LAMBDA __attribute__((always_inline))
#else
#define HWY_ATTR_INLINE_LAMBDA
#endif
#endif

HWY_BEFORE_NAMESPACE();
namespace zbar::tolerance::detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

void EvaluateBatch(const GeometryBatch& g, const PoseConstants& pc, BatchOutputs& out) {
  // evaluate_batch_scalar (batch.cpp) in SIMD lanes: its operations in its order.
  const hn::CappedTag<double, 8> d;  // kBatchLanes and kRegressionStride are multiples of 8
  using V = hn::Vec<decltype(d)>;
  using MV = hn::Mask<decltype(d)>;
  const std::size_t N = hn::Lanes(d);
  // The pose is one long chain of dependent square roots and divisions; two vectors of lanes
  // side by side (W) give the processor two independent chains to overlap. Each lane's
  // operations are the same, so the same bits. Sizeless vectors (SVE, RVV) cannot be held in a
  // struct: one vector at a time there.
#if HWY_HAVE_SCALABLE
  constexpr std::size_t kGroup = 1;
  using W = V;
  using M = MV;
#define ZBAR_W1(op) [](const W& x) { return hn::op(x); }
#define ZBAR_W2(op) [](const W& x, const W& y) { return hn::op(x, y); }
  auto S = [&](double v) { return hn::Set(d, v); };
  auto ld = [&](const double* p) { return hn::Load(d, p); };
  auto st = [&](const W& v, double* p) { hn::Store(v, d, p); };
  auto IfThenElse = [](const M& m, const W& x, const W& y) { return hn::IfThenElse(m, x, y); };
  auto IfThenElseZero = [](const M& m, const W& x) { return hn::IfThenElseZero(m, x); };
  auto AllTrue = [&](const M& m) { return hn::AllTrue(d, m); };
  const M all_lanes = hn::FirstN(d, N);
#else
  constexpr std::size_t kGroup = 2;
  struct W {
    V a, b;
  };
  struct M {
    MV a, b;
  };
#define ZBAR_W1(op) [](const W& x) { return W{hn::op(x.a), hn::op(x.b)}; }
#define ZBAR_W2(op) [](const auto& x, const auto& y) { return std::decay_t<decltype(x)>{hn::op(x.a, y.a), hn::op(x.b, y.b)}; }
  auto S = [&](double v) { return W{hn::Set(d, v), hn::Set(d, v)}; };
  auto ld = [&](const double* p) { return W{hn::Load(d, p), hn::Load(d, p + N)}; };
  auto st = [&](const W& v, double* p) {
    hn::Store(v.a, d, p);
    hn::Store(v.b, d, p + N);
  };
  auto IfThenElse = [](const M& m, const W& x, const W& y) {
    return W{hn::IfThenElse(m.a, x.a, y.a), hn::IfThenElse(m.b, x.b, y.b)};
  };
  auto IfThenElseZero = [](const M& m, const W& x) { return W{hn::IfThenElseZero(m.a, x.a), hn::IfThenElseZero(m.b, x.b)}; };
  auto AllTrue = [&](const M& m) { return hn::AllTrue(d, m.a) && hn::AllTrue(d, m.b); };
  const M all_lanes{hn::FirstN(d, N), hn::FirstN(d, N)};
#endif
  const auto Add = ZBAR_W2(Add);
  const auto Sub = ZBAR_W2(Sub);
  const auto Mul = ZBAR_W2(Mul);
  const auto Div = ZBAR_W2(Div);
  const auto Gt = [](const W& x, const W& y) {
#if HWY_HAVE_SCALABLE
    return hn::Gt(x, y);
#else
    return M{hn::Gt(x.a, y.a), hn::Gt(x.b, y.b)};
#endif
  };
  const auto Lt = [&Gt](const W& x, const W& y) { return Gt(y, x); };
  const auto And = [](const M& x, const M& y) {
#if HWY_HAVE_SCALABLE
    return hn::And(x, y);
#else
    return M{hn::And(x.a, y.a), hn::And(x.b, y.b)};
#endif
  };
  const auto Sqrt = ZBAR_W1(Sqrt);
  const auto Neg = ZBAR_W1(Neg);
  const auto Abs = ZBAR_W1(Abs);
#undef ZBAR_W1
#undef ZBAR_W2
  const W zero = S(0.0), half = S(0.5), one = S(1.0);
  const W boom_cyl = S(pc.boom_cyl_mm), bucket_cyl = S(pc.bucket_cyl_mm);
  const W boom_cyl2 = S(pc.boom_cyl_mm2), bucket_cyl2 = S(pc.bucket_cyl_mm2);
  const W gravity = S(kStandardGravity);

  struct P2 {
    W x, y;
  };
  auto sub = [&](const P2& a, const P2& b) { return P2{Sub(a.x, b.x), Sub(a.y, b.y)}; };
  // detail::place: origin + u * local.x + perp(u) * local.y.
  auto place = [&](const P2& o, const P2& u, const P2& l) {
    return P2{Sub(Add(o.x, Mul(u.x, l.x)), Mul(u.y, l.y)),
              Add(Add(o.y, Mul(u.y, l.x)), Mul(u.x, l.y))};
  };
  // detail::solve_dyad without the transmission angle, from |P2 - P1|^2 (dd), its reciprocal
  // and r1^2 * dd; the mask says where it assembles.
  auto dyad_from = [&](const P2& p1, W dx, W dy, W dd, W inv_dd, W r1r1_dd, W r1r1, W r2r2, double branch, P2& x) -> M {
    const W a_times_dd = Mul(half, Add(Sub(r1r1, r2r2), dd));
    const W h2_times_dd = Sub(r1r1_dd, Mul(a_times_dd, a_times_dd));
    const M ok = And(Gt(dd, zero), Gt(h2_times_dd, zero));
    const W h_times_d = Sqrt(IfThenElse(ok, h2_times_dd, one));  // no square root of a negative
    const W along = Mul(a_times_dd, inv_dd);
    const W across = Mul(Mul(S(branch), h_times_d), inv_dd);
    x.x = Sub(Add(p1.x, Mul(dx, along)), Mul(dy, across));
    x.y = Add(Add(p1.y, Mul(dy, along)), Mul(dx, across));
    return ok;
  };
  auto dyad = [&](const P2& p1, W r1r1, const P2& p2, W r2r2, double branch, P2& x) -> M {
    const W dx = Sub(p2.x, p1.x);
    const W dy = Sub(p2.y, p1.y);
    const W dd = Add(Mul(dx, dx), Mul(dy, dy));
    return dyad_from(p1, dx, dy, dd, Div(one, dd), Mul(r1r1, dd), r1r1, r2r2, branch, x);
  };
  auto scale = [&](const P2& a, W s) { return P2{Mul(a.x, s), Mul(a.y, s)}; };
  // perp(r) * w
  auto perp_times = [&](const P2& r, W w) { return P2{Mul(Neg(r.y), w), Mul(r.x, w)}; };
  auto add = [&](const P2& a, const P2& b) { return P2{Add(a.x, b.x), Add(a.y, b.y)}; };
  auto dot = [&](const P2& a, const P2& b) { return Add(Mul(a.x, b.x), Mul(a.y, b.y)); };

  // rotation_series_applies in lanes: dc > 0 and |ds| < 0.01 (false for NaN, as there).
  M series_everywhere = all_lanes;
  const W series_limit = S(0.01);
  for (std::size_t i = 0; i < static_cast<std::size_t>(kBatchLanes); i += kGroup * N) {
    auto f = [&](int field) { return ld(&g.field[field][i]); };
    auto f2 = [&](int fx, int fy) { return P2{f(fx), f(fy)}; };
    const P2 A = f2(kAx, kAy), B = f2(kBx, kBy), C = f2(kCx, kCy);

    // solve_pose
    P2 D;
    const M ok_boom = dyad_from(A, f(kAbDx), f(kAbDy), f(kAbDd), f(kAbInverseDd), f(kBoomLength2Dd), f(kBoomLength2),
                                boom_cyl2, pc.branches.boom, D);
    const P2 u_boom = scale(sub(D, A), f(kBoomInverseLength));
    const P2 E = place(A, u_boom, f2(kBoomEX, kBoomEY));
    const P2 F = place(A, u_boom, f2(kBoomFX, kBoomFY));
    const P2 cg_boom = place(A, u_boom, f2(kBoomCgX, kBoomCgY));
    P2 H;
    const M ok_bc = dyad(E, f(kBellCrankLength2), C, bucket_cyl2, pc.branches.bell_crank, H);
    const P2 u_bc = scale(sub(H, E), f(kBellCrankInverseLength));
    const P2 G = place(E, u_bc, f2(kBellCrankGX, kBellCrankGY));
    const P2 cg_bc = place(E, u_bc, f2(kBellCrankCgX, kBellCrankCgY));
    P2 I;
    const M ok_bk = dyad(F, f(kBucketLength2), G, f(kLinkLength2), pc.branches.bucket, I);
    const P2 u_bk = scale(sub(I, F), f(kBucketInverseLength));
    const P2 cg_bk = place(F, u_bk, f2(kBucketCgX, kBucketCgY));
    const P2 payload = place(F, u_bk, f2(kPayloadCgX, kPayloadCgY));
    const P2 u_link = scale(sub(I, G), f(kLinkInverseLength));
    const P2 cg_link = place(G, u_link, f2(kLinkCgX, kLinkCgY));
    const M ok = And(And(ok_boom, ok_bc), ok_bk);

    // solve_load_rates, the boom cylinder's (k = 0) then the bucket cylinder's (k = 1).
    const P2 DA = sub(D, A), DB = sub(D, B), HC = sub(H, C), HE = sub(H, E), IG = sub(I, G), IF = sub(I, F);
    const P2 EA = sub(E, A), FA = sub(F, A), GE = sub(G, E);
    const W boom_den = Sub(Mul(DA.x, DB.y), Mul(DA.y, DB.x));
    const W bc_den = Add(Mul(HC.x, Neg(HE.y)), Mul(HC.y, HE.x));
    const W bk_den = Add(Mul(IG.x, Neg(IF.y)), Mul(IG.y, IF.x));
    const W inv_bc = Div(one, bc_den), inv_bk = Div(one, bk_den), inv_link2 = f(kLinkInverseLength2);
    const P2 perp_IG{Neg(IG.y), IG.x};
    W cg_rate_y[2][kMovingBodyCount], payload_rate_y[2];
    {
      const W w_boom = Div(boom_cyl, boom_den);
      const P2 v_E = perp_times(EA, w_boom);
      const P2 v_F = perp_times(FA, w_boom);
      const W w_bc = Mul(Sub(zero, dot(HC, v_E)), inv_bc);
      const P2 v_G = add(v_E, perp_times(GE, w_bc));
      const W w_bk = Mul(Neg(dot(IG, sub(v_F, v_G))), inv_bk);
      const P2 v_I = add(v_F, perp_times(IF, w_bk));
      const W w_link = Mul(dot(perp_IG, sub(v_I, v_G)), inv_link2);
      cg_rate_y[0][0] = Mul(Sub(cg_boom.x, A.x), w_boom);
      cg_rate_y[0][1] = Add(v_E.y, Mul(Sub(cg_bc.x, E.x), w_bc));
      cg_rate_y[0][2] = Add(v_G.y, Mul(Sub(cg_link.x, G.x), w_link));
      cg_rate_y[0][3] = Add(v_F.y, Mul(Sub(cg_bk.x, F.x), w_bk));
      payload_rate_y[0] = Add(v_F.y, Mul(Sub(payload.x, F.x), w_bk));
    }
    {
      const W w_bc = Mul(bucket_cyl, inv_bc);
      const P2 v_G = perp_times(GE, w_bc);
      const W w_bk = Mul(dot(IG, v_G), inv_bk);
      const P2 v_I = perp_times(IF, w_bk);
      const W w_link = Mul(dot(perp_IG, sub(v_I, v_G)), inv_link2);
      cg_rate_y[1][0] = zero;
      cg_rate_y[1][1] = Mul(Sub(cg_bc.x, E.x), w_bc);
      cg_rate_y[1][2] = Add(v_G.y, Mul(Sub(cg_link.x, G.x), w_link));
      cg_rate_y[1][3] = Mul(Sub(cg_bk.x, F.x), w_bk);
      payload_rate_y[1] = Mul(Sub(payload.x, F.x), w_bk);
    }

    // cylinder_forces at full-scale payload, and lift_capacity_kg
    W force[2];
    for (int k = 0; k < 2; ++k) {
      W sum = Mul(payload_rate_y[k], S(pc.payload_kg));
      for (int b = k; b < kMovingBodyCount; ++b) sum = Add(sum, Mul(cg_rate_y[k][b], S(pc.mass_kg[b])));
      force[k] = Mul(sum, gravity);
    }
    st(force[0], &out.boom_force_N[i]);
    st(force[1], &out.bucket_force_N[i]);
    const W per_kg = Mul(payload_rate_y[0], gravity);
    W empty = Mul(cg_rate_y[0][0], S(pc.mass_kg[0]));
    for (int b = 1; b < kMovingBodyCount; ++b) empty = Add(empty, Mul(cg_rate_y[0][b], S(pc.mass_kg[b])));
    const W lift = Div(Sub(S(pc.boom_max_force_N), Mul(empty, gravity)), per_kg);
    st(lift, &out.lift_kg[i]);
    const M lift_mask = And(ok, Gt(per_kg, S(1e-9)));
    st(IfThenElseZero(ok, one), &out.assembled_mask[i]);
    st(IfThenElseZero(lift_mask, pc.lift_defined ? one : zero), &out.lift_ok_mask[i]);

    // Joint deviations D..I from the nominal pose.
    const P2* joints[kJointCount] = {&A, &B, &C, &D, &E, &F, &G, &H, &I};
    for (int j = 3; j < kJointCount; ++j) {
      st(Sub(joints[j]->x, S(pc.nominal_joints[j].x())), &out.dev[2 * j][i]);
      st(Sub(joints[j]->y, S(pc.nominal_joints[j].y())), &out.dev[2 * j + 1][i]);
    }
    // Rotations minus the nominal ones: the series here, atan2 after (scalar) where it does not apply.
    const P2* axes[kMovingBodyCount] = {&u_boom, &u_bc, &u_link, &u_bk};
    for (int k = 0; k < kMovingBodyCount; ++k) {
      const P2 u0{f(kReferenceAxisX0 + k), f(kReferenceAxisY0 + k)};
      const P2& axis = *axes[k];
      const W c = Add(Mul(u0.x, axis.x), Mul(u0.y, axis.y));
      const W s = Sub(Mul(u0.x, axis.y), Mul(u0.y, axis.x));
      const W nx = S(pc.nominal_cos_sin[k].x()), ny = S(pc.nominal_cos_sin[k].y());
      const W dc = Add(Mul(c, nx), Mul(s, ny));
      const W ds = Sub(Mul(s, nx), Mul(c, ny));
      const W t = Div(ds, Add(one, dc));
      const W t2 = Mul(t, t);
      const W inner = Sub(S(1.0 / 5.0), Mul(t2, S(1.0 / 7.0)));
      const W middle = Sub(S(1.0 / 3.0), Mul(t2, inner));
      const W poly = Sub(one, Mul(t2, middle));
      const W deg = Mul(Mul(Mul(S(2.0), t), poly), S(kToDeg));
      st(dc, &out.rotation_dc[k][i]);
      st(ds, &out.rotation_ds[k][i]);
      st(deg, &out.rotation_deg[k][i]);
      series_everywhere = And(series_everywhere, And(Gt(dc, zero), Lt(Abs(ds), series_limit)));
    }
  }
  out.rotation_fallback = !AllTrue(series_everywhere);
  for (int l = 0; l < kBatchLanes; ++l) {
    out.assembled[l] = out.assembled_mask[l] != 0.0;
    out.lift_ok[l] = out.lift_ok_mask[l] != 0.0;
  }
}

void PrepareBatch(const BoreBatch& bores, const PrepareConstants& pc, GeometryBatch& g, double (*links)[kBatchLanes]) {
  const hn::CappedTag<double, 8> d;
  using V = hn::Vec<decltype(d)>;
  const std::size_t N = hn::Lanes(d);
  const V one = hn::Set(d, 1.0);
  for (std::size_t i = 0; i < static_cast<std::size_t>(kBatchLanes); i += N) {
    auto bx = [&](Bore b) { return hn::Load(d, &bores.x[index(b)][i]); };
    auto by = [&](Bore b) { return hn::Load(d, &bores.y[index(b)][i]); };
    auto put = [&](int field, V v) { hn::Store(v, d, &g.field[field][i]); };
    put(kAx, bx(Bore::FrameA));
    put(kAy, by(Bore::FrameA));
    put(kBx, bx(Bore::FrameB));
    put(kBy, by(Bore::FrameB));
    put(kCx, bx(Bore::FrameC));
    put(kCy, by(Bore::FrameC));
    // detail::make_local_body: length, inverse length, reference axis, then points in the
    // local frame (r.dot(u), cross(u, r)).
    struct Local {
      V px, py, ux, uy;
    };
    auto body = [&](Bore pivot, Bore driven, int length_field, int axis_k) {
      const V px = bx(pivot), py = by(pivot);
      const V dx = hn::Sub(bx(driven), px), dy = hn::Sub(by(driven), py);
      const V length = hn::Sqrt(hn::Add(hn::Mul(dx, dx), hn::Mul(dy, dy)));
      const V inv = hn::Div(one, length);
      const V ux = hn::Mul(dx, inv), uy = hn::Mul(dy, inv);
      put(length_field, length);
      put(length_field + 1, inv);
      put(kReferenceAxisX0 + axis_k, ux);
      put(kReferenceAxisY0 + axis_k, uy);
      return Local{px, py, ux, uy};
    };
    auto to_local = [&](const Local& b, V x, V y, int fx, int fy) {
      const V rx = hn::Sub(x, b.px), ry = hn::Sub(y, b.py);
      put(fx, hn::Add(hn::Mul(rx, b.ux), hn::Mul(ry, b.uy)));
      put(fy, hn::Sub(hn::Mul(b.ux, ry), hn::Mul(b.uy, rx)));
    };
    auto constant = [&](const Vec2& v, int fx, int fy, const Local& b) {
      to_local(b, hn::Set(d, v.x()), hn::Set(d, v.y()), fx, fy);
    };
    const Local boom = body(Bore::BoomA, Bore::BoomD, kBoomLength, 0);
    constant(pc.cg[0], kBoomCgX, kBoomCgY, boom);
    to_local(boom, bx(Bore::BoomE), by(Bore::BoomE), kBoomEX, kBoomEY);
    to_local(boom, bx(Bore::BoomF), by(Bore::BoomF), kBoomFX, kBoomFY);
    const Local bc = body(Bore::BellCrankE, Bore::BellCrankH, kBellCrankLength, 1);
    constant(pc.cg[1], kBellCrankCgX, kBellCrankCgY, bc);
    to_local(bc, bx(Bore::BellCrankG), by(Bore::BellCrankG), kBellCrankGX, kBellCrankGY);
    const Local bk = body(Bore::BucketF, Bore::BucketI, kBucketLength, 3);
    constant(pc.cg[3], kBucketCgX, kBucketCgY, bk);
    constant(pc.payload_cg, kPayloadCgX, kPayloadCgY, bk);
    const Local link = body(Bore::BucketLinkG, Bore::BucketLinkI, kLinkLength, 2);
    constant(pc.cg[2], kLinkCgX, kLinkCgY, link);
    // GeometryBatch::store's sample-only parts of the pose.
    {
      const V ab_dx = hn::Sub(bx(Bore::FrameB), bx(Bore::FrameA));
      const V ab_dy = hn::Sub(by(Bore::FrameB), by(Bore::FrameA));
      const V ab_dd = hn::Add(hn::Mul(ab_dx, ab_dx), hn::Mul(ab_dy, ab_dy));
      auto length2 = [&](int field) {
        const V l = hn::Load(d, &g.field[field][i]);
        return hn::Mul(l, l);
      };
      const V boom_length2 = length2(kBoomLength);
      const V link_length2 = length2(kLinkLength);
      put(kAbDx, ab_dx);
      put(kAbDy, ab_dy);
      put(kAbDd, ab_dd);
      put(kAbInverseDd, hn::Div(one, ab_dd));
      put(kBoomLength2Dd, hn::Mul(boom_length2, ab_dd));
      put(kBoomLength2, boom_length2);
      put(kBellCrankLength2, length2(kBellCrankLength));
      put(kBucketLength2, length2(kBucketLength));
      put(kLinkLength2, link_length2);
      put(kLinkInverseLength2, hn::Div(one, link_length2));
    }
    // link_lengths: |bores[second] - bores[first]| of every pair.
    const auto& pairs = bore_pairs();
    for (int k = 0; k < kBorePairCount; ++k) {
      const V dx = hn::Sub(bx(pairs[k].second), bx(pairs[k].first));
      const V dy = hn::Sub(by(pairs[k].second), by(pairs[k].first));
      hn::Store(hn::Sqrt(hn::Add(hn::Mul(dx, dx), hn::Mul(dy, dy))), d, &links[k][i]);
    }
  }
}

// r123::Philox4x64-10 (Random123/philox.h) over kBatchLanes consecutive counters. mulhilo64 is
// put together from four 32 x 32 -> 64-bit products (no SIMD target multiplies 64 x 64 -> 128).
// Each lane's output is Random123's exactly (integer arithmetic: no rounding anywhere).
template <bool kUnits>
HWY_INLINE void PhiloxLanes(std::uint64_t key0, std::uint64_t key1, std::uint64_t first, int blocks, double (*unit)[kBatchLanes],
                            std::uint64_t (*words)[kBatchLanes]) {
  const hn::CappedTag<std::uint64_t, 8> du;
  const hn::Repartition<std::uint32_t, decltype(du)> du32;
  const hn::Rebind<double, decltype(du)> d;
  const hn::RebindToSigned<decltype(du)> di;
  using VU = hn::Vec<decltype(du)>;
  const std::size_t N = hn::Lanes(du);
  constexpr std::uint64_t kM0 = PHILOX_M4x64_0, kM1 = PHILOX_M4x64_1;
  constexpr std::uint64_t kW0 = PHILOX_W64_0, kW1 = PHILOX_W64_1;
  constexpr int kRounds = 10;
  std::uint64_t k0[kRounds], k1[kRounds];
  k0[0] = key0;
  k1[0] = key1;
  for (int r = 1; r < kRounds; ++r) {
    k0[r] = k0[r - 1] + kW0;
    k1[r] = k1[r - 1] + kW1;
  }
  const VU low32 = hn::Set(du, 0xffffffffULL);
  // lo = a * b mod 2^64, hi = a * b / 2^64, for the constant a.
#if HWY_TARGET == HWY_SCALAR
  // One lane: no 32-bit lanes to multiply in; the same decomposition on plain integers.
  (void)low32;
  (void)du32;
  auto mulhilo = [&](std::uint64_t a, VU bv, VU& hi) {
    const std::uint64_t b = hn::GetLane(bv);
    const std::uint64_t ll = (a & 0xffffffffULL) * (b & 0xffffffffULL), lh = (a & 0xffffffffULL) * (b >> 32);
    const std::uint64_t hl = (a >> 32) * (b & 0xffffffffULL), hh = (a >> 32) * (b >> 32);
    const std::uint64_t mid = (ll >> 32) + (lh & 0xffffffffULL) + (hl & 0xffffffffULL);
    hi = hn::Set(du, hh + (lh >> 32) + (hl >> 32) + (mid >> 32));
    return hn::Set(du, (mid << 32) | (ll & 0xffffffffULL));
  };
#else
  auto mulhilo = [&](std::uint64_t a, VU b, VU& hi) {
    const auto a_lo = hn::BitCast(du32, hn::Set(du, a & 0xffffffffULL));
    const auto a_hi = hn::BitCast(du32, hn::Set(du, a >> 32));
    const auto b_lo = hn::BitCast(du32, b);
    const auto b_hi = hn::BitCast(du32, hn::ShiftRight<32>(b));
    const VU ll = hn::MulEven(a_lo, b_lo), lh = hn::MulEven(a_lo, b_hi);
    const VU hl = hn::MulEven(a_hi, b_lo), hh = hn::MulEven(a_hi, b_hi);
    const VU mid = hn::Add(hn::Add(hn::ShiftRight<32>(ll), hn::And(lh, low32)), hn::And(hl, low32));
    hi = hn::Add(hn::Add(hh, hn::ShiftRight<32>(lh)), hn::Add(hn::ShiftRight<32>(hl), hn::ShiftRight<32>(mid)));
    return hn::Or(hn::ShiftLeft<32>(mid), hn::And(ll, low32));
  };
#endif
  const auto one = hn::Set(du, 1);
  const auto scale = hn::Set(d, 0x1.0p-53);  // u01fixedpt<double>: (1 | w >> 11) * 2^-53
  for (std::size_t i = 0; i < static_cast<std::size_t>(kBatchLanes); i += N) {
    const VU counter = hn::Iota(du, first + i);
    // One Philox round of a block's four words.
    auto round = [&](int r, VU& c0, VU& c1, VU& c2, VU& c3) {
      VU hi0, hi1;
      const VU lo0 = mulhilo(kM0, c0, hi0);
      const VU lo1 = mulhilo(kM1, c2, hi1);
      const VU n0 = hn::Xor(hn::Xor(hi1, c1), hn::Set(du, k0[r]));
      const VU n2 = hn::Xor(hn::Xor(hi0, c3), hn::Set(du, k1[r]));
      c0 = n0;
      c1 = lo1;
      c2 = n2;
      c3 = lo0;
    };
    auto put = [&](int b, VU c0, VU c1, VU c2, VU c3) {
      const VU out[4] = {c0, c1, c2, c3};
      for (int k = 0; k < 4; ++k) {
        if constexpr (kUnits) {
          const auto w = hn::BitCast(di, hn::Or(hn::ShiftRight<11>(out[k]), one));
          hn::Store(hn::Mul(hn::ConvertTo(d, w), scale), d, &unit[4 * b + k][i]);
        } else {
          hn::Store(out[k], du, &words[4 * b + k][i]);
        }
      }
    };
    // Two blocks' rounds side by side: each block's 10 rounds are one dependent chain of
    // multiplications, and the second block's chain overlaps the first's (integer operations:
    // the same words).
    int b = 0;
    for (; b + 1 < blocks; b += 2) {
      VU c0 = counter, c1 = hn::Set(du, static_cast<std::uint64_t>(b)), c2 = hn::Zero(du), c3 = hn::Zero(du);
      VU e0 = counter, e1 = hn::Set(du, static_cast<std::uint64_t>(b + 1)), e2 = hn::Zero(du), e3 = hn::Zero(du);
      for (int r = 0; r < kRounds; ++r) {
        round(r, c0, c1, c2, c3);
        round(r, e0, e1, e2, e3);
      }
      put(b, c0, c1, c2, c3);
      put(b + 1, e0, e1, e2, e3);
    }
    for (; b < blocks; ++b) {
      VU c0 = counter, c1 = hn::Set(du, static_cast<std::uint64_t>(b)), c2 = hn::Zero(du), c3 = hn::Zero(du);
      for (int r = 0; r < kRounds; ++r) round(r, c0, c1, c2, c3);
      put(b, c0, c1, c2, c3);
    }
  }
}

void PhiloxUnits(std::uint64_t key0, std::uint64_t key1, std::uint64_t first, int blocks, double (*unit)[kBatchLanes]) {
  PhiloxLanes<true>(key0, key1, first, blocks, unit, nullptr);
}
void PhiloxWords(std::uint64_t key0, std::uint64_t key1, std::uint64_t first, int blocks,
                 std::uint64_t (*words)[kBatchLanes]) {
  PhiloxLanes<false>(key0, key1, first, blocks, nullptr, words);
}

// standard_normal_quantile (normal_quantile.hpp) lane by lane, the same operations in the same
// order; n is a multiple of 8.
void NormalQuantiles(const double* p, std::size_t n, double* z) {
  const hn::CappedTag<double, 8> d;
  const hn::RebindToSigned<decltype(d)> di;
  const hn::RebindToUnsigned<decltype(d)> du;
  using V = hn::Vec<decltype(d)>;
  using C = NormalQuantileCoefficients;
  using L = LogCoefficients;
  const std::size_t N = hn::Lanes(d);
  auto horner = [&](const double (&c)[8], V r) {
    V v = hn::Set(d, c[7]);
    for (int k = 6; k >= 0; --k) v = hn::Add(hn::Mul(v, r), hn::Set(d, c[k]));
    return v;
  };
  auto log_positive = [&](V x) {
    const auto bits = hn::BitCast(du, x);
    V k = hn::Sub(hn::ConvertTo(d, hn::BitCast(di, hn::ShiftRight<52>(bits))), hn::Set(d, 1023.0));
    V m = hn::BitCast(d, hn::Or(hn::And(bits, hn::Set(du, L::mantissa_mask)), hn::Set(du, L::exponent_one)));
    const auto high = hn::Gt(m, hn::Set(d, L::sqrt2));
    m = hn::IfThenElse(high, hn::Mul(m, hn::Set(d, 0.5)), m);
    k = hn::IfThenElse(high, hn::Add(k, hn::Set(d, 1.0)), k);
    const V f = hn::Sub(m, hn::Set(d, 1.0));
    const V s = hn::Div(f, hn::Add(hn::Set(d, 2.0), f));
    const V zz = hn::Mul(s, s);
    const V w = hn::Mul(zz, zz);
    auto lg = [&](int i) { return hn::Set(d, L::lg[i]); };
    const V t1 = hn::Mul(w, hn::Add(lg(2), hn::Mul(w, hn::Add(lg(4), hn::Mul(w, lg(6))))));
    const V t2 = hn::Mul(zz, hn::Add(lg(1), hn::Mul(w, hn::Add(lg(3), hn::Mul(w, hn::Add(lg(5), hn::Mul(w, lg(7))))))));
    const V big_r = hn::Add(t2, t1);
    const V hfsq = hn::Mul(hn::Mul(hn::Set(d, 0.5), f), f);
    const V inner = hn::Add(hn::Mul(s, hn::Add(hfsq, big_r)), hn::Mul(k, hn::Set(d, L::ln2_lo)));
    return hn::Sub(hn::Mul(k, hn::Set(d, L::ln2_hi)), hn::Sub(hn::Sub(hfsq, inner), f));
  };
  for (std::size_t i = 0; i < n; i += N) {
    const V pv = hn::LoadU(d, p + i);
    const V q = hn::Sub(pv, hn::Set(d, 0.5));
    const auto central = hn::Le(hn::Abs(q), hn::Set(d, C::split1));
    const V rc = hn::Sub(hn::Set(d, C::const1), hn::Mul(q, q));
    V result;
    if (hn::AllTrue(d, central)) {
      result = hn::Div(hn::Mul(q, horner(C::a, rc)), horner(C::b, rc));
    } else {
      const auto lower = hn::Lt(q, hn::Zero(d));
      const V tail = hn::IfThenElse(lower, pv, hn::Sub(hn::Set(d, 1.0), pv));
      const V r = hn::Sqrt(hn::Neg(log_positive(tail)));
      const auto near_tail = hn::Le(r, hn::Set(d, C::split2));
      V v;
      if (hn::AllTrue(d, hn::Or(central, near_tail))) {
        // No lane beyond r = 5 (p < 1.4e-11): the central and near-tail lanes share one
        // rational function, each lane with its own argument and coefficients, and one
        // division. A lane's operations are still its region's, so its bits are too.
        const V arg = hn::IfThenElse(central, rc, hn::Sub(r, hn::Set(d, C::const2)));
        auto select = [&](const double (&a)[8], const double (&b)[8]) {
          V v8 = hn::IfThenElse(central, hn::Set(d, a[7]), hn::Set(d, b[7]));
          for (int k = 6; k >= 0; --k)
            v8 = hn::Add(hn::Mul(v8, arg), hn::IfThenElse(central, hn::Set(d, a[k]), hn::Set(d, b[k])));
          return v8;
        };
        const V num = select(C::a, C::c);
        const V den = select(C::b, C::d);
        v = hn::Div(hn::IfThenElse(central, hn::Mul(q, num), num), den);
      } else {
        result = hn::Div(hn::Mul(q, horner(C::a, rc)), horner(C::b, rc));
        const V r1 = hn::Sub(r, hn::Set(d, C::const2));
        const V r2 = hn::Sub(r, hn::Set(d, C::split2));
        const V near = hn::Div(horner(C::c, r1), horner(C::d, r1));
        const V far = hn::Div(horner(C::e, r2), horner(C::f, r2));
        v = hn::IfThenElse(central, result, hn::IfThenElse(near_tail, near, far));
      }
      result = hn::IfThenElse(central, v, hn::IfThenElse(lower, hn::Neg(v), v));
    }
    hn::StoreU(result, d, z + i);
  }
}

// accumulate_lanes_scalar (batch.cpp) in SIMD lanes: virtual lane v takes batch lane v, then
// batch lane v + kVirtualLanes, with the scalar code's operations, so the bits are the scalar
// path's. Lanes that are not added add zeros (x + 0 is x: the sums start at +0 and never become
// -0) and keep their min and max. Folding the batch's two halves into one set of sums halves the
// loads and stores of the bank (the kernel is bound by them).
void AccumulateLanes(const BatchOutputs& out, const PoseConstants& pc, int lanes, LaneBank& bank, LaneOutputs& lout) {
  const hn::CappedTag<double, 8> d;  // kVirtualLanes is a multiple of the lane count
  using V = hn::Vec<decltype(d)>;
  using M = hn::Mask<decltype(d)>;
  const std::size_t N = hn::Lanes(d);
  const V zero = hn::Zero(d), one = hn::Set(d, 1.0);
  // Two halves, held in named variables rather than arrays (sizeless SVE / RVV vectors cannot be).
  static_assert(kBatchLanes == 2 * kVirtualLanes);
  constexpr std::size_t kHalf = kVirtualLanes;
  for (std::size_t v = 0; v < kHalf; v += N) {
    const std::size_t i0 = v, i1 = v + kHalf;
    auto valid = [&](std::size_t i) { return hn::FirstN(d, static_cast<std::size_t>(std::max(0, lanes - static_cast<int>(i)))); };
    const M m0 = hn::And(valid(i0), hn::Gt(hn::Load(d, &out.assembled_mask[i0]), zero));
    const M m1 = hn::And(valid(i1), hn::Gt(hn::Load(d, &out.assembled_mask[i1]), zero));
    const M ml0 = hn::And(m0, hn::Gt(hn::Load(d, &out.lift_ok_mask[i0]), zero));
    const M ml1 = hn::And(m1, hn::Gt(hn::Load(d, &out.lift_ok_mask[i1]), zero));
    // Where every lane of both halves is added (the usual batch), the masks are all true and are
    // left out: x stays x, and the min and max compare x alone (the same bits).
    const bool all0 = hn::AllTrue(d, m0) && hn::AllTrue(d, m1);
    const bool all_lift = all0 && hn::AllTrue(d, ml0) && hn::AllTrue(d, ml1);
    // Quantity q's sums of virtual lanes [v, v + N): x0 from batch lanes v.., then x1 from v + 8...
    auto add_masked = [&](bool masked, int q, const M& mask0, V x0, const M& mask1, V x1) HWY_ATTR_INLINE_LAMBDA {
      V s1 = hn::Load(d, &bank.s1[q][v]), s2 = hn::Load(d, &bank.s2[q][v]), s3 = hn::Load(d, &bank.s3[q][v]),
        s4 = hn::Load(d, &bank.s4[q][v]), lo = hn::Load(d, &bank.lo[q][v]), hi = hn::Load(d, &bank.hi[q][v]);
      auto one_half = [&](const M& mask, V x) HWY_ATTR_INLINE_LAMBDA {
        if (masked) x = hn::IfThenElseZero(mask, x);
        const V x2 = hn::Mul(x, x);
        s1 = hn::Add(s1, x);
        s2 = hn::Add(s2, x2);
        s3 = hn::Add(s3, hn::Mul(x2, x));
        s4 = hn::Add(s4, hn::Mul(x2, x2));
        if (masked) {
          lo = hn::IfThenElse(hn::And(mask, hn::Lt(x, lo)), x, lo);
          hi = hn::IfThenElse(hn::And(mask, hn::Lt(hi, x)), x, hi);
        } else {
          // x < lo ? x : lo and x > hi ? x : hi, the scalar path's std::min(lo, x) and
          // std::max(hi, x), in one instruction each (x86's minpd / maxpd, Highway's scalar
          // HWY_MIN / HWY_MAX; they differ only where x is NaN, which an added lane never is).
          lo = hn::Min(x, lo);
          hi = hn::Max(x, hi);
        }
      };
      one_half(mask0, x0);
      one_half(mask1, x1);
      hn::Store(s1, d, &bank.s1[q][v]);
      hn::Store(s2, d, &bank.s2[q][v]);
      hn::Store(s3, d, &bank.s3[q][v]);
      hn::Store(s4, d, &bank.s4[q][v]);
      hn::Store(lo, d, &bank.lo[q][v]);
      hn::Store(hi, d, &bank.hi[q][v]);
    };
    auto add = [&](int q, const M& mask0, V x0, const M& mask1, V x1) HWY_ATTR_INLINE_LAMBDA {
      if (all0)
        add_masked(false, q, mask0, x0, mask1, x1);
      else
        add_masked(true, q, mask0, x0, mask1, x1);
    };
    auto add_row = [&](int q, const double* row) {
      add(q, m0, hn::Load(d, row + i0), m1, hn::Load(d, row + i1));
    };
    for (int r = 2 * kFrameJointCount; r < 2 * kJointCount; ++r) add_row(r - 2 * kFrameJointCount, out.dev[r]);
    for (int j = 0; j < kLaneJointXyCount; ++j) {
      const int r = 2 * (kFrameJointCount + j);
      V sum = hn::Load(d, &bank.xy[j][v]);
      sum = hn::Add(sum, hn::IfThenElseZero(m0, hn::Mul(hn::Load(d, &out.dev[r][i0]), hn::Load(d, &out.dev[r + 1][i0]))));
      sum = hn::Add(sum, hn::IfThenElseZero(m1, hn::Mul(hn::Load(d, &out.dev[r][i1]), hn::Load(d, &out.dev[r + 1][i1]))));
      hn::Store(sum, d, &bank.xy[j][v]);
    }
    constexpr int kRotation = 2 * kLaneJointXyCount;
    for (int k = 0; k < kMovingBodyCount; ++k) add_row(kRotation + k, out.rotation_deg[k]);
    const V nominal_boom = hn::Set(d, pc.nominal_boom_force_N), nominal_bucket = hn::Set(d, pc.nominal_bucket_force_N);
    const V nominal_lift = hn::Set(d, pc.nominal_lift_kg);
    const V lo = hn::Set(d, pc.histogram_lo), hi = hn::Set(d, pc.histogram_hi);
    const V bins = hn::Set(d, double(pc.histogram_bins));
    // The forces' and the lift's deviations, the last regression outputs and the histogram bins.
    auto extra = [&](std::size_t i, const M& ml, V& boom, V& bucket, V& lift) {
      boom = hn::Sub(hn::Load(d, &out.boom_force_N[i]), nominal_boom);
      bucket = hn::Sub(hn::Load(d, &out.bucket_force_N[i]), nominal_bucket);
      const V lift_kg = hn::Load(d, &out.lift_kg[i]);
      lift = hn::Sub(lift_kg, nominal_lift);
      hn::Store(hn::IfThenElseZero(ml, lift), d, &lout.y[0][i]);
      hn::Store(boom, d, &lout.y[1][i]);
      hn::Store(bucket, d, &lout.y[2][i]);
      const V t = hn::Mul(hn::Div(hn::Sub(lift_kg, lo), hn::Sub(hi, lo)), bins);
      // Histogram::bin_of: NaN or below 0 to the underflow bin, from bins on to the overflow bin.
      const V bin = hn::IfThenElse(
          hn::Ge(t, zero), hn::IfThenElse(hn::Ge(t, bins), hn::Add(bins, one), hn::Add(hn::Floor(t), one)), zero);
      hn::Store(bin, d, &lout.histogram_bin[i]);
    };
    V boom0 = zero, bucket0 = zero, lift0 = zero, boom1 = zero, bucket1 = zero, lift1 = zero;
    extra(i0, ml0, boom0, bucket0, lift0);
    extra(i1, ml1, boom1, bucket1, lift1);
    add(kRotation + kMovingBodyCount, m0, boom0, m1, boom1);
    add(kRotation + kMovingBodyCount + 1, m0, bucket0, m1, bucket1);
    if (all_lift)
      add_masked(false, kLaneLift, ml0, lift0, ml1, lift1);
    else
      add_masked(true, kLaneLift, ml0, lift0, ml1, lift1);
  }
}

// ScalarBank::add_range<0, kPoseInvariantScalarCount> of lanes [0, lanes), in lane (sample)
// order: each scalar's sums add its lanes one after the other, as there, with several scalars
// side by side in SIMD lanes and the sums held in registers across the batch (the library's
// baseline build gives the compiler two doubles per vector, and it loaded and stored every sum
// at every lane). min / max: x < lo ? x : lo and x > hi ? x : hi (minpd / maxpd; Highway's scalar
// HWY_MIN / HWY_MAX for non-NaN values: link lengths and frame offsets are never NaN).
void AddInvariantScalars(const std::array<std::array<double, kScalarCount>, kBatchLanes>& v, int lanes,
                         ScalarBank& bank) {
  const hn::CappedTag<double, 4> d;
  const std::size_t N = hn::Lanes(d);
  static_assert(kPoseInvariantScalarCount % 4 == 0);
  for (std::size_t k = 0; k < static_cast<std::size_t>(kPoseInvariantScalarCount); k += N) {
    auto s1 = hn::LoadU(d, &bank.s1[k]), s2 = hn::LoadU(d, &bank.s2[k]), s3 = hn::LoadU(d, &bank.s3[k]),
         s4 = hn::LoadU(d, &bank.s4[k]), lo = hn::LoadU(d, &bank.lo[k]), hi = hn::LoadU(d, &bank.hi[k]);
    for (int l = 0; l < lanes; ++l) {
      const auto x = hn::LoadU(d, &v[static_cast<std::size_t>(l)][k]);
      const auto x2 = hn::Mul(x, x);
      s1 = hn::Add(s1, x);
      s2 = hn::Add(s2, x2);
      s3 = hn::Add(s3, hn::Mul(x2, x));
      s4 = hn::Add(s4, hn::Mul(x2, x2));
      lo = hn::Min(x, lo);
      hi = hn::Max(x, hi);
    }
    hn::StoreU(s1, d, &bank.s1[k]);
    hn::StoreU(s2, d, &bank.s2[k]);
    hn::StoreU(s3, d, &bank.s3[k]);
    hn::StoreU(s4, d, &bank.s4[k]);
    hn::StoreU(lo, d, &bank.lo[k]);
    hn::StoreU(hi, d, &bank.hi[k]);
  }
}

void AccumulateRegression(const BatchRegression& in, int dims, RegressionMoments& m, int row_begin, int row_end,
                          bool with_x) {
  const hn::CappedTag<double, 8> d;  // kBatchLanes and kRegressionStride are multiples of 8
  const int N = static_cast<int>(hn::Lanes(d));
  if (in.lanes == 0) return;
  // Output r of lane l: the frame joints' deviations, the posed joints', then the lanes' own.
  auto y_row = [&in](int r) -> const double* {
    if (r < 2 * kFrameJointCount) return in.frame_dev[r];
    if (r < kLiftOutput) return in.out->dev[r];
    return in.y->y[r - kLiftOutput];
  };
  // Cross moments: rows are padded to kRegressionStride (a multiple of N) with zeros.
  const auto& xs = *in.x;
  for (int c = 0; with_x && c < dims; c += N) {
    auto sx = hn::LoadU(d, &m.reg_x[c]), sxx = hn::LoadU(d, &m.reg_xx[c]);
    for (int e = 0; e < in.lanes; ++e) {
      const auto x = hn::LoadU(d, &xs[in.lane[e]][c]);
      sx = hn::Add(sx, x);
      sxx = hn::Add(sxx, hn::Mul(x, x));
    }
    hn::StoreU(sx, d, &m.reg_x[c]);
    hn::StoreU(sxx, d, &m.reg_xx[c]);
  }
#if HWY_HAVE_SCALABLE
  for (int r = row_begin; r < row_end; ++r) {
    // In a local: the row pointers could alias m as far as the compiler knows.
    const double* row = y_row(r);
    double sum = m.reg_y[r];
    for (int e = 0; e < in.lanes; ++e) sum += row[in.lane[e]];
    m.reg_y[r] = sum;
  }
#endif
  // Each element still adds its lanes' products in lane order; kOutputs x kChunks of them at
  // once, so that the additions of different elements overlap instead of each element's chain
  // of 16 dependent additions waiting on the one before.
#if HWY_HAVE_SCALABLE
  // Sizeless vectors (SVE, RVV) cannot be held in arrays: one element at a time, the same sums.
  for (int r = row_begin; r < row_end; ++r)
    for (int c = 0; c < dims; c += N) {
      auto sum = hn::LoadU(d, &m.reg_xy[r][c]);
      for (int e = 0; e < in.lanes; ++e) {
        const int l = in.lane[e];
        sum = hn::Add(sum, hn::Mul(hn::LoadU(d, &xs[l][c]), hn::Set(d, y_row(r)[l])));
      }
      hn::StoreU(sum, d, &m.reg_xy[r][c]);
    }
#else
  using V = hn::Vec<decltype(d)>;
  constexpr int kOutputs = 3, kChunks = 4;
  static_assert(kRegressionOutputCount % kOutputs == 0 && kSharedRegressionRows % kOutputs == 0);
  // Whole vectors of coordinates; a remainder of at most half a vector (28 coordinates of the
  // bore model on AVX-512: 3 vectors and 4) goes through half-width vectors below, not a whole
  // vector of which half is padding.
  const hn::Half<decltype(d)> dh;
  const int half_lanes = static_cast<int>(hn::Lanes(dh));
  int chunks = dims / N;
  const int rem = dims - chunks * N;
  const bool half_tail = rem > 0 && N > 1 && rem <= half_lanes;
  if (rem > 0 && !half_tail) ++chunks;
  using VH = hn::Vec<decltype(dh)>;
  const int c_tail = chunks * N;
  // One group of kOutputs rows over vectors [c0, c0 + CN) (and the half-width remainder if
  // TAIL), with the counts fixed at compile time so that the sums stay in registers.
  auto group = [&]<int CN, bool TAIL>(int r0, int c0) {
    V sum[kOutputs][CN > 0 ? CN : 1];
    VH tail_sum[kOutputs];
    for (int g = 0; g < kOutputs; ++g) {
      for (int h = 0; h < CN; ++h) sum[g][h] = hn::LoadU(d, &m.reg_xy[r0 + g][(c0 + h) * N]);
      if constexpr (TAIL) tail_sum[g] = hn::LoadU(dh, &m.reg_xy[r0 + g][c_tail]);
    }
    const double* rows[kOutputs];
    for (int g = 0; g < kOutputs; ++g) rows[g] = y_row(r0 + g);
    // The outputs' own sums (reg_y) ride along on the first pass over the rows' elements:
    // kOutputs independent chains instead of one dependent chain per output.
    const bool first_pass = c0 == 0;
    double y_sum[kOutputs];
    for (int g = 0; g < kOutputs; ++g) y_sum[g] = m.reg_y[r0 + g];
    for (int e = 0; e < in.lanes; ++e) {
      const int l = in.lane[e];
      for (int g = 0; g < kOutputs; ++g) {
        const double yv = rows[g][l];
        y_sum[g] += yv;
        const V y = hn::Set(d, yv);
        for (int h = 0; h < CN; ++h) sum[g][h] = hn::Add(sum[g][h], hn::Mul(hn::LoadU(d, &xs[l][(c0 + h) * N]), y));
        if constexpr (TAIL) tail_sum[g] = hn::Add(tail_sum[g], hn::Mul(hn::LoadU(dh, &xs[l][c_tail]), hn::Set(dh, yv)));
      }
    }
    for (int g = 0; g < kOutputs; ++g) {
      if (first_pass) m.reg_y[r0 + g] = y_sum[g];
      for (int h = 0; h < CN; ++h) hn::StoreU(sum[g][h], d, &m.reg_xy[r0 + g][(c0 + h) * N]);
      if constexpr (TAIL) hn::StoreU(tail_sum[g], dh, &m.reg_xy[r0 + g][c_tail]);
    }
  };
  for (int r0 = row_begin; r0 < row_end; r0 += kOutputs)
    for (int c0 = 0; c0 < chunks || (c0 == 0 && half_tail); c0 += kChunks) {
      const int cn = std::max(0, std::min(kChunks, chunks - c0));
      // The half-width remainder rides with the last whole vectors.
      const bool tail = half_tail && c0 + kChunks >= chunks;
      static_assert(kChunks == 4);
      switch (cn * 2 + (tail ? 1 : 0)) {
        case 0: break;
        case 1: group.template operator()<0, true>(r0, c0); break;
        case 2: group.template operator()<1, false>(r0, c0); break;
        case 3: group.template operator()<1, true>(r0, c0); break;
        case 4: group.template operator()<2, false>(r0, c0); break;
        case 5: group.template operator()<2, true>(r0, c0); break;
        case 6: group.template operator()<3, false>(r0, c0); break;
        case 7: group.template operator()<3, true>(r0, c0); break;
        case 8: group.template operator()<4, false>(r0, c0); break;
        default: group.template operator()<4, true>(r0, c0); break;
      }
    }
#endif
}

}  // namespace HWY_NAMESPACE
}  // namespace zbar::tolerance::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace zbar::tolerance::detail {

HWY_EXPORT(EvaluateBatch);
HWY_EXPORT(PrepareBatch);
HWY_EXPORT(PhiloxUnits);
HWY_EXPORT(PhiloxWords);
HWY_EXPORT(AccumulateLanes);
HWY_EXPORT(AccumulateRegression);
HWY_EXPORT(AddInvariantScalars);
HWY_EXPORT(NormalQuantiles);

}  // namespace zbar::tolerance::detail

namespace zbar::tolerance {

void standard_normal_quantiles(const double* p, std::size_t n, double* z) {
  const std::size_t whole = n / 8 * 8;
  if (whole > 0) HWY_DYNAMIC_DISPATCH(detail::NormalQuantiles)(p, whole, z);
  for (std::size_t i = whole; i < n; ++i) z[i] = detail::standard_normal_quantile(p[i]);
}

}  // namespace zbar::tolerance

namespace zbar::tolerance::detail {

void accumulate_lanes_simd(const BatchOutputs& out, const PoseConstants& pc, int lanes, LaneBank& bank,
                           LaneOutputs& lout) {
  HWY_DYNAMIC_DISPATCH(AccumulateLanes)(out, pc, lanes, bank, lout);
}

void add_invariant_scalars_simd(const std::array<std::array<double, kScalarCount>, kBatchLanes>& v, int lanes,
                                ScalarBank& bank) {
  HWY_DYNAMIC_DISPATCH(AddInvariantScalars)(v, lanes, bank);
}

void accumulate_regression_simd(const BatchRegression& in, int dims, RegressionMoments& m, int row_begin,
                                int row_end, bool with_x) {
  HWY_DYNAMIC_DISPATCH(AccumulateRegression)(in, dims, m, row_begin, row_end, with_x);
}

void philox_units_simd(std::uint64_t key0, std::uint64_t key1, std::uint64_t first, int blocks,
                       double (*unit)[kBatchLanes]) {
  HWY_DYNAMIC_DISPATCH(PhiloxUnits)(key0, key1, first, blocks, unit);
}
void philox_words_simd(std::uint64_t key0, std::uint64_t key1, std::uint64_t first, int blocks,
                       std::uint64_t (*words)[kBatchLanes]) {
  HWY_DYNAMIC_DISPATCH(PhiloxWords)(key0, key1, first, blocks, words);
}

void prepare_batch_simd(const BoreBatch& bores, const PrepareConstants& pc, GeometryBatch& g,
                        double (*links)[kBatchLanes]) {
  HWY_DYNAMIC_DISPATCH(PrepareBatch)(bores, pc, g, links);
}

void evaluate_batch_simd(const GeometryBatch& g, const PoseConstants& pc, BatchOutputs& out) {
  HWY_DYNAMIC_DISPATCH(EvaluateBatch)(g, pc, out);
  if (!out.rotation_fallback) return;
  for (int k = 0; k < kMovingBodyCount; ++k)
    for (int l = 0; l < kBatchLanes; ++l)
      if (!rotation_series_applies(out.rotation_dc[k][l], out.rotation_ds[k][l]))
        out.rotation_deg[k][l] = std::atan2(out.rotation_ds[k][l], out.rotation_dc[k][l]) * kToDeg;
}

}  // namespace zbar::tolerance::detail
#endif  // HWY_ONCE
