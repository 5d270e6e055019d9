// Estimator models (zbar estimate, export-estimator and firmware-run's --model). A file is
// refused with ModelFileError, or read into a model that to_json_text writes and
// parse_model_json reads back the same, and that runs: a pipeline on the reference machine
// takes it, and over a fixed log (rows of a virtual-loader run: parked, raising, carrying,
// both ends of the strokes) every row it serves has a finite payload and finite features.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string_view>

#include "zbar/estimator/log.hpp"
#include "zbar/estimator/model.hpp"
#include "zbar/estimator/pipeline.hpp"
#include "zbar/kinematics/machine_file.hpp"

namespace {

using namespace zbar::estimator;

void require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz_estimator_model: %s\n", what);
    __builtin_trap();
  }
}

constexpr std::string_view kLog =
    "time_s,boom_rod_kPa,boom_head_kPa,boom_pos_pct,bucket_rod_kPa,bucket_head_kPa,bucket_pos_pct,accel_x_mps2,"
    "accel_y_mps2\n"
    "5.970,976.6,8837.9,18.10,390.6,2500.0,44.90,-0.0766,9.7779\n"
    "10.470,986.3,8994.1,40.10,537.1,1972.7,45.00,0.0000,9.7588\n"
    "10.485,986.3,8994.1,40.20,537.1,1972.7,45.00,0.0000,9.7588\n"
    "10.500,986.3,8994.1,40.20,537.1,1972.7,45.00,0.0000,9.7588\n"
    "10.515,986.3,9003.9,40.30,537.1,1972.7,45.00,0.0000,9.7588\n"
    "22.470,175.8,8271.5,57.70,703.1,1582.0,45.00,-0.0479,9.7971\n"
    "22.485,166.0,8271.5,57.70,703.1,1591.8,45.00,-0.0479,9.7971\n"
    "44.970,322.3,8584.0,55.80,664.1,1640.6,45.00,0.0096,9.7588\n"
    "44.985,322.3,8593.8,55.90,664.1,1640.6,45.00,0.0000,9.7588\n"
    "67.470,673.8,9804.7,42.40,498.0,2128.9,45.00,-0.2011,10.1897\n"
    "67.485,673.8,9707.0,42.50,498.0,2119.1,45.00,-0.2777,10.1227\n"
    "67.500,0.0,0.0,0.00,0.0,0.0,0.00,0.0000,0.0000\n"
    "67.515,37500.0,37500.0,100.00,37500.0,37500.0,100.00,39.2266,-39.2266\n"
    "67.530,-2500.0,-2500.0,-5.00,-2500.0,-2500.0,-5.00,-39.2266,39.2266\n";

bool same(const EstimatorModel& a, const EstimatorModel& b) {
  bool s = a.method == b.method && a.machine_name == b.machine_name && a.geometry_hash == b.geometry_hash &&
           a.sample_period_s == b.sample_period_s && a.input_cutoff_hz == b.input_cutoff_hz &&
           a.velocity_cutoff_hz == b.velocity_cutoff_hz && a.residual == b.residual && a.features == b.features &&
           a.input_scaling.size() == b.input_scaling.size() && a.output_scaling.min == b.output_scaling.min &&
           a.output_scaling.max == b.output_scaling.max && a.layers.size() == b.layers.size() &&
           a.training == b.training;
  for (std::size_t i = 0; s && i < a.input_scaling.size(); ++i)
    s = a.input_scaling[i].min == b.input_scaling[i].min && a.input_scaling[i].max == b.input_scaling[i].max;
  for (std::size_t i = 0; s && i < a.layers.size(); ++i)
    s = a.layers[i].weights == b.layers[i].weights && a.layers[i].biases == b.layers[i].biases &&
        a.layers[i].activation == b.layers[i].activation;
  return s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const zbar::Model machine = zbar::default_model();
  static const SensorLog log = parse_log(kLog, "fixed.csv");
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  EstimatorModel model;
  try {
    model = parse_model_json(text, "fuzz.json");
  } catch (const ModelFileError&) {
    return 0;
  }
  std::string why;
  require(model.IsValid(&why), "parse_model_json returned a model IsValid refuses");
  try {
    require(same(model, parse_model_json(to_json_text(model), "fuzz-roundtrip.json")),
            "to_json_text does not read back to the same model");
  } catch (const ModelFileError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    require(false, "the model written back is refused");
  }
  std::optional<Pipeline> pipeline;
  try {
    pipeline.emplace(machine, model, /*accelerometer=*/true);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "%s\n", e.what());
    require(false, "a pipeline refuses a model the reader took");
  }
  PipelineState state = pipeline->make_state();
  for (const SensorRow& row : log.rows) {
    const Estimate e = pipeline->update(row, state);
    if (e.status != EstimateStatus::Ok) continue;
    require(std::isfinite(e.payload_kg), "a served row has a payload that is not finite");
    for (double f : e.features) require(std::isfinite(f), "a served row has a feature that is not finite");
  }
  return 0;
}
