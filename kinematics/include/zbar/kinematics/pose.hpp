#pragma once
// Closed-form posing of the Z-bar from the two pin-to-pin cylinder lengths, and the
// first-order rates of every point with respect to those lengths.
//
// Everything is templated on the scalar so that the same code runs in double (the fast
// path: no allocation, no trigonometry, a few square roots) and in ceres::Jet (exact
// derivatives with respect to bore coordinates for the linearised tolerance method and
// for calibration).
//
// Units: mm, rad. Frame: front-frame system, x forward, y up; angles counter-clockwise.
//
// Chain: the boom turns about A so that |B-D| is the boom cylinder length (dyad A,B -> D);
// the bell crank turns about E so that |C-H| is the bucket cylinder length (dyad E,C -> H);
// the bucket turns about F and the bucket link closes the four-bar (dyad F,G -> I).

#include <array>
#include <cmath>
#include <cstdint>

#include <Eigen/Core>

#include "zbar/kinematics/machine.hpp"
#include "zbar/kinematics/topology.hpp"

namespace zbar {

template <class T>
using Vec2T = Eigen::Matrix<T, 2, 1>;

template <class T>
using BoreArray = std::array<Vec2T<T>, kBoreCount>;

enum class PoseStatus : std::uint8_t {
  Ok = 0,
  BoomDoesNotAssemble,       // no D with |A-D| = boom A-D and |B-D| = boom cylinder
  BellCrankDoesNotAssemble,  // no H with |E-H| = bell crank E-H and |C-H| = bucket cylinder
  BucketDoesNotAssemble,     // no I closing the four-bar F-I (bucket), G-I (bucket link)
};
const char* describe(PoseStatus s);

enum class Dyad : std::uint8_t { Boom = 0, BellCrank = 1, Bucket = 2 };
inline constexpr int kDyadCount = 3;
const char* name(Dyad d);

// Which cylinder a rate is taken with respect to.
enum class Actuator : std::uint8_t { Boom = 0, Bucket = 1 };

template <class T>
inline Vec2T<T> perp(const Vec2T<T>& v) {  // v turned +90 degrees
  return Vec2T<T>(-v.y(), v.x());
}
template <class T>
inline T cross(const Vec2T<T>& a, const Vec2T<T>& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// One moving body expressed in a local frame whose origin is its pivot bore and whose
// x axis points at its driven bore, both at the reference pose. Posing a body is then
// world = origin + u * local.x + perp(u) * local.y with u the current pivot->driven unit
// vector: no rotation matrix, no trigonometry.
template <class T>
struct LocalBody {
  Vec2T<T> reference_axis;  // unit pivot->driven vector at the reference pose (body frame)
  T length;                 // |driven - pivot|
  T inverse_length;         // kept so that posing multiplies instead of dividing
  Vec2T<T> cg;              // local coordinates
};

// Everything that depends on the bores and mass properties but not on the pose.
// Built once per geometry (per Monte Carlo sample, per calibration iterate), then posed
// at any number of cylinder lengths.
template <class T>
struct PreparedGeometry {
  Vec2T<T> frame_A, frame_B, frame_C;
  LocalBody<T> boom;        // pivot A, driven D
  Vec2T<T> boom_E, boom_F;  // local
  LocalBody<T> bell_crank;  // pivot E, driven H
  Vec2T<T> bell_crank_G;    // local
  LocalBody<T> bucket;      // pivot F, driven I
  Vec2T<T> payload_cg;      // bucket local
  LocalBody<T> bucket_link; // pivot G, driven I
  Branches branches;
};

template <class T>
struct PoseData {
  std::array<Vec2T<T>, kJointCount> joints{};
  std::array<Vec2T<T>, kBodyCount> cg{};  // frame entry unused
  Vec2T<T> payload_cg{};
  std::array<Vec2T<T>, kBodyCount> axis{};  // current pivot->driven unit vector; frame unused
  // sin of each dyad's transmission angle (the angle at its solved point); 0 = singular.
  std::array<T, kDyadCount> transmission_sin{};

  // Rates d(point)/d(cylinder length), filled by solve_rates: [Actuator][...]. Unitless (mm/mm).
  std::array<std::array<Vec2T<T>, kJointCount>, 2> joint_rate{};
  std::array<std::array<Vec2T<T>, kBodyCount>, 2> cg_rate{};
  std::array<Vec2T<T>, 2> payload_cg_rate{};
  std::array<std::array<T, kBodyCount>, 2> angular_rate{};  // rad/mm
};

namespace detail {

template <class T>
LocalBody<T> make_local_body(const Vec2T<T>& pivot, const Vec2T<T>& driven, const Vec2T<T>& cg_body_frame,
                             Vec2T<T>* extra_local, const Vec2T<T>* extra_body_frame, int extra_count) {
  using std::sqrt;
  LocalBody<T> b;
  const Vec2T<T> d = driven - pivot;
  b.length = sqrt(d.squaredNorm());
  b.inverse_length = T(1.0) / b.length;
  b.reference_axis = d * b.inverse_length;
  const Vec2T<T>& u = b.reference_axis;
  auto to_local = [&](const Vec2T<T>& p) {
    const Vec2T<T> r = p - pivot;
    return Vec2T<T>(r.dot(u), cross(u, r));
  };
  b.cg = to_local(cg_body_frame);
  for (int i = 0; i < extra_count; ++i) extra_local[i] = to_local(extra_body_frame[i]);
  return b;
}

template <class T>
inline Vec2T<T> place(const Vec2T<T>& origin, const Vec2T<T>& u, const Vec2T<T>& local) {
  return Vec2T<T>(origin.x() + u.x() * local.x() - u.y() * local.y(),
                  origin.y() + u.y() * local.x() + u.x() * local.y());
}

// The point X with |X-P1| = r1 and |X-P2| = r2 on the side `branch` (+1: cross(P2-P1, X-P1) > 0).
// Returns false when the circles do not meet. transmission_sin = sin of the angle at X.
template <class T>
inline bool solve_dyad(const Vec2T<T>& p1, const T& r1, const Vec2T<T>& p2, const T& r2, double branch,
                       Vec2T<T>& x, T& transmission_sin) {
  using std::sqrt;
  // Written on scalars: Eigen's 2-vector expressions cost shuffles here, and this is the
  // innermost operation of every Monte Carlo sample.
  const T dx = p2.x() - p1.x();
  const T dy = p2.y() - p1.y();
  const T dd = dx * dx + dy * dy;
  if (!(dd > T(0.0))) return false;
  const T a_times_dd = T(0.5) * (r1 * r1 - r2 * r2 + dd);  // a * |d| * |d|
  const T h2_times_dd = r1 * r1 * dd - a_times_dd * a_times_dd;  // h^2 * |d|^2
  if (!(h2_times_dd > T(0.0))) return false;
  const T inv_dd = T(1.0) / dd;
  const T h_times_d = sqrt(h2_times_dd);  // h * |d|
  const T along = a_times_dd * inv_dd;
  const T across = branch * h_times_d * inv_dd;
  x.x() = p1.x() + dx * along - dy * across;
  x.y() = p1.y() + dy * along + dx * across;
  transmission_sin = h_times_d / (r1 * r2);
  return true;
}

}  // namespace detail

// Prepares a geometry from bore positions (body reference-pose frames) and the model's
// mass properties and branches.
template <class T>
PreparedGeometry<T> prepare(const BoreArray<T>& bores, const Machine& m, const Branches& branches) {
  auto cg = [&](Body b) -> Vec2T<T> { return m.bodies[index(b)].cg.template cast<T>(); };
  auto bore = [&](Bore b) -> const Vec2T<T>& { return bores[index(b)]; };
  PreparedGeometry<T> g;
  g.frame_A = bore(Bore::FrameA);
  g.frame_B = bore(Bore::FrameB);
  g.frame_C = bore(Bore::FrameC);
  {
    Vec2T<T> local[2];
    const Vec2T<T> pts[2] = {bore(Bore::BoomE), bore(Bore::BoomF)};
    g.boom = detail::make_local_body<T>(bore(Bore::BoomA), bore(Bore::BoomD), cg(Body::Boom), local, pts, 2);
    g.boom_E = local[0];
    g.boom_F = local[1];
  }
  {
    Vec2T<T> local[1];
    const Vec2T<T> pts[1] = {bore(Bore::BellCrankG)};
    g.bell_crank =
        detail::make_local_body<T>(bore(Bore::BellCrankE), bore(Bore::BellCrankH), cg(Body::BellCrank), local, pts, 1);
    g.bell_crank_G = local[0];
  }
  {
    Vec2T<T> local[1];
    const Vec2T<T> pts[1] = {m.payload_cg.template cast<T>()};
    g.bucket = detail::make_local_body<T>(bore(Bore::BucketF), bore(Bore::BucketI), cg(Body::Bucket), local, pts, 1);
    g.payload_cg = local[0];
  }
  g.bucket_link = detail::make_local_body<T>(bore(Bore::BucketLinkG), bore(Bore::BucketLinkI), cg(Body::BucketLink),
                                             nullptr, nullptr, 0);
  g.branches = branches;
  return g;
}

// Poses the linkage. Positions only; call solve_rates afterwards for the rates.
// On failure the data is partly written and must not be used.
template <class T>
PoseStatus solve_pose(const PreparedGeometry<T>& g, const T& boom_cyl_mm, const T& bucket_cyl_mm, PoseData<T>& d) {
  auto& J = d.joints;
  J[index(Joint::A)] = g.frame_A;
  J[index(Joint::B)] = g.frame_B;
  J[index(Joint::C)] = g.frame_C;

  Vec2T<T>& D = J[index(Joint::D)];
  if (!detail::solve_dyad(g.frame_A, g.boom.length, g.frame_B, boom_cyl_mm, g.branches.boom, D,
                          d.transmission_sin[0]))
    return PoseStatus::BoomDoesNotAssemble;
  const Vec2T<T> u_boom = (D - g.frame_A) * g.boom.inverse_length;
  d.axis[index(Body::Boom)] = u_boom;
  J[index(Joint::E)] = detail::place(g.frame_A, u_boom, g.boom_E);
  J[index(Joint::F)] = detail::place(g.frame_A, u_boom, g.boom_F);
  d.cg[index(Body::Boom)] = detail::place(g.frame_A, u_boom, g.boom.cg);

  const Vec2T<T>& E = J[index(Joint::E)];
  Vec2T<T>& H = J[index(Joint::H)];
  if (!detail::solve_dyad(E, g.bell_crank.length, g.frame_C, bucket_cyl_mm, g.branches.bell_crank, H,
                          d.transmission_sin[1]))
    return PoseStatus::BellCrankDoesNotAssemble;
  const Vec2T<T> u_bc = (H - E) * g.bell_crank.inverse_length;
  d.axis[index(Body::BellCrank)] = u_bc;
  J[index(Joint::G)] = detail::place(E, u_bc, g.bell_crank_G);
  d.cg[index(Body::BellCrank)] = detail::place(E, u_bc, g.bell_crank.cg);

  const Vec2T<T>& F = J[index(Joint::F)];
  const Vec2T<T>& G = J[index(Joint::G)];
  Vec2T<T>& I = J[index(Joint::I)];
  if (!detail::solve_dyad(F, g.bucket.length, G, g.bucket_link.length, g.branches.bucket, I, d.transmission_sin[2]))
    return PoseStatus::BucketDoesNotAssemble;
  const Vec2T<T> u_bk = (I - F) * g.bucket.inverse_length;
  d.axis[index(Body::Bucket)] = u_bk;
  d.cg[index(Body::Bucket)] = detail::place(F, u_bk, g.bucket.cg);
  d.payload_cg = detail::place(F, u_bk, g.payload_cg);
  const Vec2T<T> u_link = (I - G) * g.bucket_link.inverse_length;
  d.axis[index(Body::BucketLink)] = u_link;
  d.cg[index(Body::BucketLink)] = detail::place(G, u_link, g.bucket_link.cg);
  return PoseStatus::Ok;
}

// Velocity analysis of the posed chain: the rate of every joint, CG and body angle with
// respect to each cylinder length, the other held. Each dyad's denominator is its
// transmission measure, so a near-singular pose gives large but finite rates.
template <class T>
void solve_rates(const PreparedGeometry<T>& g, const T& boom_cyl_mm, const T& bucket_cyl_mm, PoseData<T>& d) {
  const auto& J = d.joints;
  const Vec2T<T>& A = J[index(Joint::A)];
  const Vec2T<T>& B = J[index(Joint::B)];
  const Vec2T<T>& C = J[index(Joint::C)];
  const Vec2T<T>& D = J[index(Joint::D)];
  const Vec2T<T>& E = J[index(Joint::E)];
  const Vec2T<T>& F = J[index(Joint::F)];
  const Vec2T<T>& G = J[index(Joint::G)];
  const Vec2T<T>& H = J[index(Joint::H)];
  const Vec2T<T>& I = J[index(Joint::I)];
  const T boom_den = cross<T>(D - A, D - B);
  const T bc_den = (H - C).dot(perp<T>(H - E));
  const T bk_den = (I - G).dot(perp<T>(I - F));
  const T link_len2 = g.bucket_link.length * g.bucket_link.length;
  for (int k = 0; k < 2; ++k) {
    auto& v = d.joint_rate[k];
    auto& w = d.angular_rate[k];
    const T dl_boom = k == 0 ? boom_cyl_mm : T(0.0);      // L dL, from d(|X-P|^2)/2
    const T dl_bucket = k == 1 ? bucket_cyl_mm : T(0.0);
    w[index(Body::Frame)] = T(0.0);
    const T w_boom = dl_boom / boom_den;
    w[index(Body::Boom)] = w_boom;
    v[index(Joint::A)].setZero();
    v[index(Joint::B)].setZero();
    v[index(Joint::C)].setZero();
    v[index(Joint::D)] = perp<T>(D - A) * w_boom;
    v[index(Joint::E)] = perp<T>(E - A) * w_boom;
    v[index(Joint::F)] = perp<T>(F - A) * w_boom;
    const T w_bc = (dl_bucket - (H - C).dot(v[index(Joint::E)])) / bc_den;
    w[index(Body::BellCrank)] = w_bc;
    v[index(Joint::H)] = v[index(Joint::E)] + perp<T>(H - E) * w_bc;
    v[index(Joint::G)] = v[index(Joint::E)] + perp<T>(G - E) * w_bc;
    const T w_bk = -((I - G).dot(v[index(Joint::F)] - v[index(Joint::G)])) / bk_den;
    w[index(Body::Bucket)] = w_bk;
    v[index(Joint::I)] = v[index(Joint::F)] + perp<T>(I - F) * w_bk;
    const T w_link = perp<T>(I - G).dot(v[index(Joint::I)] - v[index(Joint::G)]) / link_len2;
    w[index(Body::BucketLink)] = w_link;

    auto& c = d.cg_rate[k];
    c[index(Body::Frame)].setZero();
    c[index(Body::Boom)] = perp<T>(d.cg[index(Body::Boom)] - A) * w_boom;
    c[index(Body::BellCrank)] = v[index(Joint::E)] + perp<T>(d.cg[index(Body::BellCrank)] - E) * w_bc;
    c[index(Body::BucketLink)] = v[index(Joint::G)] + perp<T>(d.cg[index(Body::BucketLink)] - G) * w_link;
    c[index(Body::Bucket)] = v[index(Joint::F)] + perp<T>(d.cg[index(Body::Bucket)] - F) * w_bk;
    d.payload_cg_rate[k] = v[index(Joint::F)] + perp<T>(d.payload_cg - F) * w_bk;
  }
}

// The part of solve_rates that the statics read (cylinder_forces, lift_capacity_kg): the
// vertical rate of each moving body's CG and of the payload CG, for both actuators, in mm/mm.
// Only cg_rate[k][b].y() and payload_cg_rate[k].y() are written; every other rate is left as
// it was. The Monte Carlo engine poses each sample at every pose and needs nothing else, and
// the expressions and their order are solve_rates' own, so the values are bit-for-bit its.
template <class T>
void solve_load_rates(const PreparedGeometry<T>& g, const T& boom_cyl_mm, const T& bucket_cyl_mm, PoseData<T>& d) {
  const auto& J = d.joints;
  const Vec2T<T>& A = J[index(Joint::A)];
  const Vec2T<T>& B = J[index(Joint::B)];
  const Vec2T<T>& C = J[index(Joint::C)];
  const Vec2T<T>& D = J[index(Joint::D)];
  const Vec2T<T>& E = J[index(Joint::E)];
  const Vec2T<T>& F = J[index(Joint::F)];
  const Vec2T<T>& G = J[index(Joint::G)];
  const Vec2T<T>& H = J[index(Joint::H)];
  const Vec2T<T>& I = J[index(Joint::I)];
  const T boom_den = cross<T>(D - A, D - B);
  const T bc_den = (H - C).dot(perp<T>(H - E));
  const T bk_den = (I - G).dot(perp<T>(I - F));
  const T link_len2 = g.bucket_link.length * g.bucket_link.length;
  for (int k = 0; k < 2; ++k) {
    const T dl_boom = k == 0 ? boom_cyl_mm : T(0.0);
    const T dl_bucket = k == 1 ? bucket_cyl_mm : T(0.0);
    const T w_boom = dl_boom / boom_den;
    const Vec2T<T> v_E = perp<T>(E - A) * w_boom;
    const Vec2T<T> v_F = perp<T>(F - A) * w_boom;
    const T w_bc = (dl_bucket - (H - C).dot(v_E)) / bc_den;
    const Vec2T<T> v_G = v_E + perp<T>(G - E) * w_bc;
    const T w_bk = -((I - G).dot(v_F - v_G)) / bk_den;
    const Vec2T<T> v_I = v_F + perp<T>(I - F) * w_bk;
    const T w_link = perp<T>(I - G).dot(v_I - v_G) / link_len2;
    // y of v + perp(r) * w is v.y + r.x * w.
    auto& c = d.cg_rate[k];
    c[index(Body::Boom)].y() = (d.cg[index(Body::Boom)] - A).x() * w_boom;
    c[index(Body::BellCrank)].y() = v_E.y() + (d.cg[index(Body::BellCrank)] - E).x() * w_bc;
    c[index(Body::BucketLink)].y() = v_G.y() + (d.cg[index(Body::BucketLink)] - G).x() * w_link;
    c[index(Body::Bucket)].y() = v_F.y() + (d.cg[index(Body::Bucket)] - F).x() * w_bk;
    d.payload_cg_rate[k].y() = v_F.y() + (d.payload_cg - F).x() * w_bk;
  }
}

// Rotation of body b from its reference orientation, rad, counter-clockwise, in (-pi, pi].
template <class T>
T body_angle(const PreparedGeometry<T>& g, const PoseData<T>& d, Body b) {
  using std::atan2;
  const LocalBody<T>* lb = nullptr;
  switch (b) {
    case Body::Frame: return T(0.0);
    case Body::Boom: lb = &g.boom; break;
    case Body::BellCrank: lb = &g.bell_crank; break;
    case Body::BucketLink: lb = &g.bucket_link; break;
    case Body::Bucket: lb = &g.bucket; break;
  }
  const Vec2T<T>& u0 = lb->reference_axis;
  const Vec2T<T>& u = d.axis[index(b)];
  return atan2(cross<T>(u0, u), u0.dot(u));
}

}  // namespace zbar
