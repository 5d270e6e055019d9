#include <algorithm>
#include <cmath>

#include <limits>

#include <gtest/gtest.h>

#include "synthetic_log.hpp"
#include "zbar/estimator/ambiguity.hpp"
#include "zbar/estimator/train.hpp"
#include "zbar/kinematics/machine_file.hpp"

namespace zbar::estimator {
namespace {

// A held machine swept slowly over the boom stroke with a few payloads, written as a log.
SensorLog sweep_log(const Model& model, double payload_kg, double seconds, double phase) {
  std::string csv =
      "time_s,boom_rod_kPa,boom_head_kPa,boom_pos_pct,bucket_rod_kPa,bucket_head_kPa,bucket_pos_pct,accel_x_mps2,"
      "accel_y_mps2,true_payload_kg\n";
  char line[256];
  for (int i = 0; static_cast<double>(i) * 0.015 < seconds; ++i) {
    const double t = i * 0.015;
    const double lb = 1500.0 + 350.0 * std::sin(0.2 * t + phase);
    const double lk = 1500.0 + 100.0 * std::sin(0.13 * t);
    const SensorRow r = zbar::test::held_row(model, lb, lk, payload_kg);
    std::snprintf(line, sizeof line, "%.3f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.1f\n", t, r.boom_rod_kPa,
                  r.boom_head_kPa, r.boom_pos_pct, r.bucket_rod_kPa, r.bucket_head_kPa, r.bucket_pos_pct,
                  r.accel_x_mps2, r.accel_y_mps2, payload_kg);
    csv += line;
  }
  return parse_log(csv, "sweep-" + std::to_string(static_cast<int>(payload_kg)) + ".csv");
}

// The training tests' runs: two sweeps, empty and at 4000 kg.
std::vector<SensorLog> two_sweeps(const Model& model) {
  return {sweep_log(model, 0.0, 40.0, 0.0), sweep_log(model, 4000.0, 40.0, 1.0)};
}
// A short training of `method` on 1500 rows: these tests check what is stored, not the fit.
TrainingOptions short_training(Method method, int max_iterations) {
  TrainingOptions o;
  o.method = method;
  o.fit.max_iterations = max_iterations;
  o.max_rows = 1500;
  return o;
}

// Levenberg-Marquardt on x*y: a smooth target a small network fits well.
TEST(FitNetwork, LearnsAProductAndIsDeterministic) {
  Eigen::MatrixXd x(121, 2);
  Eigen::VectorXd t(121);
  int k = 0;
  for (int a = 0; a <= 10; ++a)
    for (int b = 0; b <= 10; ++b, ++k) {
      x(k, 0) = a / 5.0 - 1.0;
      x(k, 1) = b / 5.0 - 1.0;
      t(k) = a * b / 50.0 - 1.0;
    }
  NetworkFitOptions o;
  o.hidden = {6};
  o.max_iterations = 100;
  NetworkFitSummary s;
  const auto layers = fit_network(x, t, Eigen::MatrixXd(0, 2), Eigen::VectorXd(0), o, &s);
  EXPECT_LT(s.train_mse, 1e-4);
  const auto again = fit_network(x, t, Eigen::MatrixXd(0, 2), Eigen::VectorXd(0), o);
  EXPECT_EQ(layers[0].weights, again[0].weights);
  EXPECT_EQ(layers[1].biases, again[1].biases);
  o.seed = 2;
  const auto other = fit_network(x, t, Eigen::MatrixXd(0, 2), Eigen::VectorXd(0), o);
  EXPECT_NE(layers[0].weights, other[0].weights);
}

// A residual model on exact static data learns (nearly) nothing to add, and the trained
// model runs through the same pipeline: the training path end to end, kept tiny.
TEST(Train, ResidualModelOnExactStaticsStaysExact) {
  const Model model = default_model();
  const std::vector<SensorLog> logs = two_sweeps(model);
  TrainingOptions o;
  o.method = Method::Default;
  o.hidden = {3};
  o.fit.max_iterations = 20;
  o.max_rows = 2000;
  TrainingSummary s;
  const EstimatorModel em = train(model, logs, o, &s);
  EXPECT_TRUE(em.residual);
  EXPECT_EQ(em.geometry_hash, geometry_hash(model.machine()));
  // default's weighing window: 10 mm/s, 1 s, released by 10 % of full scale; no other method's.
  EXPECT_EQ(em.hold_bucket_mmps, 10.0);
  EXPECT_EQ(em.hold_after_s, 1.0);
  EXPECT_DOUBLE_EQ(em.hold_release_kg, 0.1 * model.machine().full_scale_payload_kg);
  EXPECT_DOUBLE_EQ(em.hold_persist_kg, kDefaultHoldPersistFraction * model.machine().full_scale_payload_kg);
  EXPECT_EQ(em.hold_persist_s, kDefaultHoldPersist_s);
  EXPECT_EQ(method_hold_bucket_mmps(Method::DynamicNet), 0.0);
  EXPECT_GT(s.rows_validation, 0u);
  EXPECT_LE(s.rows_used + s.rows_validation, 2100u);
  const Pipeline p(model, em, true);
  const SensorLog test = sweep_log(model, 2500.0, 20.0, 2.0);
  const auto est = run_pipeline(p, test);
  const Scores sc = score(test, est, 6750.0);
  EXPECT_LT(sc.all.p95_abs_kg, 30.0);
  // Deterministic for a seed: the same bytes.
  EXPECT_EQ(to_json_text(train(model, logs, o)), to_json_text(em));
}

TEST(Train, RefusesLogsWithoutTruth) {
  const Model model = default_model();
  const SensorLog log = parse_log(
      "time_s,boom_rod_kPa,boom_head_kPa,boom_pos_pct,bucket_rod_kPa,bucket_head_kPa,bucket_pos_pct\n0,1,2,3,4,5,6\n"
      "0.015,1,2,3,4,5,6\n",
      "bare.csv");
  TrainingOptions o;
  o.method = Method::Ann3;
  EXPECT_THROW(train(model, {log}, o), std::invalid_argument);
}

// The reference study's chapter 6: x*y on the 121 integer pairs of 0..10, tested on the 0.1
// grid, then with the non-unique pair (5,5) -> 50 added; the detector finds exactly that pair.
TEST(Ambiguity, TheStudysProductExperiment) {
  std::string csv = "x,y,product\n";
  for (int a = 0; a <= 10; ++a)
    for (int b = 0; b <= 10; ++b) csv += std::to_string(a) + "," + std::to_string(b) + "," + std::to_string(a * b) + "\n";
  const NumericTable clean = parse_table(csv, "xy.csv");
  const std::string dirty_csv = csv + "5,5,50\n";
  const NumericTable dirty = parse_table(dirty_csv, "xy.csv");
  const AmbiguityReport none = find_ambiguity(clean, {"x", "y"}, "product");
  EXPECT_EQ(none.pair_count, 0u);
  const AmbiguityReport r = find_ambiguity(dirty, {"x", "y"}, "product");
  ASSERT_EQ(r.pair_count, 1u);
  EXPECT_EQ(r.pairs[0].line_a, 2 + 5 * 11 + 5);  // "5,5,25"
  EXPECT_EQ(r.pairs[0].line_b, 123);              // "5,5,50"
  EXPECT_EQ(r.ambiguous_rows, 2u);

  auto fit = [](const NumericTable& t) {
    const auto& xs = t.column("x");
    Eigen::MatrixXd x(static_cast<Eigen::Index>(xs.size()), 2);
    Eigen::VectorXd y(x.rows());
    for (Eigen::Index i = 0; i < x.rows(); ++i) {
      x(i, 0) = xs[static_cast<std::size_t>(i)] / 5.0 - 1.0;
      x(i, 1) = t.column("y")[static_cast<std::size_t>(i)] / 5.0 - 1.0;
      y(i) = t.column("product")[static_cast<std::size_t>(i)] / 50.0 - 1.0;
    }
    NetworkFitOptions o;
    o.hidden = {10};
    o.seed = 1;
    o.max_iterations = 200;  // the study's 200 epochs
    const auto layers = fit_network(x, y, Eigen::MatrixXd(0, 2), Eigen::VectorXd(0), o);
    double sum = 0.0;
    int n = 0;
    for (int a = 0; a <= 100; ++a)
      for (int b = 0; b <= 100; ++b, ++n) {
        const Eigen::Vector2d in(a / 50.0 - 1.0, b / 50.0 - 1.0);
        sum += std::abs(50.0 * (evaluate_network(layers, in) + 1.0) - (a / 10.0) * (b / 10.0));
      }
    return sum / n;
  };
  const double mean_clean = fit(clean), mean_dirty = fit(dirty);
  std::printf("x*y on the 0.1 grid: mean |error| %.4f unique, %.4f with (5,5)->50 (study: 0.047, 0.7138)\n",
              mean_clean, mean_dirty);
  EXPECT_LT(mean_clean, 0.1);
  EXPECT_GT(mean_dirty, 0.3);
  EXPECT_GT(mean_dirty, 10.0 * mean_clean);
}

// The weighing window's options name the offending value.
TEST(Train, WindowOptionsNameTheOffendingValue) {
  TrainingOptions o;
  o.method = Method::Default;
  std::string why;
  ASSERT_TRUE(o.IsValid(&why)) << why;
  o.hold_bucket_mmps = std::nan("");
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("hold_bucket_mmps nan"), std::string::npos) << why;
  o.hold_bucket_mmps = -1.0;
  o.hold_release_kg = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("hold_release_kg inf"), std::string::npos) << why;
  o.hold_release_kg = -1.0;
  o.hold_after_s = 61.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("hold_after_s 61"), std::string::npos) << why;
  o.hold_after_s = 1.0;
  o.hold_persist_kg = std::nan("");
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("hold_persist_kg nan"), std::string::npos) << why;
  o.hold_persist_kg = -1.0;
  o.hold_persist_s = -0.5;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("hold_persist_s -0.5"), std::string::npos) << why;
}


