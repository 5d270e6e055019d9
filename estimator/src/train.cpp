#include "zbar/estimator/train.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

#include <Random123/philox.h>
#include <Random123/uniform.hpp>
#include <ceres/ceres.h>

namespace zbar::estimator {

namespace {

// Flat parameter layout: per layer, weights row-major then biases.
struct Shape {
  std::vector<int> widths;  // input, hidden..., 1
  int parameters() const {
    int n = 0;
    for (std::size_t i = 1; i < widths.size(); ++i) n += widths[i] * (widths[i - 1] + 1);
    return n;
  }
};

// Output and gradient of the output with respect to every parameter, for one row.
class Network {
 public:
  explicit Network(Shape s) : shape_(std::move(s)) {
    const std::size_t L = shape_.widths.size();
    act_.resize(L);
    delta_.resize(L);
    for (std::size_t i = 0; i < L; ++i) {
      act_[i].resize(static_cast<std::size_t>(shape_.widths[i]));
      delta_[i].resize(static_cast<std::size_t>(shape_.widths[i]));
    }
  }
  // grad may be null.
  double run(const double* p, const double* x, double* grad) {
    const std::size_t L = shape_.widths.size();
    std::copy(x, x + shape_.widths[0], act_[0].begin());
    const double* q = p;
    for (std::size_t l = 1; l < L; ++l) {
      const int n_in = shape_.widths[l - 1], n_out = shape_.widths[l];
      const double* w = q;
      const double* b = q + n_out * n_in;
      const bool last = l + 1 == L;
      for (int o = 0; o < n_out; ++o) {
        double s = b[o];
        for (int i = 0; i < n_in; ++i) s += w[o * n_in + i] * act_[l - 1][static_cast<std::size_t>(i)];
        act_[l][static_cast<std::size_t>(o)] = last ? s : std::tanh(s);
      }
      q = b + n_out;
    }
    const double y = act_[L - 1][0];
    if (!grad) return y;
    // Backward: delta = d y / d (pre-activation) of each unit.
    delta_[L - 1][0] = 1.0;
    std::vector<const double*> starts(L);
    q = p;
    for (std::size_t l = 1; l < L; ++l) {
      starts[l] = q;
      q += shape_.widths[l] * (shape_.widths[l - 1] + 1);
    }
    for (std::size_t l = L - 1; l >= 1; --l) {
      const int n_in = shape_.widths[l - 1], n_out = shape_.widths[l];
      const double* w = starts[l];
      double* gw = grad + (starts[l] - p);
      double* gb = gw + n_out * n_in;
      for (int o = 0; o < n_out; ++o) {
        const double d = delta_[l][static_cast<std::size_t>(o)];
        for (int i = 0; i < n_in; ++i) gw[o * n_in + i] = d * act_[l - 1][static_cast<std::size_t>(i)];
        gb[o] = d;
      }
      if (l > 1)
        for (int i = 0; i < n_in; ++i) {
          double s = 0.0;
          for (int o = 0; o < n_out; ++o) s += w[o * n_in + i] * delta_[l][static_cast<std::size_t>(o)];
          const double a = act_[l - 1][static_cast<std::size_t>(i)];
          delta_[l - 1][static_cast<std::size_t>(i)] = s * (1.0 - a * a);
        }
    }
    return y;
  }

 private:
  Shape shape_;
  std::vector<std::vector<double>> act_, delta_;
};

// Residuals y(x_i) - t_i of a block of rows; with row gains g, g_i y(x_i) - t_i.
class BlockCost : public ceres::CostFunction {
 public:
  BlockCost(const Shape& s, const Eigen::MatrixXd& x, const Eigen::VectorXd& t, Eigen::Index first, int count,
            const Eigen::VectorXd* g)
      : shape_(s), x_(x), t_(t), g_(g), first_(first), net_(s) {
    set_num_residuals(count);
    mutable_parameter_block_sizes()->push_back(s.parameters());
    row_.resize(static_cast<std::size_t>(x.cols()));
  }
  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    const int P = shape_.parameters();
    for (int r = 0; r < num_residuals(); ++r) {
      const Eigen::Index i = first_ + r;
      for (Eigen::Index c = 0; c < x_.cols(); ++c) row_[static_cast<std::size_t>(c)] = x_(i, c);
      double* g = jacobians && jacobians[0] ? jacobians[0] + static_cast<std::ptrdiff_t>(r) * P : nullptr;
      const double gain = g_ ? (*g_)(i) : 1.0;
      residuals[r] = gain * net_.run(params[0], row_.data(), g) - t_(i);
      if (g && g_)
        for (int k = 0; k < P; ++k) g[k] *= gain;
    }
    return true;
  }

