#pragma once
// Host side of the fixed-point estimator: the parameter set from a machine (and a model),
// the transducers' conversion of engineering values to 12-bit codes, and the same pipeline
// in double precision on the decoded values (the yardstick of the fixed-point arithmetic).
//
// Units: kPa, mm, %, m/s^2, kg, s, Hz.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "zbar/estimator/model.hpp"
#include "zbar/estimator_core/params.hpp"
#include "zbar/kinematics/model.hpp"

namespace zbar::firmware {

// A transducer's span: code 0 reads `min`, code 4095 reads `max`, linear between.
struct TransducerRange {
  double min = 0.0;
  double max = 0.0;
};

// The eight input channels in fxcore::Channel order.
inline constexpr std::array<const char*, 8> kChannelNames = {
    "boom_head_kPa", "boom_rod_kPa", "bucket_head_kPa", "bucket_rod_kPa",
    "boom_pos_pct",  "bucket_pos_pct", "accel_x_mps2",  "accel_y_mps2"};

struct Transducers {
  // Wide enough for a relief-limited 25 MPa circuit with pressure peaks and for gauges that
  // read below zero (the reference study's sample reads -1.6 MPa on a rod side).
  TransducerRange pressure_kPa{-2500.0, 37500.0};
  TransducerRange position_pct{-5.0, 105.0};
  TransducerRange accel_mps2{-39.2266, 39.2266};  // +-4 g

  TransducerRange channel(int j) const;
  bool IsValid(std::string* why) const;
};

// The spans a parameter set was exported with.
Transducers transducers_of(const fxcore::Params& p);

// What the parameter set adds to the model: the controller's converters and the tables.
// The filters and the sample period are the model's (zbar::estimator::EstimatorModel).
struct ExportOptions {
  bool use_accelerometer = true;    // false: f = (0, g)
  int boom_nodes = 49;              // table nodes over each cylinder's stroke
  int bucket_nodes = 49;
  // The dynamic inverse's table (dynamic methods only): coarser, its terms are small.
  int dynamic_boom_nodes = 17;
  int dynamic_bucket_nodes = 17;
  Transducers transducers;
  // The machine's tare and span (zbar tare; estimator/tare.hpp), carried in the set: the core
  // subtracts the offset (N) from the boom force and divides by the gain, as zbar estimate
  // --tare does. 0 and 1: untared.
  double boom_force_offset_N = 0.0;
  double boom_force_gain = 1.0;

  bool IsValid(std::string* why) const;
};

struct ExportSummary {
  std::string method;
  std::size_t bytes = 0;
  std::uint32_t crc32 = 0;
  int linkage_exp = 0;
  int rate_exp = 0;
  double max_linkage_kg = 0.0;
  double max_payload_rate = 0.0;
  bool eq1 = false;  // the set carries the eq1 table
  int eq1_rate_exp = 0;
  int eq1_bias_exp = 0;
  double max_eq1_rate = 0.0;
  double max_eq1_bias_kg = 0.0;
  int filter_order = 1;
  // The weighing window (hold_velocity_q12 0: none): V Q12, rows, D integer kg.
  std::int32_t hold_velocity_q12 = 0;
  int hold_rows = 0;
  std::int32_t hold_release_kg = 0;
  // Its release by persistence (hold_persist_rows 0: none): d integer kg, P rows.
  std::int32_t hold_persist_kg = 0;
  int hold_persist_rows = 0;
  // The tare and span as carried (offset N Q4 as N; the gain as 1 / the core's inverse).
  double boom_force_offset_N = 0.0;
  double boom_force_gain = 1.0;
  bool dynamic = false;  // the set carries the dynamic table
  std::array<int, 4> dynamic_exp{};
  std::array<double, 4> dynamic_max{};
  std::string BriefReport() const;
};

// Builds the parameter set for `estimator` (static, thesis-eq1, dynamic, or a network method,
// dynamic-net among them: the core computes every feature of the vocabulary) on `machine` (as drawn or as built). Throws
// std::invalid_argument (bad options, a model the core cannot run) and std::domain_error
// (a table node where the linkage does not assemble).
std::vector<std::uint8_t> export_parameter_set(const Model& machine, const estimator::EstimatorModel& estimator,
                                               const ExportOptions& options, ExportSummary* summary = nullptr);
// The parameter-free static model with the double-precision estimator's default filter (1 Hz).
estimator::EstimatorModel static_model(const Model& machine, double input_cutoff_hz = 1.0);
// The parameter-free thesis-eq1 model (input filter as given; zbar estimate's default is none).
estimator::EstimatorModel eq1_model(const Model& machine, double input_cutoff_hz = 0.0);

// The firmware's flash region for the set, bytes (firmware_interface.hpp).
std::size_t parameter_set_capacity();

// The parameter set as a C header (`--header`): a byte array for a build that links it in.
std::string parameter_set_header(const std::vector<std::uint8_t>& bytes, const std::string& name);

// A real factor as a 32-bit mantissa over a power of two: s = 1 (mod 8) and |m| in
// [2^22, 2^30) when it can (relative error below 2^-23).
fxcore::Scale make_scale(double k);
double scale_value(const fxcore::Scale& s);

// Engineering value -> 12-bit code the way a transducer with that span converts it:
// rounded, held at 0 and 4095 beyond the span (`saturated` then set).
std::uint16_t to_code(double value, const TransducerRange& r, bool& saturated);
double from_code(double code, const TransducerRange& r);

// Host byte source for fxcore::Estimator.
struct ByteSpan {
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
  std::uint8_t byte(std::uint32_t offset) const { return offset < size ? data[offset] : std::uint8_t(0); }
};

}  // namespace zbar::firmware
