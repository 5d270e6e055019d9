#include "zbar/estimator/evaluate.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace zbar::estimator {

std::vector<Estimate> run_pipeline(const Pipeline& pipeline, const SensorLog& log) {
  std::vector<Estimate> out;
  out.reserve(log.size());
  PipelineState state = pipeline.make_state();
  for (const SensorRow& r : log.rows) out.push_back(pipeline.update(r, state));
  return out;
}

namespace {
void append_number(std::string& s, double v) {
  char buf[32];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  s.append(buf, end);
}
}  // namespace

std::string estimates_csv(const SensorLog& log, const std::vector<Estimate>& estimates) {
  std::string s = "time_s,payload_kg,status\n";
  s.reserve(log.size() * 28);
  for (std::size_t i = 0; i < estimates.size(); ++i) {
    append_number(s, log.time_s[i]);
    s += ',';
    const Estimate& e = estimates[i];
    if (e.status == EstimateStatus::Ok && std::isfinite(e.payload_kg)) {
      append_number(s, std::round(e.payload_kg * 1000.0) / 1000.0);
      s += e.held ? ",held\n" : ",ok\n";
    } else {
      s += ',';
      s += e.status == EstimateStatus::Ok ? "not-finite" : status_code(e.status);
      s += '\n';
    }
  }
  return s;
}

const char* row_class_code(RowClass c) {
  switch (c) {
    case RowClass::NotScored: return "not-scored";
    case RowClass::Settling: return "settling";
    case RowClass::NotServed: return "not-served";
    case RowClass::Parked: return "parked";
    case RowClass::Moving: return "moving";
  }
  return "not-scored";
}

bool ScoringOptions::IsValid(std::string* why) const {
  auto bad = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(settle_after_change_s >= 0.0)) return bad("settle_after_change_s must be zero or positive");
  if (!(parked_speed_mps > 0.0)) return bad("parked_speed_mps must be positive");
  if (!(score_from_fraction >= 0.0 && score_from_fraction < 1.0)) return bad("score_from_fraction must be in [0, 1)");
  if (!(lift_min_velocity_mmps > 0.0) || !(lift_min_duration_s > 0.0)) return bad("lift thresholds must be positive");
  return true;
}

ErrorStats error_stats(std::vector<double> e) {
  ErrorStats s;
  s.count = e.size();
  if (e.empty()) return s;
  double sum = 0.0;
  for (double v : e) sum += v;
  s.mean_kg = sum / static_cast<double>(e.size());
  double ss = 0.0;
  for (double v : e) ss += (v - s.mean_kg) * (v - s.mean_kg);
  s.std_kg = e.size() > 1 ? std::sqrt(ss / static_cast<double>(e.size() - 1)) : 0.0;
  for (double& v : e) v = std::abs(v);
  std::sort(e.begin(), e.end());
  // Nearest-rank 95th percentile.
  const std::size_t rank = static_cast<std::size_t>(std::ceil(0.95 * static_cast<double>(e.size())));
  s.p95_abs_kg = e[std::max<std::size_t>(rank, 1) - 1];
  s.max_abs_kg = e.back();
  return s;
}