 private:
  Shape shape_;
  const Eigen::MatrixXd& x_;
  const Eigen::VectorXd& t_;
  const Eigen::VectorXd* g_;
  Eigen::Index first_;
  mutable Network net_;
  mutable std::vector<double> row_;
};

// sqrt(lambda * rows) * w for every weight (not the biases): with the data blocks' sum of
// squared residuals, the cost is rows * (mse + lambda * |w|^2), so lambda does not depend on
// how many rows there are.
class DecayCost : public ceres::CostFunction {
 public:
  DecayCost(const Shape& s, double scale) : scale_(scale) {
    int k = 0;
    for (std::size_t l = 1; l < s.widths.size(); ++l) {
      const int n_w = s.widths[l] * s.widths[l - 1];
      for (int i = 0; i < n_w; ++i) weights_.push_back(k + i);
      k += n_w + s.widths[l];
    }
    parameters_ = k;
    set_num_residuals(static_cast<int>(weights_.size()));
    mutable_parameter_block_sizes()->push_back(parameters_);
  }
  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    for (std::size_t r = 0; r < weights_.size(); ++r) residuals[r] = scale_ * params[0][weights_[r]];
    if (jacobians && jacobians[0]) {
      std::fill(jacobians[0], jacobians[0] + weights_.size() * static_cast<std::size_t>(parameters_), 0.0);
      for (std::size_t r = 0; r < weights_.size(); ++r)
        jacobians[0][r * static_cast<std::size_t>(parameters_) + static_cast<std::size_t>(weights_[r])] = scale_;
    }
    return true;
  }

 private:
  double scale_;
  int parameters_ = 0;
  std::vector<int> weights_;
};

double mse(const Shape& s, const double* p, const Eigen::MatrixXd& x, const Eigen::VectorXd& t,
           const Eigen::VectorXd* g) {
  if (x.rows() == 0) return 0.0;
  Network net(s);
  std::vector<double> row(static_cast<std::size_t>(x.cols()));
  double sum = 0.0;
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    for (Eigen::Index c = 0; c < x.cols(); ++c) row[static_cast<std::size_t>(c)] = x(i, c);
    const double e = (g ? (*g)(i) : 1.0) * net.run(p, row.data(), nullptr) - t(i);
    sum += e * e;
  }
  return sum / static_cast<double>(x.rows());
}

class ValidationStop : public ceres::IterationCallback {
 public:
  ValidationStop(const Shape& s, const double* p, const Eigen::MatrixXd& vx, const Eigen::VectorXd& vt, int patience,
                 const Eigen::VectorXd* vg)
      : shape_(s), p_(p), vx_(vx), vt_(vt), vg_(vg), patience_(patience), best_(static_cast<std::size_t>(s.parameters())) {
    std::copy(p, p + s.parameters(), best_.begin());
    best_mse_ = vx.rows() > 0 ? mse(s, p, vx, vt, vg) : std::numeric_limits<double>::infinity();
  }
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& it) override {
    iterations_ = it.iteration;
    if (vx_.rows() == 0) {
      std::copy(p_, p_ + shape_.parameters(), best_.begin());
      best_iteration_ = it.iteration;
      return ceres::SOLVER_CONTINUE;
    }
    if (!it.step_is_successful && it.iteration > 0) return ceres::SOLVER_CONTINUE;
    const double v = mse(shape_, p_, vx_, vt_, vg_);
    if (v < best_mse_) {
      best_mse_ = v;
      best_iteration_ = it.iteration;
      std::copy(p_, p_ + shape_.parameters(), best_.begin());
      failures_ = 0;
    } else if (++failures_ >= patience_) {
      stopped_ = true;
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }
  const std::vector<double>& best() const { return best_; }
  double best_mse() const { return best_mse_; }
  int best_iteration() const { return best_iteration_; }
  int iterations() const { return iterations_; }
  bool stopped() const { return stopped_; }

 private:
  Shape shape_;
  const double* p_;
  const Eigen::MatrixXd& vx_;
  const Eigen::VectorXd& vt_;
  const Eigen::VectorXd* vg_;
  int patience_;
  std::vector<double> best_;
  double best_mse_;
  int best_iteration_ = 0, iterations_ = 0, failures_ = 0;
  bool stopped_ = false;
};

}  // namespace

bool NetworkFitOptions::IsValid(std::string* why) const {
  auto bad = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  for (int h : hidden)
    if (h < 1 || h > 256) return bad("hidden: layer width " + std::to_string(h) + " must be 1..256");
  if (max_iterations < 1) return bad("max_iterations: " + std::to_string(max_iterations) + " must be positive");
  if (patience < 1) return bad("patience: " + std::to_string(patience) + " must be positive");
  if (rows_per_block < 1) return bad("rows_per_block must be positive");
  if (!(weight_decay >= 0.0 && weight_decay <= 1.0))
    return bad("weight_decay: " + std::to_string(weight_decay) + " must be 0 (none) to 1");
  return true;
}

