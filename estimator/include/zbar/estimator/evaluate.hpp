#pragma once
// Running the online estimator over a whole log, and scoring it against the log's truth
// columns the way the protocol of estimator/README.md does: parked and moving segments
// apart, the seconds after each change of load left out, and the weight a scale would show
// for each boom raise.
//
// Units: s, kg, percent of full scale, m/s.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "zbar/estimator/log.hpp"
#include "zbar/estimator/pipeline.hpp"

namespace zbar::estimator {

// Every row of the log through the pipeline, in order (one state, causal).
std::vector<Estimate> run_pipeline(const Pipeline& pipeline, const SensorLog& log);

// EST.csv: time_s,payload_kg,status; payload empty and the reason's code in status when a
// row is not served. Numbers in shortest round-trip form.
std::string estimates_csv(const SensorLog& log, const std::vector<Estimate>& estimates);

struct ScoringOptions {
  double settle_after_change_s = 3.0;  // rows this long after the start and after each change of true load are not scored
  double parked_speed_mps = 0.1;       // |true_ground_speed_mps| below this is parked
  double score_from_fraction = 0.0;    // 0.5: score only the second half of the log (train on the first)
  double lift_min_velocity_mmps = 15.0;  // a raise: filtered boom velocity above this ...
  double lift_min_duration_s = 1.0;      // ... for at least this long
  bool IsValid(std::string* why) const;
};

struct ErrorStats {
  std::size_t count = 0;
  double mean_kg = 0.0;  // signed (estimate - truth)
  double std_kg = 0.0;
  double p95_abs_kg = 0.0;
  double max_abs_kg = 0.0;
};

struct LiftScore {
  double start_s = 0.0, end_s = 0.0;
  double estimate_kg = 0.0;  // the estimate averaged over the raise
  double true_kg = 0.0;
};

// What the scoring made of each log row, for the report's marked segments.
enum class RowClass : std::uint8_t {
  NotScored,  // before score_from_fraction of the log
  Settling,   // inside the settle window after the start or a change of true load
  NotServed,  // scored, but the estimator could not serve the row
  Parked,
  Moving,
};
const char* row_class_code(RowClass c);  // "not-scored", "settling", "not-served", "parked", "moving"

struct Scores {
  double full_scale_kg = 0.0;
  std::vector<RowClass> row_class;  // one per log row
  ErrorStats all, parked, moving;
  std::size_t not_scored_settling = 0;  // rows inside the settle window
  std::size_t not_served = 0;           // scored rows the estimator could not serve
  std::vector<LiftScore> lifts;
  bool has_speed = false;  // false: the log has no true_ground_speed_mps; everything counts as parked
};

// Needs the log's true_payload_kg; throws std::invalid_argument naming the column otherwise.
Scores score(const SensorLog& log, const std::vector<Estimate>& estimates, double full_scale_kg,
             const ScoringOptions& options = {});

ErrorStats error_stats(std::vector<double> errors_kg);
nlohmann::ordered_json to_json(const ErrorStats& s, double full_scale_kg);
nlohmann::ordered_json to_json(const Scores& s);
// One table row: "mean, std, p95 (kg and % FS)" for parked and moving.
std::string brief(const Scores& s);

}  // namespace zbar::estimator
