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
  std::vector<SensorLog> logs{sweep_log(model, 0.0, 40.0, 0.0), sweep_log(model, 4000.0, 40.0, 1.0)};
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

}  // namespace
}  // namespace zbar::estimator
