#include "zbar/estimator/pipeline.hpp"

#include <cmath>
#include <algorithm>
#include <numbers>
#include <stdexcept>
#include <string>

#include "zbar/kinematics/pose.hpp"
#include "zbar/kinematics/statics.hpp"

namespace zbar::estimator {

const char* describe(EstimateStatus s) {
  switch (s) {
    case EstimateStatus::Ok: return "ok";
    case EstimateStatus::BoomDoesNotAssemble: return "the boom does not assemble at the filtered boom cylinder length";
    case EstimateStatus::BellCrankDoesNotAssemble:
      return "the bell crank does not assemble at the filtered bucket cylinder length";
    case EstimateStatus::BucketDoesNotAssemble: return "the bucket four-bar does not close at this pose";
    case EstimateStatus::PayloadCannotBeWeighed: return "the payload has no lever on the boom cylinders at this pose";
  }
  return "unknown";
}

const char* status_code(EstimateStatus s) {
  switch (s) {
    case EstimateStatus::Ok: return "ok";
    case EstimateStatus::BoomDoesNotAssemble: return "boom-does-not-assemble";
    case EstimateStatus::BellCrankDoesNotAssemble: return "bell-crank-does-not-assemble";
    case EstimateStatus::BucketDoesNotAssemble: return "bucket-does-not-assemble";
    case EstimateStatus::PayloadCannotBeWeighed: return "payload-cannot-be-weighed";
  }
  return "unknown";
}

double low_pass_gain(double cutoff_hz, double sample_period_s) {
  if (cutoff_hz <= 0.0) return 1.0;
  return 1.0 - std::exp(-2.0 * std::numbers::pi * cutoff_hz * sample_period_s);
}

double boom_last_direction(double previous, double boom_velocity_mmps) {
  if (boom_velocity_mmps > kLastMotionMmps) return 1.0;
  if (boom_velocity_mmps < -kLastMotionMmps) return -1.0;
  return previous;
}

double rest_gate(double boom_velocity_mmps, double gate_mmps, double accel_activity, double gate_accel) {
  const double u = boom_velocity_mmps / gate_mmps;
  double s2 = u * u;
  if (gate_accel > 0.0) s2 += (accel_activity / gate_accel) * (accel_activity / gate_accel);
  return s2 / (1.0 + s2);
}

Pipeline::Pipeline(const Model& machine, EstimatorModel model, bool accelerometer, double boom_force_offset_N,
                   double boom_force_gain)
    : machine_(machine),
      model_(std::move(model)),
      accelerometer_(accelerometer),
      boom_force_offset_N_(boom_force_offset_N),
      boom_force_gain_(boom_force_gain) {
  if (!std::isfinite(boom_force_offset_N_)) throw std::invalid_argument("estimator: the tare's boom force offset is not finite");
  if (!(boom_force_gain_ >= 0.8 && boom_force_gain_ <= 1.25))
    throw std::invalid_argument("estimator: the span's boom force gain " + std::to_string(boom_force_gain_) +
                                " is outside [0.8, 1.25]");
  std::string why;
  if (!model_.IsValid(&why)) throw std::invalid_argument("estimator model: " + why);
  if (!accelerometer_)
    for (Feature f : model_.features)
      if (needs_accelerometer(f))
        throw std::invalid_argument("method " + std::string(name(model_.method)) + " uses feature '" +
                                    std::string(name(f)) + "', but the log has no accelerometer columns");
  input_gain_ = low_pass_gain(model_.input_cutoff_hz, model_.sample_period_s);
  velocity_gain_ = low_pass_gain(model_.velocity_cutoff_hz, model_.sample_period_s);
  activity_gain_ = low_pass_gain(kActivityCutoffHz, model_.sample_period_s);
  if (model_.rest_gate_accel_mps2 > 0.0 && !accelerometer_)
    throw std::invalid_argument("the model's gate reads the accelerometer (rest_gate_accel_mps2), but the log has no "
                                "accelerometer columns");
  dynamic_ = std::find(model_.features.begin(), model_.features.end(), Feature::DynamicKg) != model_.features.end();
}

PipelineState Pipeline::make_state() const {
  PipelineState s;
  std::size_t widest = model_.features.size();
  for (const Layer& l : model_.layers) widest = std::max(widest, static_cast<std::size_t>(l.weights.rows()));
  s.scratch_a.assign(widest, 0.0);
  s.scratch_b.assign(widest, 0.0);
  return s;
}

double Pipeline::network_output(const std::array<double, kFeatureCount>& features, PipelineState& state) const {
  double* in = state.scratch_a.data();
  double* out = state.scratch_b.data();
  const std::size_t n = model_.features.size();
  for (std::size_t i = 0; i < n; ++i)
    in[i] = model_.input_scaling[i].to_unit(features[static_cast<std::size_t>(index(model_.features[i]))]);
  for (const Layer& l : model_.layers) {
    const Eigen::Index rows = l.weights.rows(), cols = l.weights.cols();
    for (Eigen::Index r = 0; r < rows; ++r) {
      double s = l.biases(r);
      for (Eigen::Index c = 0; c < cols; ++c) s += l.weights(r, c) * in[c];
      out[r] = l.activation == Activation::Tanh ? std::tanh(s) : s;
    }
    std::swap(in, out);
  }
  return model_.output_scaling.from_unit(in[0]);
}

// The weighing window: inside it (the bucket moving, or quiet for less than hold_after_s)
// the last estimate from outside a window is given instead of this row's, unless the row's
// own estimate departs from it by more than hold_release_kg (a change of load), or by more
// than hold_persist_kg on one side for hold_persist_s running (a smaller change of load: the
// estimate's excursions while the bucket moves are shorter or swing both ways), which
// releases the rest of the window.
void Pipeline::apply_bucket_hold(Estimate& e, PipelineState& st) const {
  const bool window = st.bucket_quiet_rows < hold_window_rows(model_);
  if (!window) {
    st.hold_released = false;
    st.persist_side = st.persist_rows = 0;
    if (std::isfinite(e.payload_kg)) {
      st.last_output_kg = e.payload_kg;
      st.has_last_output = true;
    }
    return;
  }
  if (st.hold_released || !st.has_last_output) return;
  const double departure = e.payload_kg - st.last_output_kg;
  if (model_.hold_release_kg > 0.0 && !(std::abs(departure) <= model_.hold_release_kg)) {
    st.hold_released = true;
    return;
  }
  if (const int persist = hold_persist_rows(model_); persist > 0) {
    const int side = departure > model_.hold_persist_kg ? 1 : departure < -model_.hold_persist_kg ? -1 : 0;
    st.persist_rows = side == 0 ? 0 : side == st.persist_side ? st.persist_rows + 1 : 1;
    st.persist_side = side;
    if (st.persist_rows >= persist) {
      st.hold_released = true;
      return;
    }
  }
  e.payload_kg = st.last_output_kg;
  e.held = true;
}

Estimate Pipeline::update(const SensorRow& row, PipelineState& st) const {
  const Machine& m = machine_.machine();
  const CylinderSpec& boom = m.boom_cylinder;
  const CylinderSpec& bucket = m.bucket_cylinder;
  // 1. Lengths from the stroke sensors and the machine's sensor offsets.
  const double boom_mm = boom.retracted_mm + boom.stroke_mm * row.boom_pos_pct / 100.0 + m.sensors.boom_stroke_offset_mm;
  const double bucket_mm =
      bucket.retracted_mm + bucket.stroke_mm * row.bucket_pos_pct / 100.0 + m.sensors.bucket_stroke_offset_mm;
  const double ax = accelerometer_ ? row.accel_x_mps2 : 0.0;
  const double ay = accelerometer_ ? row.accel_y_mps2 : kStandardGravity;
  const std::array<double, 8> x{row.boom_rod_kPa, row.boom_head_kPa, row.bucket_rod_kPa, row.bucket_head_kPa,
                                boom_mm,          bucket_mm,         ax,                 ay};
  // 2. Input low-pass; 3. velocities of the filtered lengths, low-passed.
  auto& y = st.filtered;
  const int stages = model_.input_filter_order;
  const double previous[2] = {y[4], y[5]};
  if (!st.started) {
    y = x;
    for (auto& s : st.stage) s = x;
    st.velocity = {0.0, 0.0};
    st.boom_last_dir = 0.0;
    st.accel_activity = 0.0;
    st.dynamic_rows = 0;
    st.started = true;
  } else {
    // Stages in series, each y += a (input - y); the last stage is `filtered`.
    for (std::size_t i = 0; i < 8; ++i) {
      double in = x[i];
      for (int k = 0; k + 1 < stages; ++k) {
        double& s = st.stage[static_cast<std::size_t>(k)][i];
        s += input_gain_ * (in - s);
        in = s;
      }
      y[i] += input_gain_ * (in - y[i]);
    }
    for (std::size_t k = 0; k < 2; ++k) {
      const double d = (y[4 + k] - previous[k]) / model_.sample_period_s;
      st.velocity[k] += velocity_gain_ * (d - st.velocity[k]);
    }
    st.boom_last_dir = boom_last_direction(st.boom_last_dir, st.velocity[0]);
    if (accelerometer_)
      st.accel_activity += activity_gain_ * (std::abs(x[6] - y[6]) + std::abs(x[7] - y[7]) - st.accel_activity);
  }
  if (model_.hold_bucket_mmps > 0.0)
    st.bucket_quiet_rows = std::abs(st.velocity[1]) > model_.hold_bucket_mmps ? 0
                           : st.bucket_quiet_rows < (1 << 30)        ? st.bucket_quiet_rows + 1
                                                                     : st.bucket_quiet_rows;
  // Rows of dynamic-inverse history; a row that is not served (below) breaks the history.
  const int dynamic_rows = st.dynamic_rows;
  st.dynamic_rows = 0;
  Estimate e;
  auto& f = e.features;
  f[index(Feature::BoomRodKPa)] = y[0];
  f[index(Feature::BoomHeadKPa)] = y[1];
  f[index(Feature::BoomDiffKPa)] = y[1] - y[0];
  f[index(Feature::BucketRodKPa)] = y[2];
  f[index(Feature::BucketHeadKPa)] = y[3];
  f[index(Feature::BoomCylMm)] = y[4];
  f[index(Feature::BucketCylMm)] = y[5];
  f[index(Feature::BoomVelMmps)] = st.velocity[0];
  f[index(Feature::BucketVelMmps)] = st.velocity[1];
  f[index(Feature::AccelX)] = y[6];
  f[index(Feature::AccelY)] = y[7];
  f[index(Feature::BoomLastDir)] = st.boom_last_dir;
  f[index(Feature::AccelActivity)] = st.accel_activity;

  // 4. Boom force (kPa / 1000 = MPa; MPa * mm^2 = N).
  // Less the tare: the force an empty, held linkage read above its weight (tare.hpp); over
  // the span's gain when there is one (the boom force read as gain * true + offset).
  const double force_N =
      (boom.count * (y[1] / 1000.0 * boom.head_area_mm2() - y[0] / 1000.0 * boom.rod_side_area_mm2()) -
       boom_force_offset_N_) /
      boom_force_gain_;

  PoseData<double> d;
  switch (solve_pose(machine_.geometry(), y[4], y[5], d)) {
    case PoseStatus::Ok: break;
    case PoseStatus::BoomDoesNotAssemble: e.status = EstimateStatus::BoomDoesNotAssemble; return e;
    case PoseStatus::BellCrankDoesNotAssemble: e.status = EstimateStatus::BellCrankDoesNotAssemble; return e;
    case PoseStatus::BucketDoesNotAssemble: e.status = EstimateStatus::BucketDoesNotAssemble; return e;
  }
  solve_rates(machine_.geometry(), y[4], y[5], d);

  // 5. The exact quasi-static inverse under the filtered specific force.
  const BoomLoadCoefficients<double> c = boom_load_coefficients(m, d);
  const Vec2 sf(y[6], y[7]);
  const double per_kg = sf.dot(c.payload_rate);
  if (!(per_kg > 1e-6)) {
    e.status = EstimateStatus::PayloadCannotBeWeighed;
    return e;
  }
  f[index(Feature::StaticKg)] = (force_N - sf.dot(c.linkage_kg)) / per_kg;
  e.payload_force_N = force_N - sf.dot(c.linkage_kg);

  // 5b. The dynamic inverse: the same virtual work along the boom cylinder (bucket cylinder
  // held), each body's and the payload's own acceleration relative to the frame added to
  // the specific force, and the bodies' rotational inertia. Velocities are the first
  // differences of the filtered lengths through the pose's rates; accelerations the first
  // differences of those velocities (no further filter: the input low-pass already is one,
  // and pressures and accelerations then pass the same filter).
  if (dynamic_) {
    const double dt = model_.sample_period_s;
    const double boom_rate = dynamic_rows > 0 ? (y[4] - previous[0]) / dt : 0.0;
    const double bucket_rate = dynamic_rows > 0 ? (y[5] - previous[1]) / dt : 0.0;
    std::array<double, 10> v{};
    std::array<double, 4> w{};
    const Body bodies[4] = {Body::Boom, Body::BellCrank, Body::BucketLink, Body::Bucket};
    for (int k = 0; k < 5; ++k) {
      const Vec2 vk = k < 4 ? Vec2(d.cg_rate[0][index(bodies[k])] * boom_rate + d.cg_rate[1][index(bodies[k])] * bucket_rate)
                            : Vec2(d.payload_cg_rate[0] * boom_rate + d.payload_cg_rate[1] * bucket_rate);
      v[static_cast<std::size_t>(2 * k)] = vk.x();
      v[static_cast<std::size_t>(2 * k + 1)] = vk.y();
      if (k < 4)
        w[static_cast<std::size_t>(k)] =
            d.angular_rate[0][index(bodies[k])] * boom_rate + d.angular_rate[1][index(bodies[k])] * bucket_rate;
    }
    const bool accelerations = dynamic_rows >= 2;
    // mm/s^2 -> m/s^2.
    auto accel = [&](int k) {
      if (!accelerations) return Vec2(0.0, 0.0);
      const std::size_t i = static_cast<std::size_t>(2 * k);
      return Vec2((v[i] - st.cg_velocity[i]) / dt / 1000.0, (v[i + 1] - st.cg_velocity[i + 1]) / dt / 1000.0);
    };
    double linkage_N = 0.0;
    for (int k = 0; k < 4; ++k) {
      const MassProperties& mp = m.bodies[index(bodies[k])];
      linkage_N += mp.mass_kg * (sf + accel(k)).dot(d.cg_rate[0][index(bodies[k])]);
      if (mp.inertia_kgm2 && accelerations) {
        const double alpha = (w[static_cast<std::size_t>(k)] - st.angular_velocity[static_cast<std::size_t>(k)]) / dt;
        // kg m^2 * rad/s^2 * rad/mm = N m / mm = 1000 N.
        linkage_N += *mp.inertia_kgm2 * alpha * d.angular_rate[0][index(bodies[k])] * 1000.0;
      }
    }
    const double dynamic_per_kg = (sf + accel(4)).dot(d.payload_cg_rate[0]);
    st.cg_velocity = v;
    st.angular_velocity = w;
    st.dynamic_rows = std::min(dynamic_rows + 1, 2);
    if (!(dynamic_per_kg > 1e-6)) {
      e.status = EstimateStatus::PayloadCannotBeWeighed;
      return e;
    }
    f[index(Feature::DynamicKg)] = (force_N - linkage_N) / dynamic_per_kg;
    e.payload_force_N = force_N - linkage_N;
  }

  // The reference study's equation 1: moments about A of the boom cylinders' force and of
  // gravity on each body and the payload; the bucket cylinder is left out, no accelerations.
  const Vec2& A = d.joints[index(Joint::A)];
  const Vec2& B = d.joints[index(Joint::B)];
  const Vec2& D = d.joints[index(Joint::D)];
  const Vec2 push = (D - B).normalized() * force_N;
  const double cylinder_moment_Nmm = cross<double>(D - A, push);
  double body_moment_kgmm = 0.0;
  for (Body b : {Body::Boom, Body::BellCrank, Body::BucketLink, Body::Bucket})
    body_moment_kgmm += m.bodies[index(b)].mass_kg * (d.cg[index(b)].x() - A.x());
  const double payload_arm_mm = d.payload_cg.x() - A.x();
  const double eq1_weighable = payload_arm_mm > 1.0;  // a payload over the pivot has no lever
  if (eq1_weighable)
    f[index(Feature::Eq1Kg)] = (cylinder_moment_Nmm / kStandardGravity - body_moment_kgmm) / payload_arm_mm;
  else if (model_.method == Method::ThesisEq1 ||
           std::find(model_.features.begin(), model_.features.end(), Feature::Eq1Kg) != model_.features.end()) {
    e.status = EstimateStatus::PayloadCannotBeWeighed;
    return e;
  }

  // 6. The method's output.
  if (model_.layers.empty()) {
    e.payload_kg = f[static_cast<std::size_t>(index(model_.features[0]))];
  } else {
    const double net = network_output(f, st);
    const double gate = model_.rest_gate_mmps > 0.0 ? rest_gate(st.velocity[0], model_.rest_gate_mmps, st.accel_activity,
                                                                model_.rest_gate_accel_mps2)
                                                    : 1.0;
    e.payload_kg = model_.residual ? f[index(residual_base(model_))] + gate * net : net;
  }
  if (model_.hold_bucket_mmps > 0.0) apply_bucket_hold(e, st);
  return e;
}

}  // namespace zbar::estimator