// Networks of one shape with weights drawn from a fixed sequence (no training): the average
// network's output is the members' mean to rounding, for one and for two hidden layers.
TEST(AverageNetworks, IsTheMeanOfItsMembers) {
  for (const std::vector<int>& widths : {std::vector<int>{3, 4, 1}, std::vector<int>{3, 5, 2, 1}}) {
    std::vector<std::vector<Layer>> members;
    double v = 0.3;
    auto next = [&v] { return v = std::fmod(v * 7.31 + 0.17, 2.0) - 1.0; };
    for (int k = 0; k < 3; ++k) {
      std::vector<Layer> net;
      for (std::size_t l = 1; l < widths.size(); ++l) {
        Layer layer;
        layer.weights.resize(widths[l], widths[l - 1]);
        layer.biases.resize(widths[l]);
        for (Eigen::Index i = 0; i < layer.weights.size(); ++i) layer.weights.data()[i] = next();
        for (Eigen::Index i = 0; i < layer.biases.size(); ++i) layer.biases(i) = next();
        layer.activation = l + 1 == widths.size() ? Activation::Linear : Activation::Tanh;
        net.push_back(std::move(layer));
      }
      members.push_back(std::move(net));
    }
    const std::vector<Layer> avg = average_networks(members);
    ASSERT_EQ(avg.size(), widths.size() - 1);
    EXPECT_EQ(avg.front().weights.rows(), 3 * widths[1]);
    EXPECT_EQ(avg.back().weights.cols(), 3 * widths[widths.size() - 2]);
    for (int r = 0; r < 50; ++r) {
      const Eigen::Vector3d x(next(), next(), next());
      double mean = 0.0;
      for (const auto& m : members) mean += evaluate_network(m, x) / 3.0;
      EXPECT_NEAR(evaluate_network(avg, x), mean, 1e-14);
    }
  }
  auto one = std::vector<std::vector<Layer>>{};
  EXPECT_THROW(average_networks(one), std::invalid_argument);
  Layer out;
  out.weights = Eigen::MatrixXd::Ones(1, 2);
  out.biases = Eigen::VectorXd::Zero(1);
  out.activation = Activation::Linear;
  Layer other = out;
  other.weights = Eigen::MatrixXd::Ones(1, 3);
  EXPECT_THROW(average_networks({{out}, {other}}), std::invalid_argument);
}

