// Estimator cost: the double-precision online pipeline per row (target: 10^6 rows/s on one
// core), and training the reference study's 5x10x10x1 network on an hour of logs (target:
// under a minute).
#include <cmath>

#include <benchmark/benchmark.h>

#include "estimator/synthetic_log.hpp"
#include "zbar/estimator/evaluate.hpp"
#include "zbar/estimator/train.hpp"
#include "zbar/kinematics/machine_file.hpp"

namespace {

using namespace zbar;
using namespace zbar::estimator;

// `seconds` of rows every 15 ms: the boom swept over most of its stroke, the bucket
// rolled, payload stepping between loads, the specific force wobbling as on rough ground.
SensorLog synthetic_log(const Model& model, double seconds) {
  SensorLog log;
  log.source = "synthetic";
  log.has_accelerometer = true;
  auto& truth = log.extra["true_payload_kg"];
  const int n = static_cast<int>(seconds / 0.015);
  for (int i = 0; i < n; ++i) {
    const double t = i * 0.015;
    const double payload = 1000.0 * std::floor(std::fmod(t / 37.0, 6.0));
    const Vec2 f(1.5 * std::sin(2.1 * t), kStandardGravity + 1.2 * std::sin(9.0 * t));
    SensorRow r = zbar::test::held_row(model, 1600.0 + 400.0 * std::sin(0.31 * t), 1500.0 + 120.0 * std::sin(0.17 * t),
                                       payload, f);
    r.boom_head_kPa += 150.0 * std::sin(23.0 * t);  // friction- and bounce-like disturbance
    log.time_s.push_back(t);
    log.rows.push_back(r);
    log.lines.push_back(i + 2);
    truth.push_back(payload);
  }
  return log;
}

// One row of the log per iteration through the double pipeline, the log's rows in a loop.
void time_rows(benchmark::State& state, const Model& model, const EstimatorModel& em, const SensorLog& log) {
  const Pipeline p(model, em, true);
  PipelineState s = p.make_state();
  std::size_t i = 0;
  for (auto _ : state) {
    const Estimate e = p.update(log.rows[i], s);
    benchmark::DoNotOptimize(e.payload_kg);
    if (++i == log.size()) i = 0;
  }
  state.SetItemsProcessed(state.iterations());
}

// Each method as zbar train trains it: default with its own two averaged networks (the row of
// BM_PipelineDefaultEnsemble/2), dynamic-net with one.
void BM_Pipeline(benchmark::State& state, Method method) {
  const Model model = default_model();
  const SensorLog log = synthetic_log(model, 60.0);
  EstimatorModel em;
  if (has_network(method)) {
    TrainingOptions o;
    o.method = method;
    o.fit.max_iterations = 3;
    o.max_rows = 2000;
    em = train(model, {log}, o);
  } else {
    em = make_parameter_free_model(method, model.machine(), 1.0);
  }
  time_rows(state, model, em, log);
}
BENCHMARK_CAPTURE(BM_Pipeline, static, Method::Static);
BENCHMARK_CAPTURE(BM_Pipeline, hybrid_accel, Method::HybridAccel);
BENCHMARK_CAPTURE(BM_Pipeline, default, Method::Default);
BENCHMARK_CAPTURE(BM_Pipeline, dynamic, Method::Dynamic);
BENCHMARK_CAPTURE(BM_Pipeline, dynamic_net, Method::DynamicNet);

// default trained with --ensemble K (README, "Seed sensitivity"): one network of K x 4 hidden
// units, so the row's cost grows with K's tanh units.
void BM_PipelineDefaultEnsemble(benchmark::State& state) {
  const Model model = default_model();
  const SensorLog log = synthetic_log(model, 60.0);
  TrainingOptions o;
  o.method = Method::Default;
  o.fit.max_iterations = 3;
  o.max_rows = 2000;
  o.ensemble = static_cast<int>(state.range(0));
  const EstimatorModel em = train(model, {log}, o);
  time_rows(state, model, em, log);
}
BENCHMARK(BM_PipelineDefaultEnsemble)->Arg(1)->Arg(2)->Arg(3);

// The study's network (hybrid-accel, 6 inputs x 5x10x10x1) on an hour of rows (240,000;
// thinned to the default 60,000 training rows), split half, validation stopping.
void BM_TrainStudyNetworkOneHour(benchmark::State& state) {
  const Model model = default_model();
  const SensorLog log = synthetic_log(model, 3600.0);
  TrainingOptions o;
  o.method = Method::HybridAccel;
  o.split = Split::None;
  TrainingSummary s;
  for (auto _ : state) {
    const EstimatorModel em = train(model, {log}, o, &s);
    benchmark::DoNotOptimize(em.layers.size());
  }
  state.counters["rows"] = static_cast<double>(log.size());
  state.counters["training_rows"] = static_cast<double>(s.rows_used);
  state.counters["iterations"] = s.fit.iterations;
}
BENCHMARK(BM_TrainStudyNetworkOneHour)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
BENCHMARK_MAIN();
