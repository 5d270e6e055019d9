#pragma once
// Training the estimator's networks with Ceres' Levenberg-Marquardt (the reference study
// trained with Levenberg-Marquardt): tanh hidden layers, a linear output, inputs and output
// scaled to [-1, 1] by the training data's range, weights initialised from a seeded
// counter-based generator, stopping on held-out validation error. Deterministic for a seed
// (one thread).
//
// Units: features' own (see model.hpp), kg.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "zbar/estimator/evaluate.hpp"
#include "zbar/estimator/log.hpp"
#include "zbar/estimator/model.hpp"

namespace zbar::estimator {

// -------------------------------------------------------------- the network fit alone

struct NetworkFitOptions {
  std::vector<int> hidden{5, 10, 10};  // tanh layer widths; the output layer (1, linear) is added
  std::uint64_t seed = 1;
  int max_iterations = 200;  // Levenberg-Marquardt iterations
  int patience = 6;          // stop after this many iterations without a better validation error
  int rows_per_block = 64;   // residuals per Ceres residual block
  // L2 weight regularisation, per row: the fit minimises the mean squared scaled error plus
  // weight_decay times the sum of the squared weights (biases are not decayed), as one more
  // Ceres residual block sqrt(weight_decay * rows) * w. 0: none.
  double weight_decay = 0.0;
  bool IsValid(std::string* why) const;
};

struct NetworkFitSummary {
  int iterations = 0;
  int best_iteration = 0;
  double train_mse = 0.0;       // scaled units, at the best iteration
  double validation_mse = 0.0;  // scaled units; 0 when there is no validation set
  std::string termination;      // Ceres' message, or the validation stop
  double seconds = 0.0;
};

// Inputs and targets already scaled (rows = samples). Validation may be empty (then the fit
// runs until Ceres converges or max_iterations). Returns the layers, output layer last.
// gains (one per row, or null): the fit is of gain_i * network(x_i) to t_i (a gated residual).
std::vector<Layer> fit_network(const Eigen::MatrixXd& inputs, const Eigen::VectorXd& targets,
                               const Eigen::MatrixXd& validation_inputs, const Eigen::VectorXd& validation_targets,
                               const NetworkFitOptions& options, NetworkFitSummary* summary = nullptr,
                               const Eigen::VectorXd* gains = nullptr, const Eigen::VectorXd* validation_gains = nullptr);

// Forward pass of layers on one scaled input row (the arithmetic of Pipeline::network_output).
double evaluate_network(const std::vector<Layer>& layers, const Eigen::VectorXd& scaled_input);

// The average of networks of one shape (tanh hidden layers, a linear output) on the same
// scaled inputs, as one network: the first hidden layers stacked, later hidden layers block
// diagonal, the output layer's weights side by side divided by the count and its bias the
// members' mean. Its output equals the members' mean output to rounding, so the pipeline,
// the exporter and the fixed-point core run it as any other network (the served output clamps
// the average to the scaled range once: where a member alone is beyond it, the model is not
// the mean of the members' own clamped models). Throws
// std::invalid_argument when the members are empty or differ in shape.
std::vector<Layer> average_networks(const std::vector<std::vector<Layer>>& members);

// -------------------------------------------------------------- estimator training

enum class Split { Half, None };

struct TrainingOptions {
  Method method = Method::Default;
  // Empty: the method's own (ann3: boom_diff, boom_cyl, bucket_cyl; hybrid-velocity: + boom_vel,
  // eq1_kg; hybrid-accel: + accel_x; default and dynamic-net: dynamic_kg, boom_vel, boom_cyl; see method_features()).
  std::vector<Feature> features;
  std::vector<int> hidden;       // empty: the method's own (the study's 5x10x10; default 4)
  double input_cutoff_hz = -1.0;     // < 0: the method's own
  double velocity_cutoff_hz = -1.0;  // < 0: the method's own
  int input_filter_order = 0;        // input low-pass stages; 0: the method's own
  // A residual method's gate at rest (EstimatorModel::rest_gate_mmps), mm/s; 0: none.
  double rest_gate_mmps = 0.0;
  // ... also opened by the accelerometer's activity (EstimatorModel::rest_gate_accel_mps2); 0: not.
  double rest_gate_accel_mps2 = 0.0;
  // The weighing window the model carries (EstimatorModel::hold_bucket_mmps; not used in the
  // fit): hold_bucket_mmps < 0 is the method's own (default: 10 mm/s; every other method:
  // none), 0 none; hold_release_kg < 0: 10 % of the machine's full scale; hold_persist_kg < 0:
  // kDefaultHoldPersistFraction of full scale, with hold_persist_s (0 either: none).
  double hold_bucket_mmps = -1.0;
  double hold_after_s = 1.0;
  double hold_release_kg = -1.0;
  double hold_persist_kg = -1.0;
  double hold_persist_s = kDefaultHoldPersist_s;
  // One tare per log (tare.hpp: each log's boom force offset, N), or empty for none.
  std::vector<double> boom_force_offsets_N;
  // One span gain per log (tare.hpp; 1 for a tare without a span), or empty for none.
  std::vector<double> boom_force_gains;
  Split split = Split::Half;           // half: train on the first half of each log
  double validation_fraction = 0.2;    // of the training rows, in contiguous blocks, for stopping
  double settle_after_change_s = 3.0;  // rows after the start and each change of true load are left out
  std::size_t max_rows = 60000;        // training rows beyond this are thinned by a constant stride
  // The fit's own options; its hidden and weight_decay are replaced by this struct's hidden
  // and weight_decay (each the method's own unless set).
  NetworkFitOptions fit;
  // An ensemble: the seed_candidates networks of seeds fit.seed, fit.seed + 1, ... are fitted
  // alike, the `ensemble` of them with the lowest validation error are kept and averaged into
  // one network (average_networks: ensemble x the hidden widths). ensemble 0: the method's own
  // (method_ensemble: default 2, every other method 1). seed_candidates 0: as many as the
  // ensemble (every seed kept). ensemble 1 with more candidates is a choice of seed by the
  // validation error. No truth beyond the training rows' own.
  int ensemble = 0;
  int seed_candidates = 0;
  // L2 weight decay of the fit (NetworkFitOptions::weight_decay); < 0: the method's own
  // (method_weight_decay: default 1e-3, every other method 0).
  double weight_decay = -1.0;
  bool IsValid(std::string* why) const;
};

struct TrainingSummary {
  Method method = Method::Default;
  std::size_t logs = 0;
  std::size_t rows_used = 0, rows_validation = 0, stride = 1;
  // The served network's: an ensemble's mse is the average's; with more than one candidate,
  // iterations, best_iteration and seconds are every candidate's summed, kept or not (the work done).
  NetworkFitSummary fit;
  std::vector<std::uint64_t> member_seeds;         // the seeds kept, in the order they are stored
  std::vector<double> candidate_validation_rmse_kg;  // every candidate's, in seed order
  double train_rmse_kg = 0.0, validation_rmse_kg = 0.0;
  std::string BriefReport() const;
  std::string FullReport() const;
};

std::vector<Feature> method_features(Method m);
std::vector<int> method_hidden(Method m);
// default's: two networks averaged, with weight decay 1e-3 (README, "Seed sensitivity": the
// worst held-out run over training seeds 1 to 10, on the protocol's runs and on five fresh
// ones); every other method: one network, no decay.
int method_ensemble(Method m);
double method_weight_decay(Method m);
double method_input_cutoff_hz(Method m);
double method_velocity_cutoff_hz(Method m);
// The weighing window a trained model of the method carries (TrainingOptions::hold_bucket_mmps < 0),
// mm/s: default 10, every other method 0 (none).
double method_hold_bucket_mmps(Method m);

// Needs true_payload_kg in every log. Throws std::invalid_argument naming the log or option.
EstimatorModel train(const Model& machine, const std::vector<SensorLog>& logs, const TrainingOptions& options,
                     TrainingSummary* summary = nullptr);

}  // namespace zbar::estimator