Scores score(const SensorLog& log, const std::vector<Estimate>& est, double full_scale_kg,
             const ScoringOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument("scoring: " + why);
  const std::vector<double>* truth = log.column("true_payload_kg");
  if (!truth)
    throw std::invalid_argument(log.source + ": column 'true_payload_kg' is needed to score the estimate, and the log has none");
  const std::vector<double>* speed = log.column("true_ground_speed_mps");
  Scores s;
  s.full_scale_kg = full_scale_kg;
  s.has_speed = speed != nullptr;
  const std::size_t n = log.size();
  const double t_end = log.time_s.back(), t0 = log.time_s.front();
  const double t_from = t0 + o.score_from_fraction * (t_end - t0);
  std::vector<double> all, parked, moving;
  s.row_class.assign(n, RowClass::NotScored);
  double last_change = t0;
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0 && (*truth)[i] != (*truth)[i - 1]) last_change = log.time_s[i];
    if (log.time_s[i] < t_from) continue;
    if (log.time_s[i] - last_change < o.settle_after_change_s) {
      ++s.not_scored_settling;
      s.row_class[i] = RowClass::Settling;
      continue;
    }
    if (est[i].status != EstimateStatus::Ok) {
      ++s.not_served;
      s.row_class[i] = RowClass::NotServed;
      continue;
    }
    const double err = est[i].payload_kg - (*truth)[i];
    all.push_back(err);
    const bool is_moving = speed && std::abs((*speed)[i]) >= o.parked_speed_mps;
    (is_moving ? moving : parked).push_back(err);
    s.row_class[i] = is_moving ? RowClass::Moving : RowClass::Parked;
  }
  s.all = error_stats(std::move(all));
  s.parked = error_stats(std::move(parked));
  s.moving = error_stats(std::move(moving));

  // Boom raises, found from what the controller reads (the filtered boom velocity).
  std::size_t i = 0;
  while (i < n) {
    if (log.time_s[i] < t_from || est[i].status != EstimateStatus::Ok ||
        est[i].features[index(Feature::BoomVelMmps)] <= o.lift_min_velocity_mmps) {
      ++i;
      continue;
    }
    std::size_t j = i;
    double sum_e = 0.0, sum_t = 0.0;
    bool clean = true;
    while (j < n && est[j].status == EstimateStatus::Ok &&
           est[j].features[index(Feature::BoomVelMmps)] > o.lift_min_velocity_mmps) {
      sum_e += est[j].payload_kg;
      sum_t += (*truth)[j];
      if ((*truth)[j] != (*truth)[i]) clean = false;
      ++j;
    }
    if (clean && log.time_s[j - 1] - log.time_s[i] >= o.lift_min_duration_s) {
      const double k = static_cast<double>(j - i);
      s.lifts.push_back(LiftScore{log.time_s[i], log.time_s[j - 1], sum_e / k, sum_t / k});
    }
    i = j;
  }
  return s;
}

nlohmann::ordered_json to_json(const ErrorStats& s, double fs) {
  const double pct = 100.0 / fs;
  return {{"rows", s.count},
          {"mean_error_kg", s.mean_kg},
          {"std_kg", s.std_kg},
          {"p95_abs_error_kg", s.p95_abs_kg},
          {"max_abs_error_kg", s.max_abs_kg},
          {"mean_error_pct_fs", s.mean_kg * pct},
          {"std_pct_fs", s.std_kg * pct},
          {"p95_abs_error_pct_fs", s.p95_abs_kg * pct}};
}

nlohmann::ordered_json to_json(const Scores& s) {
  nlohmann::ordered_json lifts = nlohmann::ordered_json::array();
  std::vector<double> lift_errors;
  for (const LiftScore& l : s.lifts) {
    lifts.push_back({{"start_s", l.start_s},
                     {"end_s", l.end_s},
                     {"estimate_kg", l.estimate_kg},
                     {"true_kg", l.true_kg},
                     {"error_kg", l.estimate_kg - l.true_kg}});
    lift_errors.push_back(l.estimate_kg - l.true_kg);
  }
  return {{"full_scale_kg", s.full_scale_kg},
          {"segments_by_true_ground_speed", s.has_speed},
          {"all", to_json(s.all, s.full_scale_kg)},
          {"parked", to_json(s.parked, s.full_scale_kg)},
          {"moving", to_json(s.moving, s.full_scale_kg)},
          {"rows_settling_after_change", s.not_scored_settling},
          {"rows_not_served", s.not_served},
          {"lifts", {{"summary", to_json(error_stats(lift_errors), s.full_scale_kg)}, {"each", lifts}}}};
}

std::string brief(const Scores& s) {
  char buf[256];
  auto part = [&](const char* name, const ErrorStats& e) {
    std::snprintf(buf, sizeof buf, "%s: %zu rows, mean %+.1f kg, std %.1f kg, p95 |error| %.1f kg (%.2f%% FS)", name,
                  e.count, e.mean_kg, e.std_kg, e.p95_abs_kg, 100.0 * e.p95_abs_kg / s.full_scale_kg);
    return std::string(buf);
  };
  return part("parked", s.parked) + "\n" + part("moving", s.moving) + "\n";
}

}  // namespace zbar::estimator
