// Poses per second on one core. Lengths sweep the stroke rectangle so that nothing is
// constant-folded and the branch predictor sees realistic input.
#include <array>
#include <vector>

#include <benchmark/benchmark.h>

#include "zbar/kinematics/derivatives.hpp"
#include "zbar/kinematics/machine_file.hpp"
#include "zbar/kinematics/statics.hpp"

namespace {

std::vector<std::pair<double, double>> stroke_grid(const zbar::Model& m, int n) {
  std::vector<std::pair<double, double>> out;
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < n; ++k)
      out.emplace_back(m.boom_cylinder().retracted_mm + m.boom_cylinder().stroke_mm * i / (n - 1),
                       m.bucket_cylinder().retracted_mm + m.bucket_cylinder().stroke_mm * k / (n - 1));
  return out;
}

void BM_PosePositions(benchmark::State& state) {
  const zbar::Model model = zbar::default_model();
  const auto grid = stroke_grid(model, 32);
  zbar::PoseData<double> d;
  size_t i = 0;
  for (auto _ : state) {
    const auto& [lb, lk] = grid[i++ & 1023];
    benchmark::DoNotOptimize(zbar::solve_pose(model.geometry(), lb, lk, d));
    benchmark::DoNotOptimize(d.joints);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_PosePositions);

// Throughput when independent poses follow each other, as in a Monte Carlo sweep: the
// dyads' square roots and divisions of one pose overlap with the next one's.
void BM_PosePositionsIndependent4(benchmark::State& state) {
  const zbar::Model model = zbar::default_model();
  const auto grid = stroke_grid(model, 32);
  std::array<zbar::PoseData<double>, 4> d;
  size_t i = 0;
  for (auto _ : state) {
    for (int k = 0; k < 4; ++k) {
      const auto& [lb, lk] = grid[(i + static_cast<size_t>(k)) & 1023];
      benchmark::DoNotOptimize(zbar::solve_pose(model.geometry(), lb, lk, d[k]));
    }
    i += 4;
    benchmark::DoNotOptimize(d);
  }
  state.SetItemsProcessed(static_cast<int64_t>(4 * state.iterations()));
}
BENCHMARK(BM_PosePositionsIndependent4);

// A full pose: positions, rates, both cylinder forces and the lift capacity.
void BM_FullPose(benchmark::State& state) {
  const zbar::Model model = zbar::default_model();
  const auto grid = stroke_grid(model, 32);
  zbar::PoseData<double> d;
  size_t i = 0;
  for (auto _ : state) {
    const auto& [lb, lk] = grid[i++ & 1023];
    zbar::solve_pose(model.geometry(), lb, lk, d);
    zbar::solve_rates(model.geometry(), lb, lk, d);
    const auto f = zbar::cylinder_forces(model.machine(), d, 6750.0);
    double cap = 0.0;
    zbar::lift_capacity_kg(model, d, cap);
    benchmark::DoNotOptimize(f);
    benchmark::DoNotOptimize(cap);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_FullPose);

// The same outputs as BM_FullPose by the Monte Carlo engine's path: solve_load_rates
// computes only the CG rates that the statics read.
void BM_FullPoseLoadRates(benchmark::State& state) {
  const zbar::Model model = zbar::default_model();
  const auto grid = stroke_grid(model, 32);
  zbar::PoseData<double> d;
  size_t i = 0;
  for (auto _ : state) {
    const auto& [lb, lk] = grid[i++ & 1023];
    zbar::solve_pose(model.geometry(), lb, lk, d);
    zbar::solve_load_rates(model.geometry(), lb, lk, d);
    const auto f = zbar::cylinder_forces(model.machine(), d, 6750.0);
    double cap = 0.0;
    zbar::lift_capacity_kg(model, d, cap);
    benchmark::DoNotOptimize(f);
    benchmark::DoNotOptimize(cap);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_FullPoseLoadRates);

// Preparing a perturbed geometry: done once per Monte Carlo sample, not per pose.
void BM_PrepareGeometry(benchmark::State& state) {
  const zbar::Model model = zbar::default_model();
  zbar::BoreArray<double> bores;
  for (int b = 0; b < zbar::kBoreCount; ++b) bores[b] = model.bores()[b];
  for (auto _ : state) {
    bores[0].x() += 1e-12;
    auto g = zbar::prepare<double>(bores, model.machine(), model.branches());
    benchmark::DoNotOptimize(g);
  }
}
BENCHMARK(BM_PrepareGeometry);

void BM_PoseJacobian(benchmark::State& state) {
  const zbar::Model model = zbar::default_model();
  zbar::PoseJacobian jac;
  for (auto _ : state) {
    zbar::pose_jacobian(model, model.bores(), model.reference_boom_cyl_mm(), model.reference_bucket_cyl_mm(), 6750.0,
                        jac);
    benchmark::DoNotOptimize(jac);
  }
}
BENCHMARK(BM_PoseJacobian);

}  // namespace

BENCHMARK_MAIN();
