#pragma once
// The tare: what an operator does before weighing, measured from what the controller reads.
// Parked on level ground with the bucket empty and the boom held, the boom cylinders'
// force from the four pressure transducers should be the linkage's weight alone; what it
// reads above that (the transducers' offsets, head and rod together, and whatever the
// machine file's masses miss at that pose) is the boom force offset, subtracted from every
// later boom force (estimator/README.md, step 4). It is one number because one number is
// all the inverse needs: the offsets enter only through the boom force.
//
// The span: the same hold again with a known test weight in the bucket. With the boom force
// read as gain * true + offset (the transducers' gain errors and offsets as they enter the
// boom force), the empty and the loaded hold give both numbers, and the estimator then
// uses (read - offset) / gain (estimator/README.md, step 4). Units: N, s, kg.

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "zbar/estimator/log.hpp"
#include "zbar/estimator/model.hpp"
#include "zbar/kinematics/model.hpp"

namespace zbar::estimator {

inline constexpr std::string_view kTareFormat = "zbar.estimator-tare/1";
// A tare with a span (a boom force gain beside the offset): a reader of /1 would take the
// offset and leave the gain out, so the span is a format of its own.
inline constexpr std::string_view kSpanTareFormat = "zbar.estimator-tare/2";

struct TareOptions {
  // The hold: rows with from_s <= time_s <= to_s (to_s < 0: to the end of the log). The
  // default leaves the first 5 s out, for the filters and the machine to settle.
  double from_s = 5.0;
  double to_s = -1.0;
  // The pipeline that averages: static (one stage at 0.25 Hz) or dynamic (three at 0.45 Hz).
  Method method = Method::Dynamic;
  // A hold is refused when the boom moves faster than this (filtered, mm/s) on any row of it.
  double max_boom_speed_mmps = 2.0;
  // A hold is refused when the machine is not parked: the accelerometer's fore-aft or vertical
  // reading varies over it by more than this (standard deviation, m/s^2; logs without the
  // accelerometer are not checked). Parked with the boom held, the virtual loader's readings
  // vary by about 0.005 m/s^2; driving at 15 km/h over ISO 8608 class D ground, by about 1.
  double max_accel_std_mps2 = 0.2;
  bool IsValid(std::string* why) const;
};

struct Tare {
  std::string machine_name, geometry_hash, source;
  double boom_force_offset_N = 0.0;  // mean over the hold
  double std_N = 0.0;                // row-to-row spread over the hold
  double from_s = 0.0, to_s = 0.0;
  std::size_t rows = 0;
  double payload_kg_equivalent = 0.0;  // the offset as payload at the hold's pose: what it was worth
  // The span (has_span): the boom force reads boom_force_gain * true + boom_force_offset_N;
  // without one the gain is 1 and the offset is the tare's.
  bool has_span = false;
  double boom_force_gain = 1.0;
  std::string span_source;
  double known_payload_kg = 0.0;
  double span_from_s = 0.0, span_to_s = 0.0, span_std_N = 0.0;
  std::size_t span_rows = 0;
  double span_payload_kg_before = 0.0;  // the tared estimate of the known weight, before the span
};

// Throws std::invalid_argument naming the log and what is wrong with the hold (no rows in
// the window, a row not served, the boom moving, the machine not parked; a log with
// true_payload_kg that is not 0
// there is NOT checked: the tare uses what the controller reads and the operator's word).
Tare measure_tare(const Model& machine, const SensorLog& log, const TareOptions& options);

// The tare of `empty` and the span from `loaded`: the same kind of hold with a known test
// weight (kg, above 0) in the bucket; each hold has its own window. Throws
// std::invalid_argument as measure_tare does, and when the two holds do not determine a
// gain (the loaded hold's boom force not above the empty one's) or the gain is outside
// [0.8, 1.25] (not a transducer's gain error: a wrong weight, a wrong log or a hold that is
// not one).
Tare measure_span(const Model& machine, const SensorLog& empty, const TareOptions& empty_hold,
                  const SensorLog& loaded, const TareOptions& loaded_hold, double known_payload_kg);

nlohmann::ordered_json to_json(const Tare& tare);  // the /1 document (no span)
// The document to write: /1 without a span, /2 with it (the gain and the span's hold).
nlohmann::ordered_json to_json_document(const Tare& tare);
// Errors: ModelFileError "FILE: JSON pointer '/p': message"; a tare of another design is refused.
Tare read_tare_json(const std::filesystem::path& path);
void require_same_design(const Tare& tare, const Machine& machine, const std::string& source);

}  // namespace zbar::estimator
