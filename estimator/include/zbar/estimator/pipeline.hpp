#pragma once
// The online payload estimator in double precision: one update per log row, causal, as
// estimator/README.md defines it step by step. An immutable Pipeline (machine, model) is
// shared; each stream of rows keeps its own PipelineState (filters, network scratch), so an
// update allocates nothing and takes no lock.
//
// Units: pressures kPa (as logged), lengths mm, velocities mm/s, specific force m/s^2 in
// the machine file's axes (x forward, y up: parked on level ground (0, +9.80665)), kg.

#include <array>
#include <cstdint>
#include <vector>

#include "zbar/estimator/model.hpp"
#include "zbar/kinematics/model.hpp"

namespace zbar::estimator {

// What a controller reads, one row. accel_* are ignored by a pipeline built without the
// accelerometer (then f = (0, g)).
struct SensorRow {
  double boom_rod_kPa = 0.0;
  double boom_head_kPa = 0.0;
  double boom_pos_pct = 0.0;
  double bucket_rod_kPa = 0.0;
  double bucket_head_kPa = 0.0;
  double bucket_pos_pct = 0.0;
  double accel_x_mps2 = 0.0;
  double accel_y_mps2 = 9.80665;
};

enum class EstimateStatus : std::uint8_t {
  Ok = 0,
  BoomDoesNotAssemble,       // the filtered lengths do not pose the linkage
  BellCrankDoesNotAssemble,
  BucketDoesNotAssemble,
  PayloadCannotBeWeighed,    // the payload's lever vanishes here (static: f . dy/dL ~ 0; eq1: payload CG over A)
};
const char* describe(EstimateStatus s);
// Short machine-readable reason for EST.csv's status column ("ok", "boom-does-not-assemble", ...).
const char* status_code(EstimateStatus s);

struct Estimate {
  EstimateStatus status = EstimateStatus::Ok;
  double payload_kg = 0.0;  // meaningful only when status == Ok
  std::array<double, kFeatureCount> features{};  // the whole vocabulary at this row (when Ok)
  // The boom force the payload has to explain (when Ok): the filtered boom force (after the
  // tare) less the linkage's own share (static, or dynamic for a dynamic model), N. On an
  // empty bucket it is the force offset a tare measures (tare.hpp).
  double payload_force_N = 0.0;
  // The weighing window (EstimatorModel::hold_bucket_mmps): payload_kg is the last estimate
  // from before the bucket moved, not this row's (status stays Ok; EST.csv says "held").
  bool held = false;
};

// Filter memory and network scratch of one stream of rows.
struct PipelineState {
  bool started = false;
  std::array<double, 8> filtered{};  // boom rod, boom head, bucket rod, bucket head kPa; boom, bucket mm; ax, ay
  std::array<std::array<double, 8>, 3> stage{};  // outputs of the earlier stages of a multi-stage input low-pass
  std::array<double, 2> velocity{};  // boom, bucket mm/s (filtered)
  double boom_last_dir = 0.0;        // Feature::BoomLastDir's latch: -1, 0 or +1
  double accel_activity = 0.0;       // Feature::AccelActivity, m/s^2
  // The dynamic inverse (step 5b): the previous row's CG velocities (boom, bell crank,
  // bucket link, bucket, payload; mm/s) and angular velocities (rad/s), and how many rows
  // of them there are (accelerations need two).
  std::array<double, 10> cg_velocity{};
  std::array<double, 4> angular_velocity{};
  int dynamic_rows = 0;
  // The weighing window: rows since the bucket last moved (0: this row; large before any
  // motion), the last estimate given outside a window and whether there is one.
  int bucket_quiet_rows = 1 << 30;
  double last_output_kg = 0.0;
  bool has_last_output = false;
  bool hold_released = false;  // this window was released by a change of load
  // The release by persistence: the side (+1 above, -1 below, 0 within hold_persist_kg) of
  // this window's last row against the held estimate, and how many rows running it has been so.
  int persist_side = 0;
  int persist_rows = 0;
  std::vector<double> scratch_a, scratch_b;
};

class Pipeline {
 public:
  // machine: the machine the estimator runs on (drawing or as built, with its [sensors]
  // offsets). Throws std::invalid_argument when the model is invalid or needs the
  // accelerometer and `accelerometer` is false. Does not check the design hash (see
  // require_same_design): tests pose synthetic machines.
  //
  // boom_force_offset_N: a tare (tare.hpp), subtracted from the boom force of step 4;
  // boom_force_gain: a span's (1 without one), dividing the boom force after that.
  Pipeline(const Model& machine, EstimatorModel model, bool accelerometer, double boom_force_offset_N = 0.0,
           double boom_force_gain = 1.0);

  const EstimatorModel& model() const { return model_; }
  const Model& machine() const { return machine_; }
  bool uses_accelerometer() const { return accelerometer_; }
  double filter_gain() const { return input_gain_; }

  PipelineState make_state() const;
  // One row. The state advances even when the row cannot be served.
  Estimate update(const SensorRow& row, PipelineState& state) const;

  // The network alone on an unscaled feature vector of the vocabulary (training and tests).
  double network_output(const std::array<double, kFeatureCount>& features, PipelineState& state) const;
  void apply_bucket_hold(Estimate& e, PipelineState& state) const;

 private:
  Model machine_;
  EstimatorModel model_;
  bool accelerometer_;
  double boom_force_offset_N_ = 0.0;  // the tare, N
  double boom_force_gain_ = 1.0;      // the span
  double input_gain_ = 1.0;     // a of step 2
  double velocity_gain_ = 1.0;  // a of step 3
  double activity_gain_ = 1.0;  // Feature::AccelActivity's low-pass
  bool dynamic_ = false;        // the dynamic inverse is needed (feature dynamic_kg)
};

// Feature::BoomLastDir's latch, one row: +1 above +kLastMotionMmps, -1 below its negative,
// else the previous value.
double boom_last_direction(double previous, double boom_velocity_mmps);

// EstimatorModel::rest_gate_mmps's gate: s^2 / (1 + s^2), s^2 = (v / v0)^2 + (activity / a0)^2
// (the second term only when a0 > 0): v^2 / (v^2 + v0^2) without it.
double rest_gate(double boom_velocity_mmps, double gate_mmps, double accel_activity = 0.0, double gate_accel = 0.0);

// The first-order low-pass gain of estimator/README.md step 2: 1 - exp(-2 pi fc dt), 1 when fc = 0.
double low_pass_gain(double cutoff_hz, double sample_period_s);

}  // namespace zbar::estimator