// An ensemble trained on logs: the stored network is the average of the single-seed models
// of seeds s, s + 1, s + 2 trained alike (the same rows, the same scaling), deterministic,
// and it survives the model file's round trip; a choice of seeds keeps the candidates with
// the lowest validation error.
TEST(Train, EnsembleIsTheAverageOfItsSeedsModels) {
  const Model model = default_model();
  const std::vector<SensorLog> logs = two_sweeps(model);
  TrainingOptions o = short_training(Method::Default, 15);
  o.hold_bucket_mmps = 0.0;  // the window's release compares each model's own estimates
  o.weight_decay = 0.0;
  o.ensemble = 1;  // default's own is 2
  std::vector<EstimatorModel> singles;
  for (std::uint64_t s = 4; s < 7; ++s) {
    o.fit.seed = s;
    singles.push_back(train(model, logs, o));
  }
  o.fit.seed = 4;
  o.ensemble = 3;
  TrainingSummary summary;
  const EstimatorModel em = train(model, logs, o, &summary);
  ASSERT_EQ(em.layers.size(), 2u);
  EXPECT_EQ(em.layers[0].weights.rows(), 12);  // 3 x default's 4
  EXPECT_EQ(summary.member_seeds, (std::vector<std::uint64_t>{4, 5, 6}));
  EXPECT_EQ(em.training["ensemble"], 3);
  ASSERT_EQ(em.training["members"].size(), 3u);
  for (std::size_t j = 0; j < em.input_scaling.size(); ++j) {
    EXPECT_EQ(em.input_scaling[j].min, singles[0].input_scaling[j].min);
    EXPECT_EQ(em.input_scaling[j].max, singles[0].input_scaling[j].max);
  }
  for (int r = 0; r < 40; ++r) {
    const Eigen::Vector3d x(std::sin(r * 0.7), std::cos(r * 1.3), std::sin(r * 2.1 + 0.4));
    double mean = 0.0;
    for (const EstimatorModel& s : singles) mean += evaluate_network(s.layers, x) / 3.0;
    EXPECT_NEAR(evaluate_network(em.layers, x), mean, 1e-13);
  }
  // And so are the served estimates, row by row, through the pipeline.
  const SensorLog test = sweep_log(model, 2500.0, 10.0, 2.0);
  const auto est = run_pipeline(Pipeline(model, em, true), test);
  std::vector<std::vector<Estimate>> each;
  for (const EstimatorModel& s : singles) each.push_back(run_pipeline(Pipeline(model, s, true), test));
  for (std::size_t i = 0; i < est.size(); i += 37) {
    ASSERT_EQ(est[i].status, EstimateStatus::Ok);
    const double mean = (each[0][i].payload_kg + each[1][i].payload_kg + each[2][i].payload_kg) / 3.0;
    EXPECT_NEAR(est[i].payload_kg, mean, 1e-8) << "row " << i;
  }
  EXPECT_EQ(to_json_text(train(model, logs, o)), to_json_text(em));
  const EstimatorModel back = parse_model_json(to_json_text(em), "round-trip.json");
  EXPECT_EQ(to_json_text(back), to_json_text(em));
  ASSERT_EQ(back.layers.size(), em.layers.size());
  EXPECT_EQ(back.layers[0].weights, em.layers[0].weights);
  EXPECT_EQ(back.layers[1].weights, em.layers[1].weights);

  // Two of four candidates (seeds 4..7): the two with the lowest validation error, in seed order.
  o.ensemble = 2;
  o.seed_candidates = 4;
  const EstimatorModel picked = train(model, logs, o, &summary);
  ASSERT_EQ(summary.candidate_validation_rmse_kg.size(), 4u);
  std::vector<std::uint64_t> best{4, 5, 6, 7};
  std::stable_sort(best.begin(), best.end(), [&](std::uint64_t a, std::uint64_t b) {
    return summary.candidate_validation_rmse_kg[a - 4] < summary.candidate_validation_rmse_kg[b - 4];
  });
  best.resize(2);
  std::sort(best.begin(), best.end());
  EXPECT_EQ(summary.member_seeds, best);
  EXPECT_EQ(picked.layers[0].weights.rows(), 8);

  // A validation fraction below 5 % holds out no block: there is nothing to choose by, so the
  // choice is refused rather than the first seeds kept and reported as chosen.
  o.validation_fraction = 0.04;
  ASSERT_TRUE(o.IsValid(nullptr));
  try {
    train(model, logs, o);
    ADD_FAILURE() << "a choice of seeds without validation rows was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("seed_candidates 4: the candidates are chosen by the validation error"),
              std::string::npos)
        << e.what();
  }
  o.seed_candidates = 0;  // every seed kept: no choice, no validation rows needed
  EXPECT_EQ(train(model, logs, o).layers[0].weights.rows(), 8);
}

