#include "zbar/simulation/simulate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <iomanip>
#include <sstream>
#include <cstdlib>

#include "plant.hpp"
#include "stiff_integrator.hpp"
#include "zbar/kinematics/statics.hpp"

namespace zbar::simulation {

double walther_viscosity_mm2_per_s(double nu40, double nu100, double temperature_C) {
  auto W = [](double nu) { return std::log10(std::log10(nu + 0.7)); };
  const double t40 = std::log10(313.15), t100 = std::log10(373.15);
  const double B = (W(nu40) - W(nu100)) / (t100 - t40);
  const double A = W(nu40) + B * t40;
  const double w = A - B * std::log10(temperature_C + 273.15);
  return std::pow(10.0, std::pow(10.0, w)) - 0.7;
}

const std::vector<std::string>& log_columns() {
  static const std::vector<std::string> c{
      "time_s", "boom_rod_kPa", "boom_head_kPa", "boom_pos_pct", "bucket_rod_kPa", "bucket_head_kPa", "bucket_pos_pct",
      "accel_x_mps2", "accel_y_mps2",
      // truth
      "true_payload_kg", "true_boom_cyl_mm", "true_bucket_cyl_mm", "true_ground_speed_mps", "true_boom_head_kPa",
      "true_boom_rod_kPa", "true_bucket_head_kPa", "true_bucket_rod_kPa", "true_accel_x_mps2", "true_accel_y_mps2",
      "true_pitch_deg", "true_boom_vel_mmps", "true_bucket_vel_mmps", "true_still"};
  return c;
}

bool SimulationOptions::IsValid(const Scenario& scenario, std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  auto str = [](double v) {
    std::ostringstream os;
    os << v;
    return os.str();
  };
  if (!std::isfinite(payload_kg) || payload_kg < 0.0) return fail("payload " + str(payload_kg) + " kg must be zero or positive");
  if (payload_after_kg.has_value() != change_at_s.has_value())
    return fail("a payload change needs both the new payload and the time of the change");
  if (payload_after_kg && (!std::isfinite(*payload_after_kg) || *payload_after_kg < 0.0))
    return fail("payload after the change " + str(*payload_after_kg) + " kg must be zero or positive");
  if (change_at_s && (!std::isfinite(*change_at_s) || *change_at_s <= 0.0 || *change_at_s >= scenario.duration_s()))
    return fail("change time " + str(*change_at_s) + " s must lie inside the run (0, " + str(scenario.duration_s()) + ") s");
  if (!std::isfinite(oil_temperature_C) || oil_temperature_C < -30.0 || oil_temperature_C > 120.0)
    return fail("oil temperature " + str(oil_temperature_C) + " C is outside -30..120 C");
  return true;
}

namespace {

using detail::Plant;
using detail::State;
using detail::kStateSize;

// Forward-difference Jacobian of the right-hand side (rosenbrock4 needs df/dx and df/dt).
void jacobian(const Plant& plant, const double* x, double* J, double t, double* dfdt) {
  State xs, f0, f1;
  std::copy(x, x + kStateSize, xs.begin());
  plant.rhs(xs, f0, t);
  // Typical magnitudes: m, m/s, rad, MPa.
  static constexpr double kScale[kStateSize] = {1, 1, 0.01, 1, 1, 0.1, 0.1, 0.1, 0.1, 0.1, 10, 10, 10, 10, 10};
  const double eps = std::sqrt(std::numeric_limits<double>::epsilon());
  for (int j = 0; j < kStateSize; ++j) {
    const double h = eps * std::max(std::abs(xs[j]), kScale[j]);
    State xp = xs;
    xp[j] += h;
    plant.rhs(xp, f1, t);
    for (int i = 0; i < kStateSize; ++i) J[i * kStateSize + j] = (f1[i] - f0[i]) / h;
  }
  const double ht = eps * std::max(1.0, std::abs(t));
  plant.rhs(xs, f1, t + ht);
  for (int i = 0; i < kStateSize; ++i) dfdt[i] = (f1[i] - f0[i]) / ht;
}

// Second-order Butterworth low-pass (bilinear transform), started at rest on its first input.
class LowPass {
 public:
  LowPass(double cutoff_hz, double rate_hz) {
    const double w0 = 2.0 * std::numbers::pi * cutoff_hz / rate_hz;
    const double alpha = std::sin(w0) / (2.0 * std::numbers::sqrt2 / 2.0);
    const double cw = std::cos(w0), a0 = 1.0 + alpha;
    b0_ = (1.0 - cw) / 2.0 / a0;
    b1_ = (1.0 - cw) / a0;
    b2_ = b0_;
    a1_ = -2.0 * cw / a0;
    a2_ = (1.0 - alpha) / a0;
  }
  double operator()(double x) {
    if (!started_) {
      x1_ = x2_ = y1_ = y2_ = x;
      started_ = true;
    }
    const double y = b0_ * x + b1_ * x1_ + b2_ * x2_ - a1_ * y1_ - a2_ * y2_;
    x2_ = x1_;
    x1_ = x;
    y2_ = y1_;
    y1_ = y;
    return y;
  }

