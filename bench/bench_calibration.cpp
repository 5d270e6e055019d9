// Calibration cost: one MAP fit with covariance and identifiability analysis, and one pose plan.
#include <benchmark/benchmark.h>

#include "zbar/calibration/calibrate.hpp"
#include "zbar/calibration/plan.hpp"
#include "zbar/calibration/prior.hpp"
#include "zbar/calibration/simulate.hpp"
#include "zbar/kinematics/machine_file.hpp"

namespace {

using namespace zbar;
using namespace zbar::calibration;

void BM_Calibrate(benchmark::State& state, bool points) {
  const Model prior = default_model();
  const Model truth = Model::create(perturb_machine(prior.machine(), 1, 3.0));
  SimulationOptions o;
  o.poses = static_cast<int>(state.range(0));
  o.points = points;
  o.angles = !points;
  o.boom_offset_mm = 2.5;
  o.bucket_offset_mm = -1.5;
  const MeasurementSet m = simulate_measurements(truth, prior, o);
  for (auto _ : state) {
    const CalibrationSummary s = calibrate(prior, m, CalibrationOptions{});
    benchmark::DoNotOptimize(s.condition_number);
  }
  state.counters["observations"] = static_cast<double>(m.observations.size());
}
BENCHMARK_CAPTURE(BM_Calibrate, points_D_to_I, true)->Arg(12)->Arg(48)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Calibrate, angles, false)->Arg(12)->Unit(benchmark::kMillisecond);

void BM_Plan(benchmark::State& state) {
  const Model prior = default_model();
  PlanOptions o;
  o.poses = 12;
  for (auto _ : state) benchmark::DoNotOptimize(plan_poses(prior, o).log_det_gain);
}
BENCHMARK(BM_Plan)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