// A gated residual (rest_gate_mmps) with a choice of seeds: the gate multiplies the averaged
// network as it multiplied each member in its fit, so the served estimates are the mean of the
// kept seeds' own gated models row by row, and the average's reported errors (computed with the
// gate) are no worse than the worse kept member's (the squared error is convex).
TEST(Train, GatedEnsembleOfChosenSeedsIsTheMeanOfTheirGatedModels) {
  const Model model = default_model();
  const std::vector<SensorLog> logs = two_sweeps(model);
  TrainingOptions o = short_training(Method::Default, 15);
  o.hold_bucket_mmps = 0.0;
  o.weight_decay = 1e-3;
  o.rest_gate_mmps = 20.0;
  o.fit.seed = 4;
  o.ensemble = 2;
  o.seed_candidates = 3;
  TrainingSummary summary;
  const EstimatorModel em = train(model, logs, o, &summary);
  ASSERT_EQ(summary.member_seeds.size(), 2u);
  ASSERT_EQ(summary.candidate_validation_rmse_kg.size(), 3u);
  EXPECT_EQ(em.rest_gate_mmps, 20.0);
  ASSERT_EQ(em.training["members"].size(), 2u);
  double worst_train = 0.0, worst_validation = 0.0;
  for (const auto& m : em.training["members"]) {
    worst_train = std::max(worst_train, m["train_rmse_kg"].get<double>());
    worst_validation = std::max(worst_validation, m["validation_rmse_kg"].get<double>());
  }
  EXPECT_LE(summary.train_rmse_kg, worst_train * (1.0 + 1e-12));
  EXPECT_LE(summary.validation_rmse_kg, worst_validation * (1.0 + 1e-12));
  EXPECT_GT(summary.validation_rmse_kg, 0.0);
  o.ensemble = 1;
  o.seed_candidates = 0;
  std::vector<EstimatorModel> singles;
  for (std::uint64_t seed : summary.member_seeds) {
    o.fit.seed = seed;
    singles.push_back(train(model, logs, o));
  }
  const SensorLog test = sweep_log(model, 2500.0, 10.0, 2.0);
  const auto est = run_pipeline(Pipeline(model, em, true), test);
  const auto a = run_pipeline(Pipeline(model, singles[0], true), test);
  const auto b = run_pipeline(Pipeline(model, singles[1], true), test);
  // The served output clamps the network's to [-1, 1] (the scaled range): the average is
  // clamped once, each single model on its own, so rows where a member is beyond the range
  // are compared before the clamp only.
  int compared = 0, moving = 0;
  for (std::size_t i = 0; i < est.size(); i += 13) {
    ASSERT_EQ(est[i].status, EstimateStatus::Ok);
    Eigen::VectorXd u(3);
    for (int j = 0; j < 3; ++j)
      u(j) = std::clamp(em.input_scaling[j].to_unit(est[i].features[static_cast<std::size_t>(index(em.features[j]))]),
                        -1.0, 1.0);
    const double ua = evaluate_network(singles[0].layers, u), ub = evaluate_network(singles[1].layers, u);
    EXPECT_NEAR(evaluate_network(em.layers, u), 0.5 * (ua + ub), 1e-13) << "row " << i;
    if (std::abs(ua) > 1.0 || std::abs(ub) > 1.0) continue;
    ++compared;
    EXPECT_NEAR(est[i].payload_kg, 0.5 * (a[i].payload_kg + b[i].payload_kg), 1e-8) << "row " << i;
    moving += std::abs(a[i].payload_kg - b[i].payload_kg) > 1e-6;
  }
  EXPECT_GT(compared, 20);
  EXPECT_GT(moving, 0) << "the members must differ somewhere for the mean to be tested";
}