 private:
  double b0_, b1_, b2_, a1_, a2_;
  double x1_ = 0, x2_ = 0, y1_ = 0, y2_ = 0;
  bool started_ = false;
};

double quantise(double v, double q) { return q > 0.0 ? std::round(v / q) * q : v; }

}  // namespace

SimulationSummary simulate(const Model& model, const Scenario& scenario, const SimulationOptions& options,
                           const std::function<void(const LogRow&)>& sink) {
  std::string why;
  if (!options.IsValid(scenario, &why)) throw std::invalid_argument(why);
  Plant plant(model, scenario, options);
  const PlantParameters& pp = scenario.plant;
  const SensorParameters& sp = pp.sensors;

  SimulationSummary sum;
  sum.scenario = scenario.name;
  sum.machine = model.machine().name;
  sum.seed = options.seed;
  sum.duration_s = scenario.duration_s();
  sum.oil_viscosity_mm2_per_s = plant.viscosity();

  // Sensor errors of this run, from the seed (a stream apart from the road's).
  std::mt19937_64 engine(options.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const bool real = !options.ideal && !options.lossless;
  auto draw = [&](double sigma) { const double z = normal(engine); return real ? sigma * z : 0.0; };
  SensorDraw& sd = sum.sensors;
  sd.boom_rod_offset_kPa = draw(sp.pressure_offset_sigma_Pa) * 1e-3;
  sd.boom_head_offset_kPa = draw(sp.pressure_offset_sigma_Pa) * 1e-3;
  sd.bucket_rod_offset_kPa = draw(sp.pressure_offset_sigma_Pa) * 1e-3;
  sd.bucket_head_offset_kPa = draw(sp.pressure_offset_sigma_Pa) * 1e-3;
  sd.boom_rod_gain = 1.0 + draw(sp.pressure_gain_sigma);
  sd.boom_head_gain = 1.0 + draw(sp.pressure_gain_sigma);
  sd.bucket_rod_gain = 1.0 + draw(sp.pressure_gain_sigma);
  sd.bucket_head_gain = 1.0 + draw(sp.pressure_gain_sigma);
  sd.boom_stroke_gain = 1.0 + draw(sp.stroke_gain_sigma);
  sd.bucket_stroke_gain = 1.0 + draw(sp.stroke_gain_sigma);
  sd.accel_x_offset_mps2 = draw(sp.accel_offset_sigma_mps2);
  sd.accel_y_offset_mps2 = draw(sp.accel_offset_sigma_mps2);
  sd.accel_x_gain = 1.0 + draw(sp.accel_gain_sigma);
  sd.accel_y_gain = 1.0 + draw(sp.accel_gain_sigma);
  const double p_noise = real ? sp.pressure_noise_sigma_Pa * 1e-3 : 0.0;
  const double s_noise = real ? sp.stroke_noise_sigma_pct : 0.0;
  const double a_noise = real ? sp.accel_noise_sigma_mps2 : 0.0;
  const double p_fs_kPa = sp.pressure_full_scale_Pa * 1e-3;
  const double p_quantum = p_fs_kPa / std::pow(2.0, sp.pressure_adc_bits);
  const double a_quantum = 2.0 * sp.accel_full_scale_mps2 / 4096.0;

  std::vector<LowPass> filters(8, LowPass(sp.lowpass_hz, sp.analogue_rate_hz));

  State x = plant.initial_state();
  sum.chassis_mass_kg = plant.chassis_mass();
  sum.total_mass_kg = plant.total_mass();
  sum.chassis_cg_x_mm = plant.chassis_cg_x() * 1e3;
  sum.static_tipping_load_kg = plant.static_tipping_load_reference_kg();
  sum.pitch_limit_deg = plant.pitch_limit_rad() * 180.0 / std::numbers::pi;
  bool was_lifted = false;
  double last_lift_t = 0.0;

  IntegratorStatistics& is = sum.integrator;
  is.method = "Boost.Odeint rosenbrock4 (controlled, dense output), forward-difference Jacobian";
  is.absolute_tolerance = pp.solver.absolute_tolerance;
  is.relative_tolerance = pp.solver.relative_tolerance;
  is.min_step_s = std::numeric_limits<double>::infinity();
  long jac_calls = 0;
  const double t_end = scenario.duration_s();
  const double max_dt = 0.1;

  // Pieces: restart the stepper where the inputs change abruptly (segment starts, payload change).
  std::vector<double> cuts;
  {
    double t = 0.0;
    for (const Segment& s : scenario.segments) {
      cuts.push_back(t);
      t += s.duration_s;
    }
    if (options.change_at_s) cuts.push_back(*options.change_at_s);
    std::sort(cuts.begin(), cuts.end());
    cuts.push_back(t_end);
  }

  const long analogue_per_sample = std::lround(sp.sample_period_s * sp.analogue_rate_hz);
  const double dt_an = 1.0 / sp.analogue_rate_hz;
  const long n_analogue = static_cast<long>(std::floor(t_end * sp.analogue_rate_hz + 1e-9));
  long k = 0;  // analogue tick
  double energy0 = 0.0;
  bool energy_restart = true;
  LogRow row(log_columns().size());
  double last_t = 0.0;
  bool was_cushion = false;

  for (size_t piece = 0; piece + 1 < cuts.size(); ++piece) {
    const double ta = cuts[piece], tb = cuts[piece + 1];
    if (tb <= ta) continue;
    if (options.change_at_s && ta == *options.change_at_s) plant.set_payload(*options.payload_after_kg);
    detail::StiffIntegrator stepper(
        kStateSize,
        [&plant](const double* xi, double* dxdt, double t) {
          State xs, d;
          std::copy(xi, xi + kStateSize, xs.begin());
          plant.rhs(xs, d, t);
          std::copy(d.begin(), d.end(), dxdt);
        },
        [&plant, &jac_calls](const double* xi, double* J, double t, double* dfdt) {
          ++jac_calls;
          jacobian(plant, xi, J, t, dfdt);
        },
        is.absolute_tolerance, is.relative_tolerance, max_dt);
    stepper.initialize(x.data(), ta, 1e-4);
    const bool last_piece = piece + 2 == cuts.size();
    State xo;
    bool stepped = false;  // the dense output interpolates only once a step was taken
    auto advance_to = [&](double t) {
      while (!stepped || stepper.current_time() < t) {
        stepped = true;
        const auto span = stepper.do_step();
        ++is.accepted_steps;
        const double h = span.second - span.first;
        is.min_step_s = std::min(is.min_step_s, h);
        is.max_step_s = std::max(is.max_step_s, h);
      }
    };
    for (;; ++k) {
      const double t = static_cast<double>(k) * dt_an;
      if (k > n_analogue) break;
      if (!(t >= ta - 1e-12)) continue;
      if (t >= tb - 1e-12 && !(last_piece && k == n_analogue)) break;
      advance_to(t);
      stepper.calc_state(t, xo.data());
      const State xs = xo;
      State dx;
      detail::Outputs out;
      plant.rhs(xs, dx, t, &out);
      if (out.in_cushion) {
        if (was_cushion) sum.end_stop_contact_s += t - last_t;
      }
      was_cushion = out.in_cushion;
      // Tyres are unilateral: an axle with no load has left the ground.
      const bool lifted = out.rear_axle_load_N <= 0.0 || out.front_axle_load_N <= 0.0;
      if (lifted) {
        if (!sum.first_lift_off_s) {
          sum.first_lift_off_s = t;
          sum.lift_off_axle = out.rear_axle_load_N <= 0.0 ? "rear" : "front";
          sum.lift_off_pose_tipping_load_kg = plant.static_tipping_load_at_kg(xs[detail::kLboom], xs[detail::kLbucket]);
          sum.lift_off_boom_pct = plant.position_pct(0, xs[detail::kLboom]);
        }
        if (was_lifted) sum.lift_off_s += t - last_lift_t;
      }
      was_lifted = lifted;
      last_lift_t = t;
      sum.max_abs_pitch_deg = std::max(sum.max_abs_pitch_deg, std::abs(out.pitch_rad) * 180.0 / std::numbers::pi);
      if (std::abs(out.pitch_rad) > plant.pitch_limit_rad()) {
        sum.status = SimulationStatus::TippedOver;
        sum.stopped_at_s = t;
        break;
      }
      last_t = t;
      const double p_atm = plant.atmosphere();
      const double true_kPa[4] = {(xs[detail::kPboomRod] * 1e6 - p_atm) * 1e-3, (xs[detail::kPboomHead] * 1e6 - p_atm) * 1e-3,
                                  (xs[detail::kPbucketRod] * 1e6 - p_atm) * 1e-3,
                                  (xs[detail::kPbucketHead] * 1e6 - p_atm) * 1e-3};
      const double gains[4] = {sd.boom_rod_gain, sd.boom_head_gain, sd.bucket_rod_gain, sd.bucket_head_gain};
      const double offs[4] = {sd.boom_rod_offset_kPa, sd.boom_head_offset_kPa, sd.bucket_rod_offset_kPa,
                              sd.bucket_head_offset_kPa};
      double filtered[8];
      for (int i = 0; i < 4; ++i) {
        const double z = normal(engine);
        filtered[i < 2 ? i : i + 1] = filters[i < 2 ? i : i + 1](gains[i] * true_kPa[i] + offs[i] + p_noise * z);
      }
      const double pct[2] = {plant.position_pct(0, xs[detail::kLboom]), plant.position_pct(1, xs[detail::kLbucket])};
      const double sg[2] = {sd.boom_stroke_gain, sd.bucket_stroke_gain};
      for (int c = 0; c < 2; ++c) filtered[2 + 3 * c] = filters[2 + 3 * c](sg[c] * pct[c] + s_noise * normal(engine));
      const Eigen::Vector2d f = out.specific_force_machine;
      filtered[6] = filters[6](sd.accel_x_gain * f.x() + sd.accel_x_offset_mps2 + a_noise * normal(engine));
      filtered[7] = filters[7](sd.accel_y_gain * f.y() + sd.accel_y_offset_mps2 + a_noise * normal(engine));
      sum.max_boom_head_MPa = std::max(sum.max_boom_head_MPa, true_kPa[1] * 1e-3);
      sum.max_bucket_head_MPa = std::max(sum.max_bucket_head_MPa, true_kPa[3] * 1e-3);
      if (k % analogue_per_sample != 0) continue;

      // A sample: what the controller reads (ranges, conversion), then the truth.
      int c = 0;
      row[c++] = t;
      for (int i = 0; i < 6; ++i) {
        if (i == 2 || i == 5) row[c++] = quantise(std::clamp(filtered[i], 0.0, 100.0), sp.stroke_quantum_pct);
        else row[c++] = quantise(std::clamp(filtered[i], 0.0, p_fs_kPa), p_quantum);
      }
      row[c++] = quantise(std::clamp(filtered[6], -sp.accel_full_scale_mps2, sp.accel_full_scale_mps2), a_quantum);
      row[c++] = quantise(std::clamp(filtered[7], -sp.accel_full_scale_mps2, sp.accel_full_scale_mps2), a_quantum);
      row[c++] = plant.payload();
      row[c++] = xs[detail::kLboom] * 1e3;
      row[c++] = xs[detail::kLbucket] * 1e3;
      row[c++] = out.speed_mps;
      row[c++] = true_kPa[1];
      row[c++] = true_kPa[0];
      row[c++] = true_kPa[3];
      row[c++] = true_kPa[2];
      row[c++] = f.x();
      row[c++] = f.y();
      row[c++] = out.pitch_rad * 180.0 / std::numbers::pi;
      row[c++] = xs[detail::kVboom] * 1e3;
      row[c++] = xs[detail::kVbucket] * 1e3;
      const bool still = std::abs(out.speed_mps) < 0.01 && std::abs(xs[detail::kVboom]) < 1e-3 &&
                         std::abs(xs[detail::kVbucket]) < 1e-3;
      row[c++] = still ? 1.0 : 0.0;
      for (double v : row)
        if (!std::isfinite(v)) {
          std::ostringstream os;
          os << "at t = " << t << " s the plant produced a non-finite value";
          throw std::runtime_error(os.str());
        }
      sink(row);
      ++sum.rows;
      if (options.record_energy) {
        const double E = plant.energy(xs, t);
        // From the first sample after the last payload change (the change itself adds or removes energy).
        if (sum.rows == 1 || (options.change_at_s && t >= *options.change_at_s && energy_restart)) {
          energy0 = E;
          sum.energy_max_drift_J = 0.0;
          energy_restart = !(sum.rows == 1) ? false : energy_restart;
        }
        sum.energy_max_drift_J = std::max(sum.energy_max_drift_J, std::abs(E - energy0));
      }
    }
    if (sum.status == SimulationStatus::TippedOver) break;
    if (!last_piece) {
      advance_to(tb);
      stepper.calc_state(tb, xo.data());
      x = xo;
    }
  }
  sum.energy_initial_J = energy0;
  is.jacobian_evaluations = jac_calls;
  is.rejected_steps = jac_calls - is.accepted_steps;
  is.rhs_evaluations = plant.rhs_count();
  if (!std::isfinite(is.min_step_s)) is.min_step_s = 0.0;
  if (sum.first_lift_off_s) {
    std::ostringstream os;
    os.setf(std::ios::fixed);
    os.precision(3);
    os << "the " << sum.lift_off_axle << " axle left the ground at t = " << *sum.first_lift_off_s << " s ("
       << sum.lift_off_s << " s off the ground in all; the tyres carry no pull, so the frame rocked on its "
       << (sum.lift_off_axle == "rear" ? "front" : "rear") << " tyres: wheel hop over the ground or a load beyond the static tipping load of "
       << std::setprecision(0) << sum.static_tipping_load_kg << " kg straight ahead at the reference pose)";
    sum.warnings.push_back(os.str());
  }
  if (sum.status == SimulationStatus::TippedOver) {
    std::ostringstream os;
    os.setf(std::ios::fixed);
    os.precision(3);
    os << "at t = " << sum.stopped_at_s << " s the front frame pitched beyond " << std::setprecision(1)
       << sum.pitch_limit_deg << " deg: the machine is tipping over; the run stopped there";
    sum.warnings.push_back(os.str());
  }
  if (sum.end_stop_contact_s > 0.0) {
    std::ostringstream os;
    os.setf(std::ios::fixed);
    os.precision(3);
    os << "a cylinder ran into an end-of-stroke cushion for " << sum.end_stop_contact_s << " s";
    sum.warnings.push_back(os.str());
  }
  return sum;
}

std::string SimulationSummary::BriefReport() const {
  std::ostringstream os;
  os << "simulate-run " << scenario << " on " << machine << ": " << rows << " rows over " << duration_s << " s, "
     << integrator.accepted_steps << " steps (" << integrator.rejected_steps << " rejected)";
  return os.str();
}

std::string SimulationSummary::FullReport() const {
  std::ostringstream os;
  os << BriefReport() << "\n";
  if (status == SimulationStatus::TippedOver) os << "  status: TIPPED OVER at t = " << stopped_at_s << " s\n";
  os << "  integrator: " << integrator.method << ", atol " << integrator.absolute_tolerance << ", rtol "
     << integrator.relative_tolerance << "\n";
  os << "  steps: " << integrator.accepted_steps << " accepted, " << integrator.rejected_steps << " rejected, "
     << integrator.rhs_evaluations << " right-hand sides, " << integrator.jacobian_evaluations << " Jacobians, step "
     << integrator.min_step_s << " .. " << integrator.max_step_s << " s\n";
  os << "  masses: chassis " << chassis_mass_kg << " kg (CG x " << chassis_cg_x_mm << " mm), machine with payload "
     << total_mass_kg << " kg\n";
  os << "  stability: static tipping load " << static_tipping_load_kg
     << " kg (straight ahead, reference pose); largest pitch " << max_abs_pitch_deg << " deg (limit " << pitch_limit_deg
     << ")\n";
  os << "  oil viscosity " << oil_viscosity_mm2_per_s << " mm^2/s; peak head pressures boom " << max_boom_head_MPa
     << " MPa, bucket " << max_bucket_head_MPa << " MPa\n";
  for (const auto& w : warnings) os << "  warning: " << w << "\n";
  return os.str();
}

}  // namespace zbar::simulation
