#pragma once
// The plant's equations of motion: generalised coordinates (X, Z, theta) of the front
// frame (world position of the boom pivot A and pitch) and the two cylinder lengths,
// by Kane's method: every body's velocity is linear in the coordinate rates
// (v_i = Gamma_i qdot), so M = sum m Gamma^T Gamma + I gamma^T gamma and the
// velocity-product terms are sum m Gamma^T (dGamma/dt qdot). The linkage's rates come
// from the kinematics (solve_rates), their time derivatives from the same code in
// forward-mode dual numbers (ceres::Jet) along the cylinder velocities.
//
// State (15): X, Z, theta, Lboom, Lbucket [m, rad]; their rates; boom head, boom rod,
// bucket head, bucket rod and pump-line pressures [MPa absolute].

#include <array>
#include <functional>
#include <vector>

#include <Eigen/Core>
#include <ceres/jet.h>

#include "oil.hpp"
#include "road.hpp"
#include "zbar/kinematics/model.hpp"
#include "zbar/simulation/simulate.hpp"

namespace zbar::simulation::detail {

inline constexpr int kStateSize = 15;
enum StateIndex : int {
  kX = 0, kZ, kTheta, kLboom, kLbucket,
  kVX, kVZ, kOmega, kVboom, kVbucket,
  kPboomHead, kPboomRod, kPbucketHead, kPbucketRod, kPpump
};
using State = std::array<double, kStateSize>;

// What the sensors and the truth columns need beyond the state.
struct Outputs {
  Eigen::Vector2d specific_force_machine = Eigen::Vector2d::Zero();  // at the accelerometer, m/s^2
  double speed_mps = 0.0;
  double pitch_rad = 0.0;
  bool in_cushion = false;
  double boom_force_N = 0.0;  // net hydraulic push of the boom cylinders
  double front_axle_load_N = 0.0, rear_axle_load_N = 0.0;  // the tyres' vertical forces (never a pull)
};

struct CylinderSide {
  double count, head_area, rod_area;  // m^2, all cylinders of the side together
  double head_area_one, rod_area_one;
  double retracted, stroke;           // m
  double head_hose, rod_hose;         // m^3, all lines together
  double port_relief;                 // Pa absolute
  double pin_radius_base, pin_radius_rod;
};

class Plant {
 public:
  Plant(const Model& model, const Scenario& scenario, const SimulationOptions& options);

  // Initial state: parked, level, linkage at the scenario's start pose in static
  // equilibrium under `payload_kg` with closed spools (sets the tyres' free radii).
  State initial_state();
  void set_payload(double kg) { payload_kg_ = kg; }
  double payload() const { return payload_kg_; }

  void rhs(const State& x, State& dxdt, double t, Outputs* out = nullptr) const;
  // Total energy (J): kinetic, gravity, tyre, stop and drive springs, hydraulic (oil and hose).
  double energy(const State& x, double t) const;

  double position_pct(int cylinder, double length_m) const;  // as the stroke sensor defines it, true offset
  double full_scale_kg() const { return model_.machine().full_scale_payload_kg; }
  const Scenario& scenario() const { return scenario_; }
  double chassis_mass() const { return chassis_mass_; }
  double chassis_cg_x() const { return chassis_cg_.x(); }
  double total_mass() const;
  // Straight-ahead static tipping load (kg of payload) with the linkage at pose `d`, frame
  // level: the payload whose moment about the front tyres' contact equals the chassis's
  // restoring moment less the linkage's own; +inf when the load is not ahead of the tyres.
  double static_tipping_load_kg(const PoseData<double>& d) const;
  // The same at cylinder lengths (m); +inf when the pose does not assemble.
  double static_tipping_load_at_kg(double boom_m, double bucket_m) const;
  double static_tipping_load_reference_kg() const { return static_tipping_reference_kg_; }
  double pitch_limit_rad() const { return vp_.pitch_limit_rad; }
  double viscosity_ratio() const { return viscosity_ratio_; }
  double viscosity() const { return viscosity_; }
  const CylinderSide& side(int k) const { return cyl_[k]; }
  double atmosphere() const { return hp_.atmosphere_Pa; }
  double accel_x() const { return accel_pos_.x(); }
  double accel_y() const { return accel_pos_.y(); }
  long rhs_count() const { return rhs_count_; }

  // Reference ground motion (drivetrain): position, speed at t.
  void ground_reference(double t, double& x_ref, double& v_ref) const;

 private:
  struct Body {
    double mass, inertia;
  };
  double lever(int cylinder, double t, double pos_pct) const;
  double segment_lever(const Segment& s, int cylinder, double pos_pct) const;

  const Model& model_;
  Scenario scenario_;
  SimulationOptions options_;
  HydraulicParameters hp_;
  FrictionParameters fp_;
  VehicleParameters vp_;
  Oil oil_;
  Road road_;
  PreparedGeometry<ceres::Jet<double, 1>> jet_geometry_;
  std::array<Body, kBodyCount> bodies_{};
  double payload_kg_ = 0.0;
  // Defaults resolved against the machine's size (parameters.hpp, kReferenceSizing).
  double tyre_kz_ = 0.0, tyre_cz_ = 0.0, tyre_kx_ = 0.0, tyre_cx_ = 0.0;
  double pump_displacement_ = 0.0;
  std::array<double, 2> spool_area_{};
  std::array<double, 2> seal_coulomb_{}, seal_viscous_{}, seal_viscous_per_MPa_{};
  double payload_inertia_per_kg_ = 0.0;
  double chassis_mass_ = 0.0, chassis_inertia_ = 0.0;
  double static_tipping_reference_kg_ = 0.0;
  Eigen::Vector2d chassis_cg_, front_axle_, rear_axle_, accel_pos_;
  double tyre_radius_ = 0.0, free_radius_front_ = 0.0, free_radius_rear_ = 0.0;
  std::array<CylinderSide, 2> cyl_{};
  std::array<double, kJointCount> pin_radius_{};
  double viscosity_ = 0.0, viscosity_ratio_ = 1.0;
  std::vector<double> segment_start_;
  std::vector<double> segment_v0_, segment_x0_;
  bool friction_static_ = true, losses_ = true;
  mutable long rhs_count_ = 0;
  // The linkage's kinematics, mass matrix and gravity/velocity-product forces depend only on
  // (theta, L, their rates, payload); a forward-difference Jacobian perturbs the other nine
  // states too, so the last evaluation is kept.
  struct KinematicsCache {
    bool valid = false;
    std::array<double, 7> key{};
    PoseData<double> pose;
    Eigen::Matrix<double, 5, 5> M;
    Eigen::Matrix<double, 5, 1> Q;
  };
  mutable KinematicsCache cache_;
};

}  // namespace zbar::simulation::detail
