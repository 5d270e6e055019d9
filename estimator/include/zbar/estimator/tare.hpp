#pragma once
// The tare: what an operator does before weighing, measured from what the controller reads.
// Parked on level ground with the bucket empty and the boom held, the boom cylinders'
// force from the four pressure transducers should be the linkage's weight alone; what it
// reads above that (the transducers' offsets, head and rod together, and whatever the
// machine file's masses miss at that pose) is the boom force offset, subtracted from every
// later boom force (estimator/README.md, step 4). It is one number because one number is
// all the inverse needs: the offsets enter only through the boom force. Transducer gain
// errors are not measured (that needs a known load). Units: N, s.

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "zbar/estimator/log.hpp"
#include "zbar/estimator/model.hpp"
#include "zbar/kinematics/model.hpp"

namespace zbar::estimator {

inline constexpr std::string_view kTareFormat = "zbar.estimator-tare/1";

struct TareOptions {
  // The hold: rows with from_s <= time_s <= to_s (to_s < 0: to the end of the log). The
  // default leaves the first 5 s out, for the filters and the machine to settle.
  double from_s = 5.0;
  double to_s = -1.0;
  // The pipeline that averages: static (one stage at 0.25 Hz) or dynamic (three at 0.45 Hz).
  Method method = Method::Dynamic;
  // A hold is refused when the boom moves faster than this (filtered, mm/s) on any row of it.
  double max_boom_speed_mmps = 2.0;
  bool IsValid(std::string* why) const;
};

struct Tare {
  std::string machine_name, geometry_hash, source;
  double boom_force_offset_N = 0.0;  // mean over the hold
  double std_N = 0.0;                // row-to-row spread over the hold
  double from_s = 0.0, to_s = 0.0;
  std::size_t rows = 0;
  double payload_kg_equivalent = 0.0;  // the offset as payload at the hold's pose: what it was worth
};

// Throws std::invalid_argument naming the log and what is wrong with the hold (no rows in
// the window, a row not served, the boom moving, a log with true_payload_kg that is not 0
// there is NOT checked: the tare uses what the controller reads and the operator's word).
Tare measure_tare(const Model& machine, const SensorLog& log, const TareOptions& options);

nlohmann::ordered_json to_json(const Tare& tare);
// Errors: ModelFileError "FILE: JSON pointer '/p': message"; a tare of another design is refused.
Tare read_tare_json(const std::filesystem::path& path);
void require_same_design(const Tare& tare, const Machine& machine, const std::string& source);

}  // namespace zbar::estimator