std::vector<Layer> average_networks(const std::vector<std::vector<Layer>>& members) {
  if (members.empty()) throw std::invalid_argument("average_networks: no networks");
  const std::size_t L = members.front().size();
  if (L == 0) throw std::invalid_argument("average_networks: a network without layers");
  for (const auto& m : members) {
    if (m.size() != L) throw std::invalid_argument("average_networks: the networks differ in depth");
    for (std::size_t l = 0; l < L; ++l)
      if (m[l].weights.rows() != members.front()[l].weights.rows() ||
          m[l].weights.cols() != members.front()[l].weights.cols() || m[l].activation != members.front()[l].activation ||
          m[l].biases.size() != m[l].weights.rows())
        throw std::invalid_argument("average_networks: the networks differ in layer " + std::to_string(l));
    if (m.back().weights.rows() != 1 || m.back().activation != Activation::Linear)
      throw std::invalid_argument("average_networks: the output layer must be one linear unit");
    for (std::size_t l = 0; l + 1 < L; ++l)
      if (m[l].activation != Activation::Tanh) throw std::invalid_argument("average_networks: hidden layers are tanh");
  }
  const auto K = static_cast<Eigen::Index>(members.size());
  std::vector<Layer> out(L);
  for (std::size_t l = 0; l < L; ++l) {
    const Eigen::Index rows = members.front()[l].weights.rows(), cols = members.front()[l].weights.cols();
    const bool first = l == 0, last = l + 1 == L;
    Layer& o = out[l];
    o.activation = members.front()[l].activation;
    if (last) {  // one linear unit: the mean of the members' outputs
      o.weights = Eigen::MatrixXd::Zero(1, first ? cols : K * cols);
      o.biases = Eigen::VectorXd::Zero(1);
      for (Eigen::Index k = 0; k < K; ++k) {
        const Layer& m = members[static_cast<std::size_t>(k)][l];
        if (first) o.weights += m.weights;  // no hidden layer: the networks are linear maps
        else o.weights.block(0, k * cols, 1, cols) = m.weights;
        o.biases += m.biases;
      }
      o.weights /= static_cast<double>(K);
      o.biases /= static_cast<double>(K);
      continue;
    }
    // Hidden: the first layer reads the shared inputs (members stacked), a later one reads
    // only its own member's units (block diagonal).
    o.weights = Eigen::MatrixXd::Zero(K * rows, first ? cols : K * cols);
    o.biases.resize(K * rows);
    for (Eigen::Index k = 0; k < K; ++k) {
      const Layer& m = members[static_cast<std::size_t>(k)][l];
      o.weights.block(k * rows, first ? 0 : k * cols, rows, cols) = m.weights;
      o.biases.segment(k * rows, rows) = m.biases;
    }
  }
  return out;
}

double evaluate_network(const std::vector<Layer>& layers, const Eigen::VectorXd& x) {
  Eigen::VectorXd a = x;
  for (const Layer& l : layers) {
    Eigen::VectorXd s = l.weights * a + l.biases;
    if (l.activation == Activation::Tanh) s = s.array().tanh();
    a = std::move(s);
  }
  return a(0);
}

std::vector<Layer> fit_network(const Eigen::MatrixXd& x, const Eigen::VectorXd& t, const Eigen::MatrixXd& vx,
                               const Eigen::VectorXd& vt, const NetworkFitOptions& o, NetworkFitSummary* summary,
                               const Eigen::VectorXd* gains, const Eigen::VectorXd* validation_gains) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument("network fit: " + why);
  if (x.rows() < 1 || x.rows() != t.size()) throw std::invalid_argument("network fit: no training rows");
  if (vx.rows() != vt.size() || (vx.rows() > 0 && vx.cols() != x.cols()))
    throw std::invalid_argument("network fit: validation rows do not match");
  if ((gains && gains->size() != t.size()) || (validation_gains && validation_gains->size() != vt.size()))
    throw std::invalid_argument("network fit: row gains do not match the rows");
  const auto t0 = std::chrono::steady_clock::now();
  Shape shape;
  shape.widths.push_back(static_cast<int>(x.cols()));
  for (int h : o.hidden) shape.widths.push_back(h);
  shape.widths.push_back(1);
  const int P = shape.parameters();
  std::vector<double> p(static_cast<std::size_t>(P));
  {
    // Uniform in +-1/sqrt(fan-in) (inputs are in [-1, 1]), from Philox so the draw is the
    // same on every platform for a seed.
    const r123::Philox4x64::key_type key{{o.seed, 0x65737469ULL}};
    std::size_t k = 0;
    for (std::size_t l = 1; l < shape.widths.size(); ++l) {
      const int n = shape.widths[l] * (shape.widths[l - 1] + 1);
      const double bound = 1.0 / std::sqrt(static_cast<double>(shape.widths[l - 1]));
      for (int i = 0; i < n; ++i, ++k) {
        const r123::Philox4x64::ctr_type c{{k, 0, 0, 0}};
        const double u = r123::u01<double>(r123::Philox4x64()(c, key).v[0]);  // (0, 1]
        p[k] = bound * (2.0 * u - 1.0);
      }
    }
  }
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  for (Eigen::Index first = 0; first < x.rows(); first += o.rows_per_block) {
    const int count = static_cast<int>(std::min<Eigen::Index>(o.rows_per_block, x.rows() - first));
    problem.AddResidualBlock(new BlockCost(shape, x, t, first, count, gains), nullptr, p.data());
  }
  if (o.weight_decay > 0.0)
    problem.AddResidualBlock(new DecayCost(shape, std::sqrt(o.weight_decay * static_cast<double>(x.rows()))), nullptr,
                             p.data());
  ValidationStop stop(shape, p.data(), vx, vt, o.patience, validation_gains);
  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  so.max_num_iterations = o.max_iterations;
  so.num_threads = 1;  // deterministic
  so.function_tolerance = 1e-10;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  so.update_state_every_iteration = true;
  so.callbacks.push_back(&stop);
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary cs;
  ceres::Solve(so, &problem, &cs);
  if (vx.rows() > 0) p = stop.best();
  std::vector<Layer> layers;
  std::size_t k = 0;
  for (std::size_t l = 1; l < shape.widths.size(); ++l) {
    const int n_in = shape.widths[l - 1], n_out = shape.widths[l];
    Layer layer;
    layer.weights.resize(n_out, n_in);
    layer.biases.resize(n_out);
    for (int r = 0; r < n_out; ++r)
      for (int c = 0; c < n_in; ++c) layer.weights(r, c) = p[k++];
    for (int r = 0; r < n_out; ++r) layer.biases(r) = p[k++];
    layer.activation = l + 1 == shape.widths.size() ? Activation::Linear : Activation::Tanh;
    layers.push_back(std::move(layer));
  }
  if (summary) {
    summary->iterations = static_cast<int>(cs.iterations.size()) - 1;
    summary->best_iteration = vx.rows() > 0 ? stop.best_iteration() : summary->iterations;
    summary->train_mse = mse(shape, p.data(), x, t, gains);
    summary->validation_mse = vx.rows() > 0 ? stop.best_mse() : 0.0;
    summary->termination = stop.stopped() ? "validation error did not improve for " + std::to_string(o.patience) +
                                                " iterations"
                                          : cs.message;
    summary->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  return layers;
}

