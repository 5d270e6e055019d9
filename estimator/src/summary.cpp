#include "zbar/estimator/summary.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace zbar::estimator {

using Json = nlohmann::ordered_json;

bool SummaryOptions::IsValid(std::string* why) const {
  if (max_series_rows < 2) {
    if (why) *why = "max_series_rows must be at least 2, got " + std::to_string(max_series_rows);
    return false;
  }
  return true;
}

namespace {

Json segments_json(const SensorLog& log, const std::vector<RowClass>& classes) {
  Json a = Json::array();
  std::size_t first = 0;
  for (std::size_t i = 1; i <= classes.size(); ++i) {
    if (i < classes.size() && classes[i] == classes[first]) continue;
    a.push_back({{"kind", row_class_code(classes[first])},
                 {"first_row", first},
                 {"last_row", i - 1},
                 {"start_s", log.time_s[first]},
                 {"end_s", log.time_s[i - 1]}});
    first = i;
  }
  return a;
}

// Payloads as EST.csv writes them (to the gram), so the page and EST.csv agree.
double grams(double kg) { return std::round(kg * 1000.0) / 1000.0; }

}  // namespace

Json estimate_summary(const SensorLog& log, const std::vector<Estimate>& est, const EstimateRunInfo& run,
                      const Scores* scores, const ScoringOptions& scoring, const SummaryOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("estimate summary: " + why);
  if (!scoring.IsValid(&why)) throw std::invalid_argument("estimate summary: scoring: " + why);
  if (!run.model) throw std::invalid_argument("estimate summary: no model given");
  if (est.size() != log.size())
    throw std::invalid_argument("estimate summary: " + std::to_string(est.size()) + " estimates for " +
                                std::to_string(log.size()) + " log rows");
  if (scores && scores->row_class.size() != log.size())
    throw std::invalid_argument("estimate summary: the scores classify " + std::to_string(scores->row_class.size()) +
                                " rows of " + std::to_string(log.size()));
  const std::vector<double>* truth = log.column("true_payload_kg");
  if (scores && !truth) throw std::invalid_argument("estimate summary: scores given for a log without true_payload_kg");

  std::size_t served = 0;
  for (const Estimate& e : est) served += e.status == EstimateStatus::Ok && std::isfinite(e.payload_kg);
  Json j;
  j["format"] = kEstimateSummaryFormat;
  j["log"] = log.source;
  j["machine"] = run.machine_name;
  j["full_scale_kg"] = run.full_scale_kg;
  j["method"] = name(run.model->method);
  j["model"] = run.model_path.empty() ? Json(nullptr) : Json(run.model_path);
  j["tare"] = run.tare_path.empty()
                  ? Json(nullptr)
                  : Json({{"file", run.tare_path}, {"boom_force_offset_N", run.tare_boom_force_offset_N},
                                {"boom_force_gain", run.tare_boom_force_gain}});
  j["accelerometer"] = log.has_accelerometer;
  j["sample_period_s"] = run.model->sample_period_s;
  j["input_cutoff_hz"] = run.model->input_cutoff_hz;
  j["input_filter_order"] = run.model->input_filter_order;
  j["rows"] = log.size();
  j["rows_served"] = served;
  Json skipped = Json::array();
  for (const SkippedRow& s : log.skipped) skipped.push_back({{"line", s.line}, {"column", s.column}, {"reason", s.reason}});
  j["skipped_rows"] = std::move(skipped);
  j["truth"] = scores != nullptr;
  if (scores) {
    const double t0 = log.time_s.empty() ? 0.0 : log.time_s.front();
    const double t1 = log.time_s.empty() ? 0.0 : log.time_s.back();
    j["scored"] = scoring.score_from_fraction > 0.0 ? (scoring.score_from_fraction == 0.5 ? "second half" : "last part")
                                                    : "whole log";
    j["scoring"] = {{"settle_after_change_s", scoring.settle_after_change_s},
                    {"parked_speed_mps", scoring.parked_speed_mps},
                    {"score_from_s", t0 + scoring.score_from_fraction * (t1 - t0)},
                    {"lift_min_velocity_mmps", scoring.lift_min_velocity_mmps},
                    {"lift_min_duration_s", scoring.lift_min_duration_s}};
    j["scores"] = to_json(*scores);
    j["segments"] = segments_json(log, scores->row_class);
  }

  const std::size_t n = log.size();
  const std::size_t stride = n <= options.max_series_rows ? 1 : (n + options.max_series_rows - 1) / options.max_series_rows;
  Json row = Json::array(), time = Json::array(), payload = Json::array(), true_kg = Json::array(),
       pos = Json::array(), head = Json::array();
  for (std::size_t i = 0; i < n; i += stride) {
    row.push_back(i);
    time.push_back(log.time_s[i]);
    const Estimate& e = est[i];
    payload.push_back(e.status == EstimateStatus::Ok && std::isfinite(e.payload_kg) ? Json(grams(e.payload_kg))
                                                                                  : Json(nullptr));
    if (truth) true_kg.push_back((*truth)[i]);
    pos.push_back(log.rows[i].boom_pos_pct);
    head.push_back(log.rows[i].boom_head_kPa);
  }
  Json series;
  series["stride"] = stride;
  series["rows"] = row.size();
  series["row"] = std::move(row);
  series["time_s"] = std::move(time);
  series["payload_kg"] = std::move(payload);
  if (truth) series["true_payload_kg"] = std::move(true_kg);
  series["boom_pos_pct"] = std::move(pos);
  series["boom_head_kPa"] = std::move(head);
  j["series"] = std::move(series);
  return j;
}

}  // namespace zbar::estimator
