#pragma once
// Shared pieces of the fixed-point estimator tests: parameter sets, coded logs, a network.

#include <array>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "synthetic_log.hpp"
#include "zbar/estimator/log.hpp"
#include "zbar/estimator/model.hpp"
#include "zbar/estimator_core/params.hpp"
#include "zbar/firmware/export.hpp"
#include "zbar/firmware/run.hpp"
#include "zbar/kinematics/machine_file.hpp"

namespace zbar::test {

// Writes p over the set's header and its CRC anew (a set the exporter would not write).
inline void rewrite_header(std::vector<std::uint8_t>& bytes, fxcore::Params& p) {
  struct Writer {
    std::vector<std::uint8_t>& out;
    std::size_t at = 0;
    void put(std::uint32_t v, int n) {
      for (int i = 0; i < n; ++i) out[at++] = std::uint8_t(v >> (8 * i));
    }
    void u8(std::uint8_t& x) { put(x, 1); }
    void i8(std::int8_t& x) { put(std::uint8_t(x), 1); }
    void u16(std::uint16_t& x) { put(x, 2); }
    void i32(std::int32_t& x) { put(std::uint32_t(x), 4); }
    void u32(std::uint32_t& x) { put(x, 4); }
  } w{bytes};
  fxcore::visit_header(w, p);
  std::uint32_t crc = fxcore::crc32(firmware::ByteSpan{bytes.data(), bytes.size() - 4}, std::uint32_t(bytes.size() - 4));
  w.at = bytes.size() - 4;
  w.u32(crc);
}

inline std::vector<std::uint8_t> static_params(const Model& model, bool accelerometer = true) {
  firmware::ExportOptions o;
  o.use_accelerometer = accelerometer;
  return firmware::export_parameter_set(model, firmware::static_model(model), o);
}

inline std::vector<std::uint8_t> eq1_params(const Model& model) {
  return firmware::export_parameter_set(model, firmware::eq1_model(model), firmware::ExportOptions{});
}

// A network in the agreed model format with the six inputs the `default` method had until
// branch accuracy3 (static_kg, both lengths, boom velocity, boom rod pressure, fore-aft
// acceleration; it has three now, and six exercise more of the evaluator) as a 6x10x10x1
// residual on static_kg, with seeded random weights: the fixed-point evaluator is judged
// against the same weights in double.
// The layers: inputs x 10 x 10 x 1, tanh hidden, seeded normal weights.
inline nlohmann::json random_layers(int inputs, unsigned seed);

inline nlohmann::json residual_network_json(const Model& model, unsigned seed = 7) {
  nlohmann::json j;
  j["format"] = "zbar.estimator-model/1";
  j["method"] = "default";
  j["machine"] = {{"name", model.machine().name}, {"geometry_hash", estimator::geometry_hash(model.machine())}};
  j["sample_period_s"] = 0.015;
  j["input_cutoff_hz"] = 2.0;
  j["velocity_cutoff_hz"] = 2.0;
  j["residual"] = true;
  j["features"] = {"static_kg", "boom_cyl_mm", "bucket_cyl_mm", "boom_vel_mmps", "boom_rod_kPa", "accel_x_mps2"};
  j["input_scaling"] = {{{"min", -500.0}, {"max", 8000.0}}, {{"min", 1175.0}, {"max", 2185.0}},
                        {{"min", 1100.0}, {"max", 1900.0}}, {{"min", -400.0}, {"max", 400.0}},
                        {{"min", -2000.0}, {"max", 3000.0}}, {{"min", -4.0}, {"max", 4.0}}};
  j["output_scaling"] = {{"min", -300.0}, {"max", 300.0}};
  j["layers"] = random_layers(6, seed);
  return j;
}

// The hybrid-accel method's inputs (zbar train: boom_diff, both lengths, boom velocity,
// eq1_kg, fore-aft acceleration) as a 6x10x10x1 network on the payload itself.
inline nlohmann::json hybrid_network_json(const Model& model, unsigned seed = 11) {
  nlohmann::json j = residual_network_json(model, seed);
  j["method"] = "hybrid-accel";
  j["residual"] = false;
  j["input_cutoff_hz"] = 0.0;
  j["features"] = {"boom_diff_kPa", "boom_cyl_mm", "bucket_cyl_mm", "boom_vel_mmps", "eq1_kg", "accel_x_mps2"};
  j["input_scaling"] = {{{"min", -2000.0}, {"max", 20000.0}}, {{"min", 1175.0}, {"max", 2185.0}},
                        {{"min", 1100.0}, {"max", 1900.0}}, {{"min", -400.0}, {"max", 400.0}},
                        {{"min", -3000.0}, {"max", 12000.0}}, {{"min", -4.0}, {"max", 4.0}}};
  j["output_scaling"] = {{"min", 0.0}, {"max", 6750.0}};
  return j;
}

inline estimator::EstimatorModel hybrid_network(const Model& model, unsigned seed = 11) {
  return estimator::parse_model_json(hybrid_network_json(model, seed).dump(1), "<hybrid network>");
}

inline nlohmann::json random_layers(int inputs, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> w(0.0, 0.6);
  const int widths[] = {inputs, 10, 10, 1};
  nlohmann::json layers = nlohmann::json::array();
  for (int l = 0; l < 3; ++l) {
    nlohmann::json weights = nlohmann::json::array(), biases = nlohmann::json::array();
    for (int o = 0; o < widths[l + 1]; ++o) {
      nlohmann::json row = nlohmann::json::array();
      for (int i = 0; i < widths[l]; ++i) row.push_back(w(rng));
      weights.push_back(row);
      biases.push_back(0.3 * w(rng));
    }
    layers.push_back({{"weights", weights}, {"biases", biases}, {"activation", l < 2 ? "tanh" : "linear"}});
  }
  return layers;
}

// Through the estimator's own reader, as `zbar export-estimator --model` reads it.
inline estimator::EstimatorModel residual_network(const Model& model, unsigned seed = 7) {
  return estimator::parse_model_json(residual_network_json(model, seed).dump(1), "<network>");
}

// The parameter-free dynamic inverse (zbar estimate --method dynamic's model: 3 stages at 0.45 Hz).
inline estimator::EstimatorModel dynamic_model(const Model& model) {
  return estimator::make_parameter_free_model(estimator::Method::Dynamic, model.machine(),
                                              estimator::default_input_cutoff_hz(estimator::Method::Dynamic));
}

// A dynamic-net model shaped like zbar train's: a 4-unit tanh residual on dynamic_kg,
// boom_vel_mmps, boom_cyl_mm behind the three-stage 0.45 Hz input low-pass, seeded weights.
inline nlohmann::json dynamic_net_json(const Model& model, unsigned seed = 5) {
  nlohmann::json j = residual_network_json(model, seed);
  j["method"] = "dynamic-net";
  j["input_cutoff_hz"] = 0.45;
  j["velocity_cutoff_hz"] = 0.0;
  j["input_filter_order"] = 3;
  j["features"] = {"dynamic_kg", "boom_vel_mmps", "boom_cyl_mm"};
  j["input_scaling"] = {{{"min", -500.0}, {"max", 8000.0}}, {{"min", -400.0}, {"max", 400.0}},
                        {{"min", 1175.0}, {"max", 2185.0}}};
  j["output_scaling"] = {{"min", -200.0}, {"max", 200.0}};
  std::mt19937 rng(seed);
  std::normal_distribution<double> w(0.0, 0.6);
  const int widths[] = {3, 4, 1};
  nlohmann::json layers = nlohmann::json::array();
  for (int l = 0; l < 2; ++l) {
    nlohmann::json weights = nlohmann::json::array(), biases = nlohmann::json::array();
    for (int o = 0; o < widths[l + 1]; ++o) {
      nlohmann::json row = nlohmann::json::array();
      for (int i = 0; i < widths[l]; ++i) row.push_back(w(rng));
      weights.push_back(row);
      biases.push_back(0.3 * w(rng));
    }
    layers.push_back({{"weights", weights}, {"biases", biases}, {"activation", l < 1 ? "tanh" : "linear"}});
  }
  j["layers"] = layers;
  return j;
}
inline estimator::EstimatorModel dynamic_net(const Model& model, unsigned seed = 5) {
  return estimator::parse_model_json(dynamic_net_json(model, seed).dump(1), "<dynamic-net>");
}

inline estimator::SensorLog log_of(const Model& model, const SyntheticLogOptions& o) {
  return estimator::parse_log(synthetic_log(model, o), "<synthetic>");
}

// Every channel at both converter ends (256 rows), then table corners: the stroke sensors
// at the codes nearest each table edge, the rest mid-scale.
inline std::vector<std::array<std::uint16_t, 8>> extreme_codes(const fxcore::Params& p) {
  std::vector<std::array<std::uint16_t, 8>> rows;
  for (int mask = 0; mask < 256; ++mask) {
    std::array<std::uint16_t, 8> c{};
    for (int j = 0; j < 8; ++j) c[j] = (mask >> j) & 1 ? 4095 : 0;
    rows.push_back(c);
  }
  const firmware::Transducers t = firmware::transducers_of(p);
  for (int corner = 0; corner < 4; ++corner)
    for (int step = 0; step < 40; ++step) {
      std::array<std::uint16_t, 8> c{2048, 300, 1000, 400, 0, 0, 2048, 2560};
      // Codes of the stroke ends: retracted (0 %) and extended (100 %).
      bool sat = false;
      c[4] = firmware::to_code(corner & 1 ? 100.0 : 0.0, t.position_pct, sat);
      c[5] = firmware::to_code(corner & 2 ? 100.0 : 0.0, t.position_pct, sat);
      c[4] = std::uint16_t(c[4] + (step % 3) - 1);
      c[5] = std::uint16_t(c[5] + (step % 5) - 2);
      rows.push_back(c);
    }
  return rows;
}

// A row of transducer codes as the engineering values they decode to (the double pipeline's
// input when it is judged against the fixed-point core on the same codes). `code_shift` moves
// each channel's code by a fraction of an LSB first (a biased converter model, for the tests
// that must see one).
inline estimator::SensorRow decoded_row(const std::array<std::uint16_t, 8>& codes, const firmware::Transducers& t,
                                        const std::array<double, 8>& code_shift = {}) {
  std::array<double, 8> v;
  for (int j = 0; j < 8; ++j) v[j] = firmware::from_code(codes[j] + code_shift[j], t.channel(j));
  estimator::SensorRow row;
  row.boom_head_kPa = v[0];
  row.boom_rod_kPa = v[1];
  row.bucket_head_kPa = v[2];
  row.bucket_rod_kPa = v[3];
  row.boom_pos_pct = v[4];
  row.bucket_pos_pct = v[5];
  row.accel_x_mps2 = v[6];
  row.accel_y_mps2 = v[7];
  return row;
}

}  // namespace zbar::test