// default's own training (README, "Seed sensitivity"): two networks averaged, with weight
// decay 1e-3; dynamic-net, the same design, one network without decay; set values win.
TEST(Train, DefaultAveragesTwoDecayedNetworksOfItsOwn) {
  EXPECT_EQ(method_ensemble(Method::Default), 2);
  EXPECT_EQ(method_weight_decay(Method::Default), 1e-3);
  EXPECT_EQ(method_ensemble(Method::DynamicNet), 1);
  EXPECT_EQ(method_weight_decay(Method::DynamicNet), 0.0);
  const Model model = default_model();
  const std::vector<SensorLog> logs = two_sweeps(model);
  TrainingOptions o = short_training(Method::Default, 10);
  const EstimatorModel own = train(model, logs, o);
  ASSERT_EQ(own.layers.size(), 2u);
  EXPECT_EQ(own.layers[0].weights.rows(), 8);
  EXPECT_EQ(own.training["ensemble"], 2);
  EXPECT_EQ(own.training["weight_decay"], 1e-3);
  o.ensemble = 2;
  o.weight_decay = 1e-3;
  EXPECT_EQ(to_json_text(train(model, logs, o)), to_json_text(own));
  o.ensemble = 1;
  o.weight_decay = 0.0;
  const EstimatorModel single = train(model, logs, o);
  EXPECT_EQ(single.layers[0].weights.rows(), 4);
  EXPECT_FALSE(single.training.contains("ensemble"));
  o = short_training(Method::DynamicNet, 10);
  EXPECT_EQ(train(model, logs, o).layers[0].weights.rows(), 4);
}