// -------------------------------------------------------------- estimator training

std::vector<Feature> method_features(Method m) {
  using F = Feature;
  switch (m) {
    case Method::Static: return {F::StaticKg};
    case Method::ThesisEq1: return {F::Eq1Kg};
    case Method::Ann3: return {F::BoomDiffKPa, F::BoomCylMm, F::BucketCylMm};
    case Method::HybridVelocity: return {F::BoomDiffKPa, F::BoomCylMm, F::BucketCylMm, F::BoomVelMmps, F::Eq1Kg};
    case Method::HybridAccel:
      return {F::BoomDiffKPa, F::BoomCylMm, F::BucketCylMm, F::BoomVelMmps, F::Eq1Kg, F::AccelX};
    // What the static inverse leaves out that carries from one machine and run to the next:
    // friction (its sign and size follow the boom's velocity, it grows with the load,
    // static_kg, and its effect in kg with the lever, the boom's length) and the linkage's
    // own accelerations, which follow the same boom motion. Inputs nearly constant within a
    // training run and different between runs (the bucket stroke of a run that holds the
    // bucket, a chamber pressure's transducer offset at rest, the frame's pitch) let the
    // network tell the runs apart and learn each run's transducer errors, which a new machine
    // does not share: with bucket_cyl_mm, boom_rod_kPa and accel_x_mps2 among the inputs
    // the held-out runs' parked rows were 2.4 to 5.4 times worse (README, "Why default got
    // worse").
    // That was default's design on static_kg (--features static_kg,boom_vel_mmps,boom_cyl_mm
    // --input-filter-order 1 --input-cutoff-hz 0.25 still trains it); default now takes
    // dynamic-net's design below, which the fixed-point core runs too and which is better
    // on every held-out run (README, "The protocol").
    case Method::Dynamic: return {F::DynamicKg};
    // What the dynamic inverse leaves out is mostly the boom cylinder's seal and pin friction:
    // its sign and size follow the boom's velocity, it grows with the load (dynamic_kg), and
    // its effect in kg with the lever (the boom's length). Nothing else: with six training
    // runs, more inputs (pressures, the bucket, the accelerometer) made the held-out rows worse.
    case Method::Default:
    case Method::DynamicNet: return {F::DynamicKg, F::BoomVelMmps, F::BoomCylMm};
  }
  return {};
}
std::vector<int> method_hidden(Method m) {
  if (m == Method::Default) return {4};
  if (m == Method::DynamicNet) return {4};
  return {5, 10, 10};  // the study's 5x10x10x1
}
double method_velocity_cutoff_hz(Method) { return 2.0; }
int method_ensemble(Method m) { return m == Method::Default ? 2 : 1; }
double method_weight_decay(Method m) { return m == Method::Default ? 1e-3 : 0.0; }

double method_hold_bucket_mmps(Method m) { return m == Method::Default ? 10.0 : 0.0; }

