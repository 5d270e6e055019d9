// The virtual loader's speed: one 60 s run (4001 rows at 15 ms) of each scenario that
// lasts 60 s, the rows sent to a sink that keeps nothing. Aim: under 1 s on one core.
#include <string>

#include <benchmark/benchmark.h>

#include "zbar/kinematics/machine_file.hpp"
#include "zbar/simulation/simulate.hpp"

namespace {

void run_scenario(benchmark::State& state, const std::string& name) {
  const zbar::Model model = zbar::default_model();
  const zbar::simulation::Scenario scenario =
      zbar::simulation::load_scenario(std::string(ZBAR_EXAMPLES_DIR) + "/runs/" + name + ".toml");
  zbar::simulation::SimulationOptions o;
  o.payload_kg = 3945.0;
  long rows = 0, steps = 0;
  for (auto _ : state) {
    const auto s = zbar::simulation::simulate(model, scenario, o, [&](const zbar::simulation::LogRow& r) {
      benchmark::DoNotOptimize(r.data());
    });
    rows = s.rows;
    steps = s.integrator.accepted_steps;
  }
  state.counters["rows"] = static_cast<double>(rows);
  state.counters["steps"] = static_cast<double>(steps);
  state.counters["simulated_s"] = scenario.duration_s();
}

void BM_Transport60s(benchmark::State& state) { run_scenario(state, "transport"); }
void BM_TransportRaiseLower60s(benchmark::State& state) { run_scenario(state, "transport-raise-lower"); }

}  // namespace

BENCHMARK(BM_Transport60s)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_TransportRaiseLower60s)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_MAIN();
