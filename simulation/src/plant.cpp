#include "plant.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "zbar/kinematics/statics.hpp"

namespace zbar::simulation::detail {

namespace {

using Jet = ceres::Jet<double, 1>;
using Vec = Eigen::Vector2d;

Vec perp2(const Vec& v) { return Vec(-v.y(), v.x()); }
Vec rot(double c, double s, const Vec& v) { return Vec(c * v.x() - s * v.y(), s * v.x() + c * v.y()); }
Vec rot_t(double c, double s, const Vec& v) { return Vec(c * v.x() + s * v.y(), -s * v.x() + c * v.y()); }

double smoothstep(double u) {
  if (u <= 0.0) return 0.0;
  if (u >= 1.0) return 1.0;
  return u * u * (3.0 - 2.0 * u);
}
// Smooth max(x, 0) with width w (Pa): the relief and check valves' opening.
// Exactly zero below 0, quadratic up to w, then linear (C1).
double smooth_positive(double x, double w) {
  if (x <= 0.0) return 0.0;
  if (x < w) return 0.5 * x * x / w;
  return x - 0.5 * w;
}

// Turbulent orifice flow with a laminar region below dp_tr: q = Cd a sqrt(2/rho) dp / (dp^2 + dp_tr^2)^(1/4).
double orifice(double area, double dp, const HydraulicParameters& h) {
  if (area <= 0.0) return 0.0;
  return h.discharge_coefficient * area * std::sqrt(2.0 / h.oil_density_kg_per_m3) * dp /
         std::pow(dp * dp + h.laminar_transition_Pa * h.laminar_transition_Pa, 0.25);
}

double opt_or(const std::optional<double>& v, double d) { return v ? *v : d; }

// Head-side swept volume of `count` cylinders, mm^3: the size that a function's flow
// defaults scale with. The reference's is computed by the same expression, so that a machine
// with the reference's cylinders gets a ratio of exactly 1 and the reference's values bit
// for bit.
double swept_head_volume(int count, double bore_mm, double stroke_mm) {
  CylinderSpec c;
  c.count = count;
  c.bore_mm = bore_mm;
  c.stroke_mm = stroke_mm;
  return c.count * c.head_area_mm2() * c.stroke_mm;
}

// Default rotational inertia about the CG when the machine file has none: a slender bar
// spanning the body's extent (its farthest bore pair, or twice its CG's distance to a bore,
// whichever is larger): I = m l^2 / 12.
double default_inertia(const Machine& m, zbar::Body b) {
  double span = 0.0;
  std::vector<Vec2> pts;
  for (int i = 0; i < kBoreCount; ++i)
    if (kBoreInfo[i].body == b) pts.push_back(m.bores[i]);
  for (const auto& p : pts)
    for (const auto& q : pts) span = std::max(span, (p - q).norm());
  for (const auto& p : pts) span = std::max(span, 2.0 * (p - m.bodies[index(b)].cg).norm());
  const double l = span * 1e-3;
  return m.bodies[index(b)].mass_kg * l * l / 12.0;
}

}  // namespace

Plant::Plant(const Model& model, const Scenario& scenario, const SimulationOptions& options)
    : model_(model), scenario_(scenario), options_(options), hp_(scenario.plant.hydraulics),
      fp_(scenario.plant.friction), vp_(scenario.plant.vehicle),
      oil_(scenario.plant.hydraulics) {
  const Machine& m = model.machine();
  friction_static_ = !options.ideal && !options.lossless;
  losses_ = !options.lossless;
  payload_kg_ = options.payload_kg;
  payload_inertia_per_kg_ = scenario.plant.payload_inertia_m2_per_kg;

  // Linkage bodies.
  for (zbar::Body b : {zbar::Body::Boom, zbar::Body::BellCrank, zbar::Body::BucketLink, zbar::Body::Bucket}) {
    const auto& mp = m.bodies[index(b)];
    bodies_[index(b)] = {mp.mass_kg, mp.inertia_kgm2 ? *mp.inertia_kgm2 : default_inertia(m, b)};
  }
  double linkage_mass = 0.0;
  for (const auto& b : bodies_) linkage_mass += b.mass;

  // Vehicle, scaled by |A-F| where the scenario does not say.
  const double af = (m.joints[index(Joint::F)] - m.joints[index(Joint::A)]).norm() * 1e-3;
  const Vec A = m.joints[index(Joint::A)] * 1e-3;
  chassis_mass_ = opt_or(vp_.chassis_mass_kg, vp_.operating_weight_per_payload * m.full_scale_payload_kg - linkage_mass);
  const double wheelbase = opt_or(vp_.wheelbase_m, 1.15 * af);
  tyre_radius_ = opt_or(vp_.tyre_radius_m, 0.28 * af);
  front_axle_ = Vec(opt_or(vp_.front_axle_x_m, A.x() + tyre_radius_), opt_or(vp_.front_axle_y_m, A.y() - 0.55 * af));
  rear_axle_ = front_axle_ - Vec(wheelbase, 0.0);
  // The linkage at the machine's reference pose (its file's coordinates), for the rating rule.
  PoseData<double> ref;
  {
    const Vec2 B0 = m.joints[index(Joint::B)], D0 = m.joints[index(Joint::D)];
    const Vec2 C0 = m.joints[index(Joint::C)], H0 = m.joints[index(Joint::H)];
    if (solve_pose(model.geometry(), (D0 - B0).norm(), (H0 - C0).norm(), ref) != PoseStatus::Ok)
      throw std::invalid_argument("the machine's reference pose does not assemble");
  }
  double chassis_x;
  if (vp_.chassis_cg_x_m) {
    chassis_x = *vp_.chassis_cg_x_m;
  } else {
    // Moments about the front tyres' contact (frame level: the contact is under the axle).
    const double xf = front_axle_.x();
    double linkage_moment = 0.0;  // kg m, forward positive
    for (zbar::Body b : {zbar::Body::Boom, zbar::Body::BellCrank, zbar::Body::BucketLink, zbar::Body::Bucket})
      linkage_moment += bodies_[index(b)].mass * (ref.cg[index(b)].x() * 1e-3 - xf);
    const double payload_lever = ref.payload_cg.x() * 1e-3 - xf;
    const double need = linkage_moment + vp_.static_tipping_load_per_payload * m.full_scale_payload_kg * payload_lever;
    chassis_x = xf - need / chassis_mass_;
    // The chassis CG itself may lie behind the rear axle (a large loader's counterweight
    // puts it there: 980-class machines carry their chassis CG about at the rear axle); what
    // a machine cannot have is an empty machine that does not stand on both axles. So the
    // test is the whole empty machine's CG, linkage at the reference pose, between the axles.
    // (Until 2026-12 the chassis CG alone had to lie inside the wheelbase, which zbar-15t
    // met at 0.95 of it and a 30-t machine file with heavier bodies missed.)
    const double empty_x = (chassis_mass_ * chassis_x + linkage_moment + linkage_mass * xf) / (chassis_mass_ + linkage_mass);
    if (!(payload_lever > 0.0) || !(empty_x > rear_axle_.x()) || !(chassis_x < xf)) {
      std::ostringstream os;
      os << "vehicle.static_tipping_load_per_payload: value " << vp_.static_tipping_load_per_payload
         << ": the chassis (" << chassis_mass_ << " kg) would need its CG " << (xf - chassis_x) * 1e3
         << " mm behind the front axle, which puts the empty machine's CG " << (xf - empty_x) * 1e3
         << " mm behind it, outside the wheelbase of " << wheelbase * 1e3
         << " mm; give vehicle.chassis_cg_x_mm, chassis_mass_kg or wheelbase_mm";
      throw std::invalid_argument(os.str());
    }
  }
  chassis_cg_ = Vec(chassis_x, opt_or(vp_.chassis_cg_y_m, front_axle_.y() + 0.15 * af));
  static_tipping_reference_kg_ = static_tipping_load_kg(ref);
  chassis_inertia_ = opt_or(vp_.chassis_pitch_inertia_kgm2,
                            chassis_mass_ * (wheelbase * wheelbase + 0.5625 * wheelbase * wheelbase) / 12.0);
  const Vec B = m.joints[index(Joint::B)] * 1e-3;
  accel_pos_ = Vec(opt_or(vp_.accelerometer_x_m, 0.5 * (A.x() + B.x())), opt_or(vp_.accelerometer_y_m, 0.5 * (A.y() + B.y())));

  // Sizes the defaults scale with (parameters.hpp, kReferenceSizing): the tyres with the
  // operating weight; the pump with the boom's head-side swept volume and each function's
  // spool with its own (all its cylinders); the hoses, given per cylinder line, with one
  // cylinder's; the seals with the bore.
  const ReferenceSizing& rs = kReferenceSizing;
  // (The operating weight as the default chassis mass was derived from it, so that the
  // reference's ratio is exactly 1 rather than a rounding of chassis + linkage.)
  const double operating_weight = vp_.chassis_mass_kg ? chassis_mass_ + linkage_mass
                                                      : vp_.operating_weight_per_payload * m.full_scale_payload_kg;
  const double weight_ratio = operating_weight / (rs.operating_weight_per_payload * rs.full_scale_payload_kg);
  tyre_kz_ = opt_or(vp_.tyre_vertical_stiffness_N_per_m, rs.tyre_vertical_stiffness_N_per_m * weight_ratio);
  tyre_cz_ = opt_or(vp_.tyre_vertical_damping_Ns_per_m, rs.tyre_vertical_damping_Ns_per_m * weight_ratio);
  tyre_kx_ = opt_or(vp_.tyre_longitudinal_stiffness_N_per_m, rs.tyre_longitudinal_stiffness_N_per_m * weight_ratio);
  tyre_cx_ = opt_or(vp_.tyre_longitudinal_damping_Ns_per_m, rs.tyre_longitudinal_damping_Ns_per_m * weight_ratio);
  const CylinderSpec& bc = m.boom_cylinder;
  const CylinderSpec& kc = m.bucket_cylinder;
  const double function_ratio[2] = {
      swept_head_volume(bc.count, bc.bore_mm, bc.stroke_mm) / swept_head_volume(rs.boom_count, rs.boom_bore_mm, rs.boom_stroke_mm),
      swept_head_volume(kc.count, kc.bore_mm, kc.stroke_mm) /
          swept_head_volume(rs.bucket_count, rs.bucket_bore_mm, rs.bucket_stroke_mm)};
  const double line_ratio[2] = {
      swept_head_volume(1, bc.bore_mm, bc.stroke_mm) / swept_head_volume(1, rs.boom_bore_mm, rs.boom_stroke_mm),
      swept_head_volume(1, kc.bore_mm, kc.stroke_mm) / swept_head_volume(1, rs.bucket_bore_mm, rs.bucket_stroke_mm)};
  pump_displacement_ = opt_or(hp_.pump_displacement_m3_per_rev, rs.pump_displacement_m3_per_rev * function_ratio[0]);
  // Seals by the bore (their circumference) over the reference function's.
  const double bore_ratio[2] = {bc.bore_mm / rs.boom_bore_mm, kc.bore_mm / rs.bucket_bore_mm};
  for (int k = 0; k < 2; ++k) {
    seal_coulomb_[k] = opt_or(fp_.seal_coulomb_N, rs.seal_coulomb_N * bore_ratio[k]);
    seal_viscous_[k] = opt_or(fp_.seal_viscous_Ns_per_m, rs.seal_viscous_Ns_per_m * bore_ratio[k]);
    seal_viscous_per_MPa_[k] = opt_or(fp_.seal_viscous_per_MPa_Ns_per_m, rs.seal_viscous_per_MPa_Ns_per_m * bore_ratio[k]);
  }
  for (int k = 0; k < 2; ++k) spool_area_[k] = opt_or(hp_.spool_area_m2, rs.spool_area_m2 * function_ratio[k]);

  // Cylinders.
  const CylinderSpec* specs[2] = {&m.boom_cylinder, &m.bucket_cylinder};
  const double head_hose[2] = {opt_or(hp_.boom_head_hose_L, rs.boom_head_hose_L * line_ratio[0]),
                               opt_or(hp_.bucket_head_hose_L, rs.bucket_head_hose_L * line_ratio[1])};
  const double rod_hose[2] = {opt_or(hp_.boom_rod_hose_L, rs.boom_rod_hose_L * line_ratio[0]),
                              opt_or(hp_.bucket_rod_hose_L, rs.bucket_rod_hose_L * line_ratio[1])};
  for (int k = 0; k < 2; ++k) {
    const CylinderSpec& c = *specs[k];
    CylinderSide& s = cyl_[k];
    s.count = c.count;
    s.head_area_one = c.head_area_mm2() * 1e-6;
    s.rod_area_one = c.rod_side_area_mm2() * 1e-6;
    s.head_area = s.count * s.head_area_one;
    s.rod_area = s.count * s.rod_area_one;
    s.retracted = c.retracted_mm * 1e-3;
    s.stroke = c.stroke_mm * 1e-3;
    s.head_hose = s.count * head_hose[k] * 1e-3;
    s.rod_hose = s.count * rod_hose[k] * 1e-3;
    s.port_relief = hp_.port_relief_factor * c.relief_MPa * 1e6 + hp_.atmosphere_Pa;
  }
  const double boom_rod_r = 0.5e-3 * m.boom_cylinder.rod_mm, bucket_rod_r = 0.5e-3 * m.bucket_cylinder.rod_mm;
  for (int j = 0; j < kJointCount; ++j) {
    double d = boom_rod_r;
    if (j == index(Joint::C) || j == index(Joint::H)) d = bucket_rod_r;
    pin_radius_[j] = opt_or(fp_.pin_radius_m[j], d);
  }

  viscosity_ = walther_viscosity_mm2_per_s(fp_.viscosity_40C_mm2_per_s, fp_.viscosity_100C_mm2_per_s,
                                           options.oil_temperature_C);
  viscosity_ratio_ = viscosity_ / fp_.viscosity_40C_mm2_per_s;

  // Jet geometry (value parts only) for the time derivatives of the rates.
  BoreArray<Jet> jb;
  for (int b = 0; b < kBoreCount; ++b) jb[b] = Vec2T<Jet>(Jet(m.bores[b].x()), Jet(m.bores[b].y()));
  jet_geometry_ = prepare<Jet>(jb, m, model.branches());

  // Speed profile: per segment, the reference speed ramps from the previous segment's end
  // value to the target at the acceleration or braking limit.
  double t = 0.0, v = 0.0, xr = 0.0, x_min = 0.0, x_max = 0.0;
  for (const Segment& seg : scenario_.segments) {
    segment_start_.push_back(t);
    segment_v0_.push_back(v);
    segment_x0_.push_back(xr);
    const double dv = seg.speed_mps - v;
    const bool speeding_up = std::abs(seg.speed_mps) > std::abs(v) && seg.speed_mps * v >= 0.0;
    const double rate = speeding_up ? vp_.acceleration_mps2 : vp_.braking_mps2;
    const double t_ramp = std::min(seg.duration_s, std::abs(dv) / rate);
    const double v_end = v + std::copysign(rate * t_ramp, dv);
    xr += 0.5 * (v + v_end) * t_ramp + v_end * (seg.duration_s - t_ramp);
    // Extremes: the ramp is monotone, so the ends and a turning point bound the path.
    x_min = std::min(x_min, xr);
    x_max = std::max(x_max, xr);
    v = v_end;
    t += seg.duration_s;
  }
  // The profile starts 5 m behind the rear axle and ends 10 m past the front one.
  road_ = Road(scenario_.road, x_min + rear_axle_.x() - 10.0, x_max + front_axle_.x() + 10.0, vp_.contact_length_m,
               options.seed);
}

double Plant::static_tipping_load_kg(const PoseData<double>& d) const {
  const double xf = front_axle_.x();
  double restoring = chassis_mass_ * (xf - chassis_cg_.x());
  for (zbar::Body b : {zbar::Body::Boom, zbar::Body::BellCrank, zbar::Body::BucketLink, zbar::Body::Bucket})
    restoring -= bodies_[index(b)].mass * (d.cg[index(b)].x() * 1e-3 - xf);
  const double lever = d.payload_cg.x() * 1e-3 - xf;
  if (!(lever > 1e-6)) return std::numeric_limits<double>::infinity();  // the load is behind the tyres
  return std::max(0.0, restoring / lever);
}

double Plant::static_tipping_load_at_kg(double boom_m, double bucket_m) const {
  PoseData<double> d;
  if (solve_pose(model_.geometry(), boom_m * 1e3, bucket_m * 1e3, d) != PoseStatus::Ok)
    return std::numeric_limits<double>::infinity();
  return static_tipping_load_kg(d);
}

double Plant::total_mass() const {
  double s = chassis_mass_ + payload_kg_;
  for (const auto& b : bodies_) s += b.mass;
  return s;
}

void Plant::ground_reference(double t, double& x_ref, double& v_ref) const {
  const auto& segs = scenario_.segments;
  int i = static_cast<int>(std::upper_bound(segment_start_.begin(), segment_start_.end(), t) - segment_start_.begin()) - 1;
  if (i < 0) i = 0;
  const Segment& seg = segs[i];
  const double tau = std::max(0.0, t - segment_start_[i]);
  const double v0 = segment_v0_[i];
  const double dv = seg.speed_mps - v0;
  const bool speeding_up = std::abs(seg.speed_mps) > std::abs(v0) && seg.speed_mps * v0 >= 0.0;
  const double rate = speeding_up ? vp_.acceleration_mps2 : vp_.braking_mps2;
  const double t_ramp = std::abs(dv) / rate;
  const double a = std::copysign(rate, dv);
  if (tau < t_ramp) {
    v_ref = v0 + a * tau;
    x_ref = segment_x0_[i] + v0 * tau + 0.5 * a * tau * tau;
  } else {
    const double v_end = v0 + a * t_ramp;
    v_ref = v_end;
    x_ref = segment_x0_[i] + v0 * t_ramp + 0.5 * a * t_ramp * t_ramp + v_end * (tau - t_ramp);
  }
}

double Plant::position_pct(int k, double length_m) const {
  const CylinderSpec& c = k == 0 ? model_.boom_cylinder() : model_.bucket_cylinder();
  const double offset = k == 0 ? model_.machine().sensors.boom_stroke_offset_mm : model_.machine().sensors.bucket_stroke_offset_mm;
  return 100.0 * (length_m * 1e3 - c.retracted_mm - offset) / c.stroke_mm;
}

double Plant::segment_lever(const Segment& s, int k, double pos_pct) const {
  const CylinderCommand& c = k == 0 ? s.boom : s.bucket;
  if (!c.target_pct) return c.lever;
  const double band = 100.0 * hp_.target_band_fraction;
  const double e = (*c.target_pct - pos_pct) / band;
  return std::abs(c.lever) * std::clamp(e, -1.0, 1.0);
}

double Plant::lever(int k, double t, double pos_pct) const {
  int i = static_cast<int>(std::upper_bound(segment_start_.begin(), segment_start_.end(), t) - segment_start_.begin()) - 1;
  if (i < 0) i = 0;
  const double now = segment_lever(scenario_.segments[i], k, pos_pct);
  if (i == 0) return now;
  const double s = smoothstep((t - segment_start_[i]) / hp_.lever_ramp_s);
  if (s >= 1.0) return now;
  return (1.0 - s) * segment_lever(scenario_.segments[i - 1], k, pos_pct) + s * now;
}

State Plant::initial_state() {
  const Machine& m = model_.machine();
  State x{};
  const double off[2] = {m.sensors.boom_stroke_offset_mm, m.sensors.bucket_stroke_offset_mm};
  const CylinderSpec* specs[2] = {&m.boom_cylinder, &m.bucket_cylinder};
  const double pct[2] = {scenario_.start_boom_pct, scenario_.start_bucket_pct};
  double L_mm[2];
  for (int k = 0; k < 2; ++k) L_mm[k] = specs[k]->retracted_mm + specs[k]->stroke_mm * pct[k] / 100.0 + off[k];
  PoseData<double> d;
  if (solve_pose(model_.geometry(), L_mm[0], L_mm[1], d) != PoseStatus::Ok) {
    std::ostringstream os;
    os << "at t = 0.000 s the start pose boom_cyl_mm=" << L_mm[0] << ", bucket_cyl_mm=" << L_mm[1]
       << " does not assemble";
    throw PoseFailure(0.0, os.str());
  }
  solve_rates(model_.geometry(), L_mm[0], L_mm[1], d);
  const CylinderForces<double> f = cylinder_forces(m, d, payload_kg_);
  const double forces[2] = {f.boom_N, f.bucket_N};
  const double pt = hp_.tank_Pa + hp_.atmosphere_Pa;
  for (int k = 0; k < 2; ++k) {
    const CylinderSide& s = cyl_[k];
    x[kLboom + k] = L_mm[k] * 1e-3;
    // Gauge force balance F = ph_g Ah - pr_g Ar with the unloaded side at tank pressure.
    double ph_g = hp_.tank_Pa, pr_g = hp_.tank_Pa;
    const double need = forces[k];
    if (need + pr_g * s.rod_area >= ph_g * s.head_area) ph_g = (need + pr_g * s.rod_area) / s.head_area;
    else pr_g = (ph_g * s.head_area - need) / s.rod_area;
    x[kPboomHead + 2 * k] = (ph_g + hp_.atmosphere_Pa) * 1e-6;
    x[kPboomRod + 2 * k] = (pr_g + hp_.atmosphere_Pa) * 1e-6;
  }
  x[kPpump] = (pt + hp_.load_sense_margin_Pa + 0.5 * hp_.pump_regulation_band_Pa) * 1e-6;  // standby
  // Level frame: axle loads from the moment balance of every mass, tyres' free radii so
  // that each carries its load at the nominal loaded radius.
  double W = chassis_mass_, Mx = chassis_mass_ * chassis_cg_.x();
  for (zbar::Body b : {zbar::Body::Boom, zbar::Body::BellCrank, zbar::Body::BucketLink, zbar::Body::Bucket}) {
    W += bodies_[index(b)].mass;
    Mx += bodies_[index(b)].mass * d.cg[index(b)].x() * 1e-3;
  }
  W += payload_kg_;
  Mx += payload_kg_ * d.payload_cg.x() * 1e-3;
  const double xbar = Mx / W;
  const double Nf = W * kStandardGravity * (xbar - rear_axle_.x()) / (front_axle_.x() - rear_axle_.x());
  const double Nr = W * kStandardGravity - Nf;
  const double k = tyre_kz_;
  x[kZ] = tyre_radius_ - front_axle_.y();
  free_radius_front_ = tyre_radius_ + Nf / k - road_.height(front_axle_.x());
  free_radius_rear_ = x[kZ] + rear_axle_.y() - road_.height(rear_axle_.x()) + Nr / k;
  return x;
}

void Plant::rhs(const State& x, State& dxdt, double t, Outputs* out) const {
  ++rhs_count_;
  const Machine& m = model_.machine();
  const double th = x[kTheta], c = std::cos(th), s = std::sin(th), w = x[kOmega];
  const Vec R(x[kX], x[kZ]);
  const Vec Rd(x[kVX], x[kVZ]);
  const double Lmm[2] = {x[kLboom] * 1e3, x[kLbucket] * 1e3};
  const double qd[2] = {x[kVboom], x[kVbucket]};

  using Mat5 = Eigen::Matrix<double, 5, 5>;
  using Vec5 = Eigen::Matrix<double, 5, 1>;
  using Row = Eigen::Matrix<double, 2, 5>;
  const Vec g_world(0.0, -kStandardGravity);
  const std::array<double, 7> key{th, x[kLboom], x[kLbucket], w, qd[0], qd[1], payload_kg_};
  if (!cache_.valid || cache_.key != key) {
    cache_.valid = false;
    PoseData<double>& d = cache_.pose;
    Mat5& M = cache_.M;
    Vec5& Q = cache_.Q;
    const PoseStatus st = solve_pose(model_.geometry(), Lmm[0], Lmm[1], d);
    if (st != PoseStatus::Ok) {
      std::ostringstream os;
      os.setf(std::ios::fixed);
      os.precision(3);
      os << "at t = " << t << " s the linkage does not assemble (boom_cyl_mm=" << Lmm[0] << ", bucket_cyl_mm=" << Lmm[1]
         << "): " << describe(st);
      throw PoseFailure(t, os.str());
    }
    solve_rates(model_.geometry(), Lmm[0], Lmm[1], d);
    // Time derivatives of the rates along the motion: pose in duals L = L0 + eps * Ldot (mm/s).
    PoseData<Jet> dj;
    Jet Lj0(Lmm[0]), Lj1(Lmm[1]);
    Lj0.v[0] = qd[0] * 1e3;
    Lj1.v[0] = qd[1] * 1e3;
    solve_pose(jet_geometry_, Lj0, Lj1, dj);
    solve_rates(jet_geometry_, Lj0, Lj1, dj);

    // Generalised coordinates Q = (X, Z, theta, L1, L2).
    M.setZero();
    Q.setZero();  // generalised forces minus velocity-product terms

    auto add_body = [&](double mass, double inertia, const Vec& p, const Vec& J0, const Vec& J1, const Vec& Jdot_qd,
                        double w0, double w1, double wdot_qd) {
      Row G;
      const Vec rp = rot(c, s, perp2(p));
      const Vec r0 = rot(c, s, J0), r1 = rot(c, s, J1);
      G << 1, 0, rp.x(), r0.x(), r1.x(), 0, 1, rp.y(), r0.y(), r1.y();
      Vec5 gam;
      gam << 0, 0, 1, w0, w1;
      const Vec Jqd = J0 * qd[0] + J1 * qd[1];
      const Vec bias = rot(c, s, -w * w * p + 2.0 * w * perp2(Jqd) + Jdot_qd);
      M.noalias() += mass * G.transpose() * G + inertia * gam * gam.transpose();
      Q.noalias() += G.transpose() * (mass * (g_world - bias)) - inertia * gam * wdot_qd;
    };
    // Linkage bodies (+ payload riding in the bucket).
    for (zbar::Body b : {zbar::Body::Boom, zbar::Body::BellCrank, zbar::Body::BucketLink, zbar::Body::Bucket}) {
      const int i = index(b);
      const Vec p = d.cg[i] * 1e-3;
      const Vec Jdq(dj.cg_rate[0][i].x().v[0] * qd[0] + dj.cg_rate[1][i].x().v[0] * qd[1],
                    dj.cg_rate[0][i].y().v[0] * qd[0] + dj.cg_rate[1][i].y().v[0] * qd[1]);  // m/s^2
      const double wdq = (dj.angular_rate[0][i].v[0] * qd[0] + dj.angular_rate[1][i].v[0] * qd[1]) * 1e3;
      add_body(bodies_[i].mass, bodies_[i].inertia, p, d.cg_rate[0][i], d.cg_rate[1][i], Jdq, d.angular_rate[0][i] * 1e3,
               d.angular_rate[1][i] * 1e3, wdq);
    }
    {
      const int i = index(zbar::Body::Bucket);
      const Vec p = d.payload_cg * 1e-3;
      const Vec Jdq(dj.payload_cg_rate[0].x().v[0] * qd[0] + dj.payload_cg_rate[1].x().v[0] * qd[1],
                    dj.payload_cg_rate[0].y().v[0] * qd[0] + dj.payload_cg_rate[1].y().v[0] * qd[1]);
      const double wdq = (dj.angular_rate[0][i].v[0] * qd[0] + dj.angular_rate[1][i].v[0] * qd[1]) * 1e3;
      add_body(payload_kg_, payload_kg_ * payload_inertia_per_kg_, p, d.payload_cg_rate[0], d.payload_cg_rate[1], Jdq,
               d.angular_rate[0][i] * 1e3, d.angular_rate[1][i] * 1e3, wdq);
    }
    add_body(chassis_mass_, chassis_inertia_, chassis_cg_, Vec::Zero(), Vec::Zero(), Vec::Zero(), 0, 0, 0);


    cache_.key = key;
    cache_.valid = true;
  }
  const PoseData<double>& d = cache_.pose;
  const Mat5& M = cache_.M;
  Vec5 Q = cache_.Q;

  // Tyres: vertical spring-damper at each axle (no pull), traction at the contact patches.
  auto point_rows = [&](const Vec& pm) {
    Row G;
    const Vec rp = rot(c, s, perp2(pm));
    G << 1, 0, rp.x(), 0, 0, 0, 1, rp.y(), 0, 0;
    return G;
  };
  const double kz = tyre_kz_;
  const double cz = losses_ ? tyre_cz_ : 0.0;
  const Vec axles[2] = {front_axle_, rear_axle_};
  const double free_r[2] = {free_radius_front_, free_radius_rear_};
  double Fz[2], defl[2];
  for (int a = 0; a < 2; ++a) {
    const Vec P = R + rot(c, s, axles[a]);
    const Vec Pd = Rd + w * rot(c, s, perp2(axles[a]));
    double slope;
    const double h = road_.eval(P.x(), slope);
    defl[a] = h + free_r[a] - P.y();
    const double ddefl = slope * Pd.x() - Pd.y();
    Fz[a] = defl[a] > 0.0 ? std::max(0.0, kz * defl[a] + cz * ddefl) : 0.0;
    Q.noalias() += point_rows(axles[a]).transpose() * Vec(0.0, Fz[a]);
  }
  // Traction: each axle's tyres are a longitudinal spring-damper between the wheel (driven
  // at the reference speed) and the contact patch, a point of the frame one loaded radius
  // under the axle; the spring acts on that point's own displacement, so it is conservative.
  double x_ref, v_ref;
  ground_reference(t, x_ref, v_ref);
  {
    const double kx = 0.5 * tyre_kx_;
    const double cx = losses_ ? 0.5 * tyre_cx_ : 0.0;
    for (int a = 0; a < 2; ++a) {
      const Vec contact = axles[a] - Vec(0.0, tyre_radius_);
      const Vec P = R + rot(c, s, contact);
      const Vec Pd = Rd + w * rot(c, s, perp2(contact));
      const double raw = kx * (x_ref + contact.x() - P.x()) + cx * (v_ref - Pd.x());
      // Traction saturates at the axle's load times the traction coefficient.
      const double limit = vp_.traction_coefficient * Fz[a];
      const double Fx = !losses_ ? raw : (limit > 1.0 ? limit * std::tanh(raw / limit) : 0.0);
      Q.noalias() += point_rows(contact).transpose() * Vec(Fx, 0.0);
    }
  }

  // Hydraulics.
  const double p_atm = hp_.atmosphere_Pa, pt = hp_.tank_Pa + p_atm;
  const double floor_Pa = 1e3;  // guards the air law against trial states; real pressures stay far above
  double P[5];
  for (int i = 0; i < 5; ++i) P[i] = std::max(floor_Pa, x[kPboomHead + i] * 1e6);
  const double ps = P[4];
  double q_supply = 0.0, p_ls = pt;
  double cyl_force[2];
  bool cushion = false;
  double hyd_force[2];
  for (int k = 0; k < 2; ++k) {
    const CylinderSide& cs = cyl_[k];
    const double ph = P[2 * k], pr = P[2 * k + 1];
    const double L = x[kLboom + k], v = qd[k];
    const double stroke_pos = L - cs.retracted;
    const double dead = hp_.dead_length_m;
    const double Vh = cs.head_area * std::max(0.05 * dead, dead + stroke_pos);
    const double Vr = cs.rod_area * std::max(0.05 * dead, dead + cs.stroke - stroke_pos);
    const double u = losses_ ? lever(k, t, position_pct(k, L)) : 0.0;
    const double open = spool_area_[k] * smoothstep((std::abs(u) - hp_.spool_overlap) / (1.0 - hp_.spool_overlap) * 4.0) *
                        std::clamp((std::abs(u) - hp_.spool_overlap) / (1.0 - hp_.spool_overlap), 0.0, 1.0);
    double qh = 0.0, qr = 0.0;
    if (u > 0.0) {
      qh = orifice(open, ps - ph, hp_);
      qr = -orifice(open, pr - pt, hp_);
      q_supply += qh;
      p_ls = std::max(p_ls, pt + smoothstep(open / (0.05 * spool_area_[k])) * (ph - pt));
    } else if (u < 0.0) {
      qr = orifice(open, ps - pr, hp_);
      qh = -orifice(open, ph - pt, hp_);
      q_supply += qr;
      p_ls = std::max(p_ls, pt + smoothstep(open / (0.05 * spool_area_[k])) * (pr - pt));
    }
    if (losses_) {
      const double w_valve = 0.05e6;
      qh += -hp_.relief_gain_m3_per_s_Pa * smooth_positive(ph - cs.port_relief, w_valve) +
            hp_.anticavitation_gain_m3_per_s_Pa * smooth_positive(pt - ph, w_valve);
      qr += -hp_.relief_gain_m3_per_s_Pa * smooth_positive(pr - cs.port_relief, w_valve) +
            hp_.anticavitation_gain_m3_per_s_Pa * smooth_positive(pt - pr, w_valve);
    }
    // Capacitance of chamber + hose: trapped oil mass m v(p) = V_chamber + V_hose(p).
    const double Vhose_h = cs.head_hose * (1.0 + (ph - p_atm) / hp_.hose_bulk_modulus_Pa);
    const double Vhose_r = cs.rod_hose * (1.0 + (pr - p_atm) / hp_.hose_bulk_modulus_Pa);
    const double Ch = (Vh + Vhose_h) * oil_.compressibility(ph) + cs.head_hose / hp_.hose_bulk_modulus_Pa;
    const double Cr = (Vr + Vhose_r) * oil_.compressibility(pr) + cs.rod_hose / hp_.hose_bulk_modulus_Pa;
    dxdt[kPboomHead + 2 * k] = (qh - cs.head_area * v) / Ch * 1e-6;
    dxdt[kPboomRod + 2 * k] = (qr + cs.rod_area * v) / Cr * 1e-6;

    // Forces along the cylinder (+ extends).
    double F = ph * cs.head_area - pr * cs.rod_area - p_atm * (cs.head_area - cs.rod_area);
    hyd_force[k] = F;
    // Seal friction.
    const double phg = std::abs(ph - p_atm), prg = std::abs(pr - p_atm);
    if (losses_) {
      const double pressure_force = phg * cs.head_area_one + prg * cs.rod_area_one;
      double coulomb = 0.0, stat = 0.0;
      if (friction_static_) {
        coulomb = cs.count * (seal_coulomb_[k] + fp_.seal_coulomb_per_force * pressure_force);
        stat = fp_.seal_static_ratio * coulomb;
      }
      const double vs = fp_.stribeck_velocity_mps;
      const double viscous = cs.count * (seal_viscous_[k] + seal_viscous_per_MPa_[k] * (phg + prg) * 1e-6) *
                             viscosity_ratio_;
      F -= std::tanh(v / fp_.smoothing_velocity_mps) * (coulomb + (stat - coulomb) * std::exp(-(v / vs) * (v / vs))) +
           viscous * v;
      // Cushions: the last cushion_length throttles the outflow of the emptying chamber.
      const double lc = hp_.cushion_length_m;
      if (stroke_pos < lc && v < 0.0) {
        const double e = (lc - std::max(stroke_pos, 0.0)) / lc;
        F -= hp_.cushion_damping_Ns_per_m * e * e * v;
        cushion = true;
      } else if (cs.stroke - stroke_pos < lc && v > 0.0) {
        const double e = (lc - std::max(cs.stroke - stroke_pos, 0.0)) / lc;
        F -= hp_.cushion_damping_Ns_per_m * e * e * v;
        cushion = true;
      }
    }
    // The stops themselves.
    const double cd = losses_ ? hp_.stop_damping_Ns_per_m : 0.0;
    if (stroke_pos < 0.0) F += std::max(0.0, -hp_.stop_stiffness_N_per_m * stroke_pos - cd * v), cushion = true;
    if (stroke_pos > cs.stroke)
      F -= std::max(0.0, hp_.stop_stiffness_N_per_m * (stroke_pos - cs.stroke) + cd * v), cushion = true;
    cyl_force[k] = F;
  }
  Q(3) += cyl_force[0];
  Q(4) += cyl_force[1];

  // Pin friction: each pin's force from the quasi-static force flow through the linkage
  // (the cylinders' present hydraulic forces, the bodies' and payload's weights in the
  // frame's specific-force field; the links' inertia left out), times mu and the pin radius,
  // against the joint's relative rotation.
  if (losses_ && friction_static_) {
    const auto& Jt = d.joints;
    auto P2 = [&](Joint j) { return Jt[index(j)]; };
    const Vec gm = rot_t(c, s, g_world);  // gravity in machine axes
    const Vec u_BD = (P2(Joint::D) - P2(Joint::B)).normalized();
    const Vec u_CH = (P2(Joint::H) - P2(Joint::C)).normalized();
    const Vec u_IG = (P2(Joint::G) - P2(Joint::I)).normalized();
    const Vec F_D = hyd_force[0] * u_BD;  // on the boom at D
    const Vec F_H = hyd_force[1] * u_CH;  // on the bell crank at H
    const Vec W_bc = bodies_[index(zbar::Body::BellCrank)].mass * gm;
    const double arm_G = cross<double>(P2(Joint::G) - P2(Joint::E), u_IG) * 1e-3;
    double fL = 0.0;  // link force on the bell crank at G, along u_IG
    if (std::abs(arm_G) > 1e-6)
      fL = -(cross<double>(P2(Joint::H) - P2(Joint::E), F_H) * 1e-3 +
             cross<double>(d.cg[index(zbar::Body::BellCrank)] - P2(Joint::E), W_bc) * 1e-3) / arm_G;
    const Vec F_E = -(F_H + fL * u_IG + W_bc);  // on the bell crank from the boom
    const Vec W_bk = (bodies_[index(zbar::Body::Bucket)].mass + payload_kg_) * gm;
    const Vec F_F = -(-fL * u_IG + W_bk);  // on the bucket from the boom
    const Vec W_boom = bodies_[index(zbar::Body::Boom)].mass * gm;
    const Vec F_A = -(F_D - F_E - F_F + W_boom);  // on the boom from the frame
    std::array<double, kJointCount> force{};
    force[index(Joint::A)] = F_A.norm();
    force[index(Joint::B)] = force[index(Joint::D)] = std::abs(hyd_force[0]) / cyl_[0].count;
    force[index(Joint::C)] = force[index(Joint::H)] = std::abs(hyd_force[1]) / cyl_[1].count;
    force[index(Joint::E)] = F_E.norm();
    force[index(Joint::F)] = F_F.norm();
    force[index(Joint::G)] = force[index(Joint::I)] = std::abs(fL);
    // Relative rotation rates per unit cylinder velocity (rad/m), columns boom, bucket.
    std::array<Vec, kJointCount> r{};
    const auto& ar = d.angular_rate;
    auto body_w = [&](zbar::Body b) -> Vec { return Vec(ar[0][index(b)], ar[1][index(b)]) * 1e3; };
    const double lBD = (P2(Joint::D) - P2(Joint::B)).norm(), lCH = (P2(Joint::H) - P2(Joint::C)).norm();
    const Vec w_bcyl(cross<double>(u_BD, d.joint_rate[0][index(Joint::D)]) / lBD * 1e3,
                     cross<double>(u_BD, d.joint_rate[1][index(Joint::D)]) / lBD * 1e3);
    const Vec w_kcyl(cross<double>(u_CH, d.joint_rate[0][index(Joint::H)]) / lCH * 1e3,
                     cross<double>(u_CH, d.joint_rate[1][index(Joint::H)]) / lCH * 1e3);
    const Vec w_boom = body_w(zbar::Body::Boom), w_bc = body_w(zbar::Body::BellCrank);
    const Vec w_link = body_w(zbar::Body::BucketLink), w_bk = body_w(zbar::Body::Bucket);
    r[index(Joint::A)] = w_boom;
    r[index(Joint::B)] = w_bcyl;
    r[index(Joint::D)] = w_bcyl - w_boom;
    r[index(Joint::C)] = w_kcyl;
    r[index(Joint::H)] = w_kcyl - w_bc;
    r[index(Joint::E)] = w_bc - w_boom;
    r[index(Joint::F)] = w_bk - w_boom;
    r[index(Joint::G)] = w_link - w_bc;
    r[index(Joint::I)] = w_link - w_bk;
    const double pins_per_joint[kJointCount] = {2, cyl_[0].count, cyl_[1].count, cyl_[0].count, 2, 2, 1, 1, 1};
    // The smoothing rate: the seal smoothing velocity over a 1 m lever.
    const double w_eps = fp_.smoothing_velocity_mps / 1.0;
    for (int j = 0; j < kJointCount; ++j) {
      const double omega = r[j].x() * qd[0] + r[j].y() * qd[1];
      // Two pins share the force at A, E, F (both sides of the boom); one pin per cylinder at B, C, D, H.
      const double per_pin_force = (j == index(Joint::A) || j == index(Joint::E) || j == index(Joint::F))
                                       ? force[j] / 2.0 : force[j];
      const double torque = pins_per_joint[j] * fp_.pin_friction_coefficient * pin_radius_[j] * per_pin_force *
                            std::tanh(omega / w_eps);
      Q(3) -= torque * r[j].x();
      Q(4) -= torque * r[j].y();
    }
  }

  // Pump: load-sensing displacement as a static function of the pressure error, cut off at relief.
  {
    double rpm = 0.0;
    int i = static_cast<int>(std::upper_bound(segment_start_.begin(), segment_start_.end(), t) - segment_start_.begin()) - 1;
    rpm = scenario_.segments[std::max(i, 0)].engine_rpm;
    const double qmax = pump_displacement_ * rpm / 60.0;
    const double band = hp_.pump_regulation_band_Pa;
    const double cutoff = m.boom_cylinder.relief_MPa * 1e6 + p_atm;
    const double q_pump = qmax * std::clamp(0.5 + (p_ls + hp_.load_sense_margin_Pa - ps) / band, 0.0, 1.0) *
                          std::clamp(0.5 + (cutoff - ps) / band, 0.0, 1.0);
    const double Cs = hp_.pump_line_L * 1e-3 * oil_.compressibility(ps);
    dxdt[kPpump] = losses_ ? (q_pump - q_supply) / Cs * 1e-6 : 0.0;
  }

  // Accelerations.
  const Vec5 acc = M.ldlt().solve(Q);
  for (int i = 0; i < 5; ++i) {
    dxdt[i] = x[kVX + i];
    dxdt[kVX + i] = acc(i);
  }
  if (out) {
    // Specific force at the accelerometer (a point of the frame), machine axes.
    const Vec Pdd = Vec(acc(0), acc(1)) + rot(c, s, acc(2) * perp2(accel_pos_) - w * w * accel_pos_);
    out->specific_force_machine = rot_t(c, s, Pdd - g_world);
    out->speed_mps = x[kVX];
    out->pitch_rad = th;
    out->in_cushion = cushion;
    out->boom_force_N = hyd_force[0];
    out->front_axle_load_N = Fz[0];
    out->rear_axle_load_N = Fz[1];
  }
}

double Plant::energy(const State& x, double t) const {
  const double th = x[kTheta], c = std::cos(th), s = std::sin(th);
  const double Lmm[2] = {x[kLboom] * 1e3, x[kLbucket] * 1e3};
  PoseData<double> d;
  solve_pose(model_.geometry(), Lmm[0], Lmm[1], d);
  solve_rates(model_.geometry(), Lmm[0], Lmm[1], d);
  const Vec R(x[kX], x[kZ]);
  const Eigen::Matrix<double, 5, 1> qdot = Eigen::Map<const Eigen::Matrix<double, 5, 1>>(&x[kVX]);
  double E = 0.0;
  auto body = [&](double mass, double inertia, const Vec& p, const Vec& J0, const Vec& J1, double w0, double w1) {
    Eigen::Matrix<double, 2, 5> G;
    const Vec rp = rot(c, s, perp2(p));
    const Vec r0 = rot(c, s, J0), r1 = rot(c, s, J1);
    G << 1, 0, rp.x(), r0.x(), r1.x(), 0, 1, rp.y(), r0.y(), r1.y();
    const Vec v = G * qdot;
    const double om = qdot(2) + w0 * qdot(3) + w1 * qdot(4);
    const Vec P = R + rot(c, s, p);
    E += 0.5 * mass * v.squaredNorm() + 0.5 * inertia * om * om + mass * kStandardGravity * P.y();
  };
  for (zbar::Body b : {zbar::Body::Boom, zbar::Body::BellCrank, zbar::Body::BucketLink, zbar::Body::Bucket}) {
    const int i = index(b);
    body(bodies_[i].mass, bodies_[i].inertia, d.cg[i] * 1e-3, d.cg_rate[0][i], d.cg_rate[1][i], d.angular_rate[0][i] * 1e3,
         d.angular_rate[1][i] * 1e3);
  }
  const int bk = index(zbar::Body::Bucket);
  body(payload_kg_, payload_kg_ * payload_inertia_per_kg_, d.payload_cg * 1e-3, d.payload_cg_rate[0], d.payload_cg_rate[1],
       d.angular_rate[0][bk] * 1e3, d.angular_rate[1][bk] * 1e3);
  body(chassis_mass_, chassis_inertia_, chassis_cg_, Vec::Zero(), Vec::Zero(), 0, 0);
  const Vec axles[2] = {front_axle_, rear_axle_};
  const double free_r[2] = {free_radius_front_, free_radius_rear_};
  for (int a = 0; a < 2; ++a) {
    const Vec P = R + rot(c, s, axles[a]);
    const double defl = road_.height(P.x()) + free_r[a] - P.y();
    if (defl > 0.0) E += 0.5 * tyre_kz_ * defl * defl;
  }
  double x_ref, v_ref;
  ground_reference(t, x_ref, v_ref);
  for (int a = 0; a < 2; ++a) {
    const Vec contact = axles[a] - Vec(0.0, tyre_radius_);
    const double dx = x_ref + contact.x() - (R + rot(c, s, contact)).x();
    E += 0.25 * tyre_kx_ * dx * dx;
  }
  const double p_atm = hp_.atmosphere_Pa;
  for (int k = 0; k < 2; ++k) {
    const CylinderSide& cs = cyl_[k];
    const double stroke_pos = x[kLboom + k] - cs.retracted;
    const double dead = hp_.dead_length_m;
    const double Vch[2] = {cs.head_area * (dead + stroke_pos), cs.rod_area * (dead + cs.stroke - stroke_pos)};
    const double hose[2] = {cs.head_hose, cs.rod_hose};
    for (int side = 0; side < 2; ++side) {
      const double p = x[kPboomHead + 2 * k + side] * 1e6;
      const double Vhose = hose[side] * (1.0 + (p - p_atm) / hp_.hose_bulk_modulus_Pa);
      const double mass = (Vch[side] + Vhose) / oil_.specific_volume(p);
      E += mass * oil_.specific_energy(p) + hose[side] / hp_.hose_bulk_modulus_Pa * 0.5 * (p * p - p_atm * p_atm);
    }
    // The atmosphere pushes the rod in: a constant force, potential p_atm (Ah - Ar) L.
    E += p_atm * (cs.head_area - cs.rod_area) * x[kLboom + k];
    if (stroke_pos < 0.0) E += 0.5 * hp_.stop_stiffness_N_per_m * stroke_pos * stroke_pos;
    if (stroke_pos > cs.stroke) E += 0.5 * hp_.stop_stiffness_N_per_m * (stroke_pos - cs.stroke) * (stroke_pos - cs.stroke);
  }
  return E;
}

}  // namespace zbar::simulation::detail