bool TrainingOptions::IsValid(std::string* why) const {
  auto bad = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!has_network(method)) return bad("method " + std::string(name(method)) + " has nothing to train");
  if (!(validation_fraction >= 0.0 && validation_fraction < 0.9))
    return bad("validation_fraction must be in [0, 0.9)");
  if (!(settle_after_change_s >= 0.0)) return bad("settle_after_change_s must be zero or positive");
  if (max_rows < 10) return bad("max_rows must be at least 10");
  if (!(rest_gate_mmps >= 0.0 && std::isfinite(rest_gate_mmps)))
    return bad("rest_gate_mmps must be 0 (no gate) or positive");
  if (rest_gate_mmps > 0.0 && method != Method::Default && method != Method::DynamicNet)
    return bad("rest_gate_mmps: only a residual method (default, dynamic-net) has a gate");
  if (!(rest_gate_accel_mps2 >= 0.0 && std::isfinite(rest_gate_accel_mps2)))
    return bad("rest_gate_accel_mps2 must be 0 (none) or positive");
  if (rest_gate_accel_mps2 > 0.0 && !(rest_gate_mmps > 0.0))
    return bad("rest_gate_accel_mps2 needs rest_gate_mmps (the gate it opens)");
  if (input_filter_order < 0 || input_filter_order > 4)
    return bad("input_filter_order " + std::to_string(input_filter_order) + ": must be 1 to 4 (0: the method's own)");
  if (ensemble < 0 || ensemble > 8)
    return bad("ensemble: " + std::to_string(ensemble) + " networks; must be 1 to 8 (0: the method's own)");
  if (!(weight_decay < 0.0 || weight_decay <= 1.0))
    return bad("weight_decay: " + std::to_string(weight_decay) + " must be 0 (none) to 1 (< 0: the method's own)");
  const int members = ensemble > 0 ? ensemble : method_ensemble(method);
  if (seed_candidates != 0 && (seed_candidates < members || seed_candidates > 32))
    return bad("seed_candidates: " + std::to_string(seed_candidates) + "; must be 0 (as many as the ensemble) or " +
               std::to_string(members) + " (the ensemble) to 32");
  if (seed_candidates > members && !(validation_fraction > 0.0))
    return bad("seed_candidates: " + std::to_string(seed_candidates) +
               " candidates are chosen by the validation error; validation_fraction is 0");
  // hidden replaces fit.hidden (whose own check is of the default), so it is checked here,
  // before any log is read; a too wide ensemble names the option that was set, the ensemble
  // or the widths.
  for (int h : hidden)
    if (h < 1 || h > 256) return bad("hidden: layer width " + std::to_string(h) + " must be 1 to 256");
  for (int h : hidden.empty() ? method_hidden(method) : hidden)
    if (h * members > 256) {
      const std::string layer = " make a layer of " + std::to_string(h * members) + " units, wider than 256";
      return bad(ensemble > 0 ? "ensemble: " + std::to_string(members) + " networks of " + std::to_string(h) + " units" + layer
                              : "hidden: " + std::to_string(members) + " networks (the method's own ensemble) of " +
                                    std::to_string(h) + " units" + layer);
    }
  if (!std::isfinite(hold_bucket_mmps)) return bad("hold_bucket_mmps " + std::to_string(hold_bucket_mmps) + ": must be finite (0: no window, < 0: the method's own)");
  if (!(hold_after_s >= 0.0 && hold_after_s <= 60.0))
    return bad("hold_after_s " + std::to_string(hold_after_s) + ": must be 0 to 60 s");
  if (!std::isfinite(hold_release_kg)) return bad("hold_release_kg " + std::to_string(hold_release_kg) + ": must be finite (0: never, < 0: 10 % of full scale)");
  if (!std::isfinite(hold_persist_kg)) return bad("hold_persist_kg " + std::to_string(hold_persist_kg) + ": must be finite (0: no release by persistence, < 0: the default fraction of full scale)");
  if (!(hold_persist_s >= 0.0 && hold_persist_s <= 60.0))
    return bad("hold_persist_s " + std::to_string(hold_persist_s) + ": must be 0 to 60 s");
  return fit.IsValid(why);
}

std::string TrainingSummary::BriefReport() const {
  std::ostringstream s;
  s << "trained " << name(method) << " on " << rows_used << " rows of " << logs << " logs (" << rows_validation
    << " held out for stopping): rmse " << train_rmse_kg << " kg train, " << validation_rmse_kg
    << " kg validation, " << fit.iterations << " iterations (best " << fit.best_iteration << "), " << fit.seconds
    << " s";
  return s.str();
}
std::string TrainingSummary::FullReport() const {
  std::ostringstream s;
  s << BriefReport() << "\n  stride " << stride << ", termination: " << fit.termination;
  if (candidate_validation_rmse_kg.size() > 1) {
    s << "\n  seeds kept:";
    for (std::uint64_t seed : member_seeds) s << " " << seed;
    s << "; every candidate's validation rmse, kg:";
    for (double v : candidate_validation_rmse_kg) s << " " << v;
  }
  return s.str();
}

