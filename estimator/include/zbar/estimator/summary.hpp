#pragma once
// The summary of one run of the estimator over a log: the document `zbar estimate --json`
// writes and `zbar estimate --report` / `zbar report SUMMARY.json` draw. It holds the scores
// and the series they were computed from, so a saved summary re-plots the same page.
//
// Schema, format "zbar.estimate-summary/1" (keys in this order; units in the names):
//
//   format          "zbar.estimate-summary/1"
//   log             the log's file name
//   machine         the machine's name; full_scale_kg its full-scale payload
//   method          the method's name; model: the model file, or null (parameter-free method)
//   tare            null, or {file, boom_force_offset_N, boom_force_gain}: the tare subtracted from the boom
//                   force, and the span's gain dividing it (1 without a span)
//   accelerometer   whether the log has the accelerometer columns (used when it has)
//   sample_period_s, input_cutoff_hz, input_filter_order   the pipeline's settings
//   rows, rows_served, skipped_rows    rows of the log, rows with a payload, and every damaged
//                   line skipped by --skip-bad-rows ([{line, column, reason}])
//   truth           whether the log has true_payload_kg; when false the keys scored, scoring,
//                   scores and segments are absent: there is nothing to score against
//   scored          "whole log" or "second half"
//   scoring         {settle_after_change_s, parked_speed_mps, score_from_s,
//                    lift_min_velocity_mmps, lift_min_duration_s}: ScoringOptions as used
//   scores          to_json(Scores): {full_scale_kg, segments_by_true_ground_speed, all,
//                    parked, moving (each {rows, mean_error_kg, std_kg, p95_abs_error_kg,
//                    max_abs_error_kg, mean_error_pct_fs, std_pct_fs, p95_abs_error_pct_fs}),
//                    rows_settling_after_change, rows_not_served,
//                    lifts: {summary, each: [{start_s, end_s, estimate_kg, true_kg, error_kg}]}}
//   segments        the rows' classes run-length encoded, in row order, covering every row:
//                    [{kind, first_row, last_row, start_s, end_s}], kind one of row_class_code
//                    ("not-scored", "settling", "not-served", "parked", "moving"); rows count
//                    from 0 in the log's clean rows
//   series          {stride, rows, row: [...], time_s, payload_kg (null where not served),
//                    true_payload_kg (with truth), boom_pos_pct, boom_head_kPa}: every
//                    stride-th log row (stride 1 up to SummaryOptions::max_series_rows rows,
//                    then the smallest constant stride that fits), `row` their indices
//
// No value is NaN or infinite (the writer refuses them).

#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "zbar/estimator/evaluate.hpp"
#include "zbar/estimator/log.hpp"
#include "zbar/estimator/model.hpp"

namespace zbar::estimator {

inline constexpr const char* kEstimateSummaryFormat = "zbar.estimate-summary/1";

struct SummaryOptions {
  // The series keep at most this many rows (a constant stride beyond): a 60 s log at 15 ms
  // is 4000 rows and is kept whole; an hour's log is thinned to about 20 000 points, which is
  // still far more than a page's figure resolves.
  std::size_t max_series_rows = 20000;
  bool IsValid(std::string* why) const;
};

// What the summary says about the run besides the log and its estimates.
struct EstimateRunInfo {
  std::string machine_name;
  double full_scale_kg = 0.0;
  const EstimatorModel* model = nullptr;  // method and filters (required)
  std::string model_path;                 // empty: a parameter-free method
  std::string tare_path;                  // empty: no tare (zbar estimate --tare)
  double tare_boom_force_offset_N = 0.0;  // the tare's offset, subtracted from the boom force
  double tare_boom_force_gain = 1.0;      // the span's gain (1: a tare without a span)
};

// The summary document. `scores` is null for a log without true_payload_kg; otherwise the
// scores of `log` with `scoring` (score() with the same options). Throws
// std::invalid_argument for invalid options or series of mismatched length.
nlohmann::ordered_json estimate_summary(const SensorLog& log, const std::vector<Estimate>& estimates,
                                        const EstimateRunInfo& run, const Scores* scores,
                                        const ScoringOptions& scoring, const SummaryOptions& options = {});

}  // namespace zbar::estimator