// Weight decay shrinks the weights (not fitted any worse than it must be: the data term
// is what the validation stop watches), and the options name the offending value.
TEST(Train, WeightDecayShrinksTheWeightsAndOptionsAreChecked) {
  const Model model = default_model();
  const std::vector<SensorLog> logs = two_sweeps(model);
  TrainingOptions o = short_training(Method::Default, 30);
  o.fit.patience = 30;
  o.ensemble = 1;
  o.weight_decay = 0.0;  // default's own is 1e-3
  auto weights2 = [](const EstimatorModel& m) {
    double s = 0.0;
    for (const Layer& l : m.layers) s += l.weights.squaredNorm();
    return s;
  };
  const double plain = weights2(train(model, logs, o));
  o.weight_decay = 1e-2;
  const EstimatorModel decayed = train(model, logs, o);
  EXPECT_LT(weights2(decayed), 0.5 * plain);
  EXPECT_EQ(decayed.training["weight_decay"], 1e-2);

  std::string why;
  o.weight_decay = 1.5;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_EQ(why.rfind("weight_decay: 1.5", 0), 0u) << why;
  o.weight_decay = std::nan("");
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("weight_decay: nan"), std::string::npos) << why;
  o.weight_decay = -1.0;  // the method's own
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.fit.weight_decay = -0.5;  // the fit alone refuses what the training options read as "the method's own"
  EXPECT_FALSE(o.fit.IsValid(&why));
  EXPECT_EQ(why.rfind("weight_decay: -0.5", 0), 0u) << why;
  o.fit.weight_decay = 0.0;
  o.ensemble = -1;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_EQ(why.rfind("ensemble: -1 networks", 0), 0u) << why;
  o.ensemble = 0;  // the method's own
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.ensemble = 9;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_EQ(why.rfind("ensemble: 9 networks", 0), 0u) << why;
  o.ensemble = 3;
  o.seed_candidates = 2;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_EQ(why.rfind("seed_candidates: 2;", 0), 0u) << why;
  o.seed_candidates = 4;
  o.validation_fraction = 0.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("validation_fraction is 0"), std::string::npos) << why;
  o.validation_fraction = 0.2;
  o.seed_candidates = 0;
  o.hidden = {100};
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_EQ(why.rfind("ensemble: 3 networks of 100 units make a layer of 300 units, wider than 256", 0), 0u) << why;
  o.ensemble = 0;  // default's own two: the widths are what was set
  o.hidden = {200};
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_EQ(why.rfind("hidden: 2 networks", 0), 0u) << why;
  o.hidden = {4, 0};
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_EQ(why, "hidden: layer width 0 must be 1 to 256");
  o.hidden.clear();
  EXPECT_TRUE(o.IsValid(&why)) << why;
}

}  // namespace
}  // namespace zbar::estimator