EstimatorModel train(const Model& machine, const std::vector<SensorLog>& logs, const TrainingOptions& options,
                     TrainingSummary* summary) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("training: " + why);
  if (logs.empty()) throw std::invalid_argument("training: no logs");
  EstimatorModel model;
  model.method = options.method;
  model.machine_name = machine.machine().name;
  model.geometry_hash = geometry_hash(machine.machine());
  model.sample_period_s = logs.front().median_period_s();
  model.input_cutoff_hz = options.input_cutoff_hz >= 0 ? options.input_cutoff_hz : default_input_cutoff_hz(options.method);
  model.velocity_cutoff_hz =
      options.velocity_cutoff_hz >= 0 ? options.velocity_cutoff_hz : method_velocity_cutoff_hz(options.method);
  model.residual = options.method == Method::Default || options.method == Method::DynamicNet;
  model.input_filter_order = options.input_filter_order > 0 ? options.input_filter_order
                                                            : default_input_filter_order(options.method);
  model.features = options.features.empty() ? method_features(options.method) : options.features;
  model.rest_gate_mmps = options.rest_gate_mmps;
  model.rest_gate_accel_mps2 = options.rest_gate_accel_mps2;
  const bool accel = std::all_of(logs.begin(), logs.end(), [](const SensorLog& l) { return l.has_accelerometer; });

  // Features through the same pipeline that will serve them (a static model carries the
  // filter settings: the network sees exactly what it will see online).
  const bool dynamic = std::find(model.features.begin(), model.features.end(), Feature::DynamicKg) !=
                       model.features.end();
  EstimatorModel probe = make_parameter_free_model(dynamic || is_dynamic(options.method) ? Method::Dynamic
                                                                                          : Method::Static,
                                                   machine.machine(), model.input_cutoff_hz, model.sample_period_s);
  probe.velocity_cutoff_hz = model.velocity_cutoff_hz;
  probe.input_filter_order = model.input_filter_order;
  if (!options.boom_force_offsets_N.empty() && options.boom_force_offsets_N.size() != logs.size())
    throw std::invalid_argument("training: " + std::to_string(options.boom_force_offsets_N.size()) + " tares for " +
                                std::to_string(logs.size()) + " logs; give one per log or none");
  if (!options.boom_force_gains.empty() && options.boom_force_gains.size() != logs.size())
    throw std::invalid_argument("training: " + std::to_string(options.boom_force_gains.size()) + " span gains for " +
                                std::to_string(logs.size()) + " logs; give one per log or none");
  for (Feature f : model.features)
    if (needs_accelerometer(f) && !accel)
      throw std::invalid_argument("training: method " + std::string(name(options.method)) + " uses '" +
                                  std::string(name(f)) + "', and not every log has the accelerometer columns");

  struct Row {
    std::array<double, kFeatureCount> f;
    double target;
    bool validation;
  };
  std::vector<Row> rows;
  for (const SensorLog& log : logs) {
    if (std::abs(log.median_period_s() - model.sample_period_s) > 1e-6 * model.sample_period_s)
      throw std::invalid_argument(log.source + ": rows every " + std::to_string(log.median_period_s()) +
                                  " s, but the first log's are every " + std::to_string(model.sample_period_s) + " s");
    const std::vector<double>* truth = log.column("true_payload_kg");
    if (!truth) throw std::invalid_argument(log.source + ": column 'true_payload_kg' is needed for training");
    const std::size_t log_index = static_cast<std::size_t>(&log - logs.data());
    const Pipeline pipeline(machine, probe, accel,
                            options.boom_force_offsets_N.empty() ? 0.0 : options.boom_force_offsets_N[log_index],
                            options.boom_force_gains.empty() ? 1.0 : options.boom_force_gains[log_index]);
    const std::vector<Estimate> est = run_pipeline(pipeline, log);
    const double t0 = log.time_s.front(), t1 = log.time_s.back();
    const double t_end = options.split == Split::Half ? t0 + 0.5 * (t1 - t0) : t1;
    // Validation: two contiguous blocks of the training span (rows next to each other are
    // nearly equal, so interleaved rows would not test anything).
    const double span = t_end - t0;
    const int blocks = 10;
    const int val_blocks = static_cast<int>(std::lround(options.validation_fraction * blocks));
    double last_change = t0;
    for (std::size_t i = 0; i < log.size(); ++i) {
      if (i > 0 && (*truth)[i] != (*truth)[i - 1]) last_change = log.time_s[i];
      if (log.time_s[i] > t_end) break;
      if (log.time_s[i] - last_change < options.settle_after_change_s) continue;
      if (est[i].status != EstimateStatus::Ok) continue;
      const int block = std::min(blocks - 1, static_cast<int>((log.time_s[i] - t0) / span * blocks));
      // Blocks 4 and 9 for the default 20 %: spread over the span, not only its end.
      bool val = false;
      for (int b = 0; b < val_blocks; ++b)
        if (block == (b + 1) * blocks / std::max(val_blocks, 1) - 1) val = true;
      rows.push_back(Row{est[i].features, (*truth)[i], val});
    }
  }
  std::size_t n_train = 0, n_val = 0;
  for (const Row& r : rows) (r.validation ? n_val : n_train)++;
  if (n_train < 10) {
    // Short logs reach this; say what was left out, so the user knows to give longer ones.
    std::ostringstream m;
    m << "training: " << n_train << " usable rows to fit (and " << n_val << " to validate), at least 10 needed; rows "
      << "within " << options.settle_after_change_s << " s of a log's start or of a change of true load, and rows the "
      << "estimator does not serve, are left out"
      << (options.split == Split::Half ? ", and only each log's first half is used (--split half)" : "");
    throw std::invalid_argument(m.str());
  }
  const std::size_t stride = std::max<std::size_t>(1, (n_train + n_val + options.max_rows - 1) / options.max_rows);

  const std::size_t k = model.features.size();
  auto feature = [&](const Row& r, std::size_t j) { return r.f[static_cast<std::size_t>(index(model.features[j]))]; };
  const auto base = static_cast<std::size_t>(index(residual_base(model)));
  auto target = [&](const Row& r) { return model.residual ? r.target - r.f[base] : r.target; };
  // Scaling from the training rows.
  model.input_scaling.assign(k, Range{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()});
  Range out{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (const Row& r : rows) {
    if (r.validation) continue;
    for (std::size_t j = 0; j < k; ++j) {
      model.input_scaling[j].min = std::min(model.input_scaling[j].min, feature(r, j));
      model.input_scaling[j].max = std::max(model.input_scaling[j].max, feature(r, j));
    }
    out.min = std::min(out.min, target(r));
    out.max = std::max(out.max, target(r));
  }
  if (!(out.max > out.min)) {  // a constant target (one payload): give the output a range around it
    out.min -= 1.0;
    out.max += 1.0;
  }
  const bool gated = model.rest_gate_mmps > 0.0;
  if (gated) {  // symmetric, so that unscaling is a pure gain and the gate multiplies it
    const double m = std::max(std::abs(out.min), std::abs(out.max));
    out = Range{-m, m};
  }
  auto gate = [&](const Row& r) {
    return gated ? rest_gate(r.f[static_cast<std::size_t>(index(Feature::BoomVelMmps))], model.rest_gate_mmps,
                             r.f[static_cast<std::size_t>(index(Feature::AccelActivity))], model.rest_gate_accel_mps2)
                 : 1.0;
  };
  model.output_scaling = out;

  Eigen::MatrixXd x((n_train + stride - 1) / stride, static_cast<Eigen::Index>(k));
  Eigen::VectorXd t(x.rows());
  Eigen::MatrixXd vx((n_val + stride - 1) / stride, static_cast<Eigen::Index>(k));
  Eigen::VectorXd vt(vx.rows());
  Eigen::VectorXd g(x.rows()), vg(vx.rows());
  Eigen::Index ti = 0, vi = 0;
  std::size_t seen_t = 0, seen_v = 0;
  for (const Row& r : rows) {
    std::size_t& seen = r.validation ? seen_v : seen_t;
    if (seen++ % stride != 0) continue;
    Eigen::MatrixXd& m = r.validation ? vx : x;
    Eigen::VectorXd& y = r.validation ? vt : t;
    Eigen::Index& at = r.validation ? vi : ti;
    for (std::size_t j = 0; j < k; ++j)
      m(at, static_cast<Eigen::Index>(j)) = model.input_scaling[j].to_unit(feature(r, j));
    y(at) = out.to_unit(target(r));
    (r.validation ? vg : g)(at) = gate(r);
    ++at;
  }
  x.conservativeResize(ti, Eigen::NoChange);
  t.conservativeResize(ti);
  vx.conservativeResize(vi, Eigen::NoChange);
  vt.conservativeResize(vi);
  g.conservativeResize(ti);
  vg.conservativeResize(vi);

  NetworkFitOptions fo = options.fit;
  fo.hidden = options.hidden.empty() ? method_hidden(options.method) : options.hidden;
  fo.weight_decay = options.weight_decay < 0.0 ? method_weight_decay(options.method) : options.weight_decay;
  const int ensemble = options.ensemble > 0 ? options.ensemble : method_ensemble(options.method);
  const double half_range = 0.5 * (out.max - out.min);
  // Every candidate seed fitted alike on the same rows; the ensemble's members are the ones
  // with the lowest validation error (every one when there are as many candidates as
  // members), stored in seed order so that the model does not depend on ties' order.
  const int candidates = options.seed_candidates > 0 ? options.seed_candidates : ensemble;
  // IsValid refuses validation_fraction 0 with a choice, but a fraction below 5 % rounds to no
  // validation block, and a block may have no usable row: without rows to choose by, the first
  // seeds would be kept and reported as chosen.
  if (candidates > ensemble && vx.rows() == 0) {
    std::ostringstream m;
    m << "training: seed_candidates " << candidates
      << ": the candidates are chosen by the validation error, and no training row is held out for it"
      << " (validation_fraction " << options.validation_fraction << ")";
    throw std::invalid_argument(m.str());
  }
  struct Candidate {
    std::uint64_t seed;
    std::vector<Layer> layers;
    NetworkFitSummary fit;
  };
  std::vector<Candidate> fitted;
  for (int c = 0; c < candidates; ++c) {
    NetworkFitOptions co = fo;
    co.seed = fo.seed + static_cast<std::uint64_t>(c);
    Candidate cand{co.seed, {}, {}};
    cand.layers = gated ? fit_network(x, t, vx, vt, co, &cand.fit, &g, &vg) : fit_network(x, t, vx, vt, co, &cand.fit);
    fitted.push_back(std::move(cand));
  }
  std::vector<double> candidate_rmse_kg;  // every candidate's validation rmse, in seed order
  for (const Candidate& c : fitted) candidate_rmse_kg.push_back(std::sqrt(c.fit.validation_mse) * half_range);
  std::vector<std::size_t> order(fitted.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  if (vx.rows() > 0)
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return fitted[a].fit.validation_mse < fitted[b].fit.validation_mse;
    });
  order.resize(static_cast<std::size_t>(ensemble));
  std::sort(order.begin(), order.end());
  NetworkFitSummary fs;
  std::vector<std::vector<Layer>> members;
  nlohmann::ordered_json member_json = nlohmann::ordered_json::array();
  std::vector<std::uint64_t> kept_seeds;
  for (std::size_t i : order) {
    const Candidate& c = fitted[i];
    members.push_back(c.layers);
    kept_seeds.push_back(c.seed);
    member_json.push_back({{"seed", c.seed},
                           {"iterations", c.fit.iterations},
                           {"best_iteration", c.fit.best_iteration},
                           {"train_rmse_kg", std::sqrt(c.fit.train_mse) * half_range},
                           {"validation_rmse_kg", candidate_rmse_kg[i]}});
  }
  if (members.size() == 1) {
    model.layers = members.front();
    fs = fitted[order.front()].fit;
  } else {
    model.layers = average_networks(members);
    auto network_mse = [&](const Eigen::MatrixXd& m, const Eigen::VectorXd& y, const Eigen::VectorXd& gain) {
      double sum = 0.0;
      for (Eigen::Index i = 0; i < m.rows(); ++i) {
        const double e = (gated ? gain(i) : 1.0) * evaluate_network(model.layers, m.row(i).transpose()) - y(i);
        sum += e * e;
      }
      return m.rows() > 0 ? sum / static_cast<double>(m.rows()) : 0.0;
    };
    fs.train_mse = network_mse(x, t, g);
    fs.validation_mse = network_mse(vx, vt, vg);
    fs.termination = "average of " + std::to_string(members.size()) + " networks";
  }
  if (fitted.size() > 1) {  // the work of every candidate, kept or not
    fs.iterations = fs.best_iteration = 0;
    fs.seconds = 0.0;
    for (const Candidate& c : fitted) {
      fs.iterations += c.fit.iterations;
      fs.best_iteration += c.fit.best_iteration;
      fs.seconds += c.fit.seconds;
    }
    if (members.size() == 1)
      fs.termination = "seed " + std::to_string(kept_seeds.front()) + " of " + std::to_string(fitted.size()) +
                       " by validation error; " + fs.termination;
  }
  nlohmann::ordered_json sources = nlohmann::ordered_json::array();
  for (const SensorLog& l : logs) sources.push_back(l.source);
  model.training = {{"optimizer", "ceres levenberg-marquardt"},
                    {"seed", fo.seed},
                    {"hidden", fo.hidden},
                    {"logs", sources},
                    {"split", options.split == Split::Half ? "half" : "none"},
                    {"rows", ti},
                    {"validation_rows", vi},
                    {"stride", stride},
                    {"iterations", fs.iterations},
                    {"best_iteration", fs.best_iteration},
                    {"train_rmse_kg", std::sqrt(fs.train_mse) * half_range},
                    {"validation_rmse_kg", std::sqrt(fs.validation_mse) * half_range},
                    {"termination", fs.termination}};
  if (fitted.size() > 1 || fo.weight_decay > 0.0) {
    model.training["ensemble"] = ensemble;
    model.training["seed_candidates"] = candidates;
    model.training["weight_decay"] = fo.weight_decay;
    model.training["members"] = member_json;
    model.training["candidate_validation_rmse_kg"] = candidate_rmse_kg;
  }
  if (summary) {
    summary->method = options.method;
    summary->logs = logs.size();
    summary->rows_used = static_cast<std::size_t>(ti);
    summary->rows_validation = static_cast<std::size_t>(vi);
    summary->stride = stride;
    summary->fit = fs;
    summary->member_seeds = kept_seeds;
    summary->candidate_validation_rmse_kg = candidate_rmse_kg;
    summary->train_rmse_kg = std::sqrt(fs.train_mse) * half_range;
    summary->validation_rmse_kg = std::sqrt(fs.validation_mse) * half_range;
  }
  // The weighing window: in the served output only, after the fit (the network is trained on
  // every row's own features as before).
  const double hold = options.hold_bucket_mmps >= 0.0 ? options.hold_bucket_mmps : method_hold_bucket_mmps(options.method);
  if (hold > 0.0) {
    model.hold_bucket_mmps = hold;
    model.hold_after_s = options.hold_after_s;
    model.hold_release_kg =
        options.hold_release_kg >= 0.0 ? options.hold_release_kg : 0.1 * machine.machine().full_scale_payload_kg;
    model.hold_persist_kg = options.hold_persist_kg >= 0.0
                                ? options.hold_persist_kg
                                : kDefaultHoldPersistFraction * machine.machine().full_scale_payload_kg;
    model.hold_persist_s = options.hold_persist_s;
    if (!(model.hold_persist_kg > 0.0 && model.hold_persist_s > 0.0)) model.hold_persist_kg = model.hold_persist_s = 0.0;
  }
  std::string invalid;
  if (!model.IsValid(&invalid)) throw std::logic_error("trained model invalid: " + invalid);
  return model;
}

}  // namespace zbar::estimator
