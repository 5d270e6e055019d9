#pragma once
// The virtual loader: integrates the plant (linkage dynamics on a pitching, bouncing
// half-car over an ISO 8608 road; per-cylinder hydraulics with a load-sensing pump and a
// closed-centre spool; seal and pin friction; end-of-stroke cushions) with Boost.Odeint,
// and samples the sensors as a controller would read them.
//
// Units: SI inside; the log uses kPa (gauge), percent of stroke, m/s^2, mm and seconds.

#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "zbar/kinematics/model.hpp"
#include "zbar/simulation/scenario.hpp"

namespace zbar::simulation {

struct SimulationOptions {
  double payload_kg = 0.0;
  std::optional<double> payload_after_kg;  // with change_at_s: the payload from then on
  std::optional<double> change_at_s;
  std::uint64_t seed = 1;
  double oil_temperature_C = 50.0;  // typical running temperature of a loader's circuit
  // Static and Coulomb seal and pin friction off, sensor offsets, gain errors and noise off;
  // viscous damping, filtering, sampling and quantisation stay.
  bool ideal = false;
  // Every loss off (seal and pin friction, viscous and tyre damping, cushions, valve flows
  // other than a closed spool's none): for the energy-conservation check.
  bool lossless = false;
  // Record the total energy at every sample (SimulationSummary::energy_*), from the last payload change on.
  bool record_energy = false;

  bool IsValid(const Scenario& scenario, std::string* error) const;
};

// The log's fixed columns, in order (the header, then truth columns).
const std::vector<std::string>& log_columns();

// One sampled row; values in the log's units, in log_columns() order.
using LogRow = std::vector<double>;

struct IntegratorStatistics {
  std::string method;
  double absolute_tolerance = 0.0, relative_tolerance = 0.0;
  long accepted_steps = 0;
  long rejected_steps = 0;
  long rhs_evaluations = 0;
  long jacobian_evaluations = 0;
  double min_step_s = 0.0, max_step_s = 0.0;
};

struct SensorDraw {  // the run's fixed sensor errors
  double boom_rod_offset_kPa, boom_head_offset_kPa, bucket_rod_offset_kPa, bucket_head_offset_kPa;
  double boom_rod_gain, boom_head_gain, bucket_rod_gain, bucket_head_gain;
  double boom_stroke_gain, bucket_stroke_gain;
  double accel_x_offset_mps2, accel_y_offset_mps2, accel_x_gain, accel_y_gain;
};

enum class SimulationStatus {
  Completed,   // the whole scenario ran
  TippedOver,  // stopped when the frame's pitch passed vehicle.pitch_limit_deg (stopped_at_s)
};

struct SimulationSummary {
  SimulationStatus status = SimulationStatus::Completed;
  double stopped_at_s = 0.0;
  std::string scenario;
  std::string machine;
  std::uint64_t seed = 0;
  double duration_s = 0.0;
  long rows = 0;
  IntegratorStatistics integrator;
  SensorDraw sensors{};
  double oil_viscosity_mm2_per_s = 0.0;
  double chassis_mass_kg = 0.0, total_mass_kg = 0.0;
  double max_boom_head_MPa = 0.0, max_bucket_head_MPa = 0.0;
  double end_stop_contact_s = 0.0;  // time any cylinder spent inside an end-of-stroke cushion
  // Stability: the chassis CG used, the straight-ahead static tipping load (kg of payload,
  // frame level, linkage at the machine file's reference pose), the largest |pitch| (deg),
  // the limit, and when an axle first carried no load (tyres do not pull) and for how long.
  double chassis_cg_x_mm = 0.0;
  double static_tipping_load_kg = 0.0;
  double max_abs_pitch_deg = 0.0, pitch_limit_deg = 0.0;
  std::optional<double> first_lift_off_s;
  std::string lift_off_axle;  // "rear" or "front"
  double lift_off_s = 0.0;
  // At the first lift-off: the boom's true position (% of stroke, sensor offset removed) and
  // the static tipping load of the linkage's pose there (kg; a static payload beyond it
  // lifts the rear, a lighter one only by dynamics or ground).
  double lift_off_boom_pct = 0.0, lift_off_pose_tipping_load_kg = 0.0;
  // Only with record_energy: total energy at the start and its largest departure (J).
  double energy_initial_J = 0.0, energy_max_drift_J = 0.0;
  std::vector<std::string> warnings;

  std::string BriefReport() const;
  std::string FullReport() const;
};

// A pose failed to assemble during the run: exit 3, naming the time.
struct PoseFailure : std::runtime_error {
  PoseFailure(double t, const std::string& what) : std::runtime_error(what), time_s(t) {}
  double time_s;
};

// Runs the scenario on `plant_model` (the machine as built). Each sampled row goes to
// `sink` in time order. Throws std::invalid_argument for invalid options, PoseFailure when
// the linkage leaves its assembly range.
SimulationSummary simulate(const Model& plant_model, const Scenario& scenario, const SimulationOptions& options,
                           const std::function<void(const LogRow&)>& sink);

// Oil kinematic viscosity (mm^2/s) at temperature_C by Walther's equation through the
// grade's two points (ASTM D341): log10(log10(nu + 0.7)) = A - B log10(T_K).
double walther_viscosity_mm2_per_s(double nu40, double nu100, double temperature_C);

}  // namespace zbar::simulation
