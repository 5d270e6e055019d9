// The estimator firmware on the simulated ATmega2560 (simavr, 16 MHz), per method: exact
// AVR cycles per update (max, mean, p99 over a 20 s log of 1334 rows plus every extreme
// input), flash, SRAM and measured stack. The counters are the figures; the wall time is
// only simavr's own speed on this machine.
#include <filesystem>

#include <benchmark/benchmark.h>
#include <unistd.h>

#include "firmware_test_support.hpp"

namespace {

using namespace zbar;

std::vector<std::uint8_t> params_for(int method) {
  const Model model = default_model();
  if (method == 0) return test::static_params(model, true);
  if (method == 1) return test::static_params(model, false);
  if (method == 3) return test::eq1_params(model);
  if (method == 4) return firmware::export_parameter_set(model, test::hybrid_network(model), firmware::ExportOptions{});
  if (method == 5) return firmware::export_parameter_set(model, test::dynamic_model(model), firmware::ExportOptions{});
  if (method == 6) return firmware::export_parameter_set(model, test::dynamic_net(model), firmware::ExportOptions{});
  return firmware::export_parameter_set(model, test::residual_network(model), firmware::ExportOptions{});
}

void BM_FirmwareUpdate(benchmark::State& state) {
  const auto bytes = params_for(int(state.range(0)));
  const fxcore::Params p = firmware::read_parameter_header(bytes, "<bench>");
  test::SyntheticLogOptions o;
  o.payload_kg = 3945.0;
  o.duration_s = 20.0;
  firmware::CodedLog coded = firmware::to_codes(p, test::log_of(default_model(), o));
  for (const auto& c : test::extreme_codes(p)) coded.codes.push_back(c);
  firmware::LogRun run;
  for (auto _ : state) run = firmware::run_in_simavr(firmware::default_firmware_elf(), bytes, coded);
  const firmware::CycleStats st = firmware::cycle_stats(run.cycles);
  state.counters["updates"] = double(run.cycles.size());
  state.counters["cycles_max"] = double(st.max);
  state.counters["cycles_mean"] = st.mean;
  state.counters["cycles_p99"] = double(st.p99);
  state.counters["flash_B"] = double(run.resources.flash_bytes);
  state.counters["sram_B"] = double(run.resources.sram_bytes);
  state.counters["stack_B"] = double(run.resources.stack_bytes);
  state.counters["params_B"] = double(bytes.size());
  static const char* const kLabels[] = {"static", "static (f = g)", "static-based 6x10x10x1 residual network", "thesis-eq1",
                                        "hybrid-accel: 6x10x10x1 network on eq1_kg",
                                        "dynamic: 3-stage filter, 17x17 dynamic table",
                                        "dynamic-net: dynamic + 3x4x1 residual network"};
  state.SetLabel(kLabels[state.range(0)]);
}
BENCHMARK(BM_FirmwareUpdate)->DenseRange(0, 6)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
