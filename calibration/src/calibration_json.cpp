#include "zbar/calibration/calibration_json.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace zbar::calibration {

using Json = nlohmann::ordered_json;

namespace {

Json vec2(const Vec2& v) { return Json::array({v.x(), v.y()}); }

}  // namespace

Json to_json(const CalibrationSummary& s, const MeasurementSet& m, const Model& prior) {
  Json j;
  j["format"] = kCalibrationFormat;
  j["machine"] = prior.machine().name;
  j["measurements"] = m.source;
  j["status"] = name(s.status);
  j["message"] = s.message;
  j["iterations"] = s.iterations;
  j["total_iterations"] = s.total_iterations;
  j["misfit_test"] = {{"chi_square", s.kept_chi_square},
                      {"degrees_of_freedom", s.kept_degrees_of_freedom},
                      {"limit", s.misfit_chi_square_limit},
                      {"rows", s.loss == "none" ? "all" : "all but the suspected outliers"}};
  j["loss"] = s.loss;
  j["prior_scale"] = {{"value", s.prior_scale}, {"estimated", s.prior_scale_estimated}};
  Json lengths = Json::object();
  for (const LengthEstimate& L : s.lengths)
    lengths[L.key] = {{"nominal", L.nominal_mm},   {"prior", L.prior_mm},         {"estimate", L.estimate_mm},
                      {"shift", L.estimate_mm - L.prior_mm}, {"std", L.std_mm}, {"prior_std", L.prior_std_mm},
                      {"tolerance_std", L.tolerance_std_mm}, {"identified", L.identified}};
  j["link_lengths_mm"] = lengths;
  auto offset = [](const OffsetEstimate& o) {
    return Json{{"estimate", o.estimate_mm}, {"std", o.std_mm}, {"fitted", o.fitted}};
  };
  j["sensor_offsets_mm"] = {{"boom", offset(s.boom_offset)}, {"bucket", offset(s.bucket_offset)}};
  j["residual_rms"] = {{"before", s.rms_before}, {"after", s.rms_after}, {"unit", "sigma"}};
  auto optional_pair = [](const std::optional<double>& b, const std::optional<double>& a) {
    return b ? Json{{"before", *b}, {"after", *a}} : Json(nullptr);
  };
  j["residual_rms_mm"] = optional_pair(s.point_rms_mm_before, s.point_rms_mm_after);
  j["residual_rms_deg"] = optional_pair(s.angle_rms_deg_before, s.angle_rms_deg_after);
  j["chi_square"] = s.chi_square;
  j["degrees_of_freedom"] = s.degrees_of_freedom;
  j["chi_square_per_dof"] = s.chi_square_per_dof;
  j["condition_number"] = s.condition_number;
  j["singular_values"] = Json(std::vector<double>(s.singular_values.data(), s.singular_values.data() + s.singular_values.size()));
  Json unseen = Json::array();
  for (const UnseenDirection& u : s.unidentifiable) {
    Json comps = Json::object();
    for (const auto& [k, v] : u.components) comps[k] = v;
    unseen.push_back({{"std_ratio", u.std_ratio}, {"components_mm", comps}, {"description", u.description()}});
  }
  j["unidentifiable"] = unseen;
  j["unidentifiable_lengths"] = s.unidentifiable_lengths;
  j["data_null_directions"] = s.data_null_directions;
  Json bores = Json::object();
  for (int b = 0; b < kBoreCount; ++b)
    bores[bore_name(static_cast<Bore>(b))] = {{"prior", vec2(prior.machine().bores[b])},
                                              {"estimate", vec2(s.as_built.bores[b])},
                                              {"std", vec2(s.bore_std_mm[b])}};
  j["bores_mm"] = bores;
  Json params;
  params["names"] = s.parameter_names;
  params["estimate"] = std::vector<double>(s.parameters.data(), s.parameters.data() + s.parameters.size());
  std::vector<double> sd;
  for (int i = 0; i < s.covariance.rows(); ++i) sd.push_back(std::sqrt(std::max(0.0, s.covariance(i, i))));
  params["std"] = sd;
  Json corr = Json::array();
  for (int i = 0; i < s.correlation.rows(); ++i) {
    std::vector<double> row(static_cast<std::size_t>(s.correlation.cols()));
    for (int k = 0; k < s.correlation.cols(); ++k) row[static_cast<std::size_t>(k)] = s.correlation(i, k);
    corr.push_back(row);
  }
  params["correlation"] = corr;
  j["parameters"] = params;
  // Per pose, for the report page: residuals before and after.
  Json poses = Json::array();
  for (std::size_t p = 0; p < m.poses.size(); ++p) {
    Json obs = Json::array();
    double sum_before = 0.0, sum_after = 0.0;
    int values = 0;
    for (const ObservationResidual& r : s.residuals) {
      const Observation& o = m.observations[r.observation];
      if (o.pose != p) continue;
      const bool point = o.kind == ObservationKind::Point;
      sum_before += r.whitened_before * r.whitened_before;
      sum_after += r.whitened_after * r.whitened_after;
      values += point ? 2 : 1;
      obs.push_back({{"line", o.line},
                     {"kind", name(o.kind)},
                     {"target", o.target()},
                     {"sigma", o.sigma},
                     {"residual_before", point ? vec2(r.before) : Json(r.before.x())},
                     {"residual_after", point ? vec2(r.after) : Json(r.after.x())},
                     {"whitened_before", r.whitened_before},
                     {"whitened_after", r.whitened_after},
                     {"weight", r.weight},
                     {"suspected_outlier", r.suspected_outlier}});
    }
    poses.push_back({{"pose", m.poses[p].id},
                     {"line", m.poses[p].line},
                     {"boom_cyl_mm", m.poses[p].boom_cyl_mm},
                     {"bucket_cyl_mm", m.poses[p].bucket_cyl_mm},
                     {"rms_before", std::sqrt(sum_before / std::max(1, values))},
                     {"rms_after", std::sqrt(sum_after / std::max(1, values))},
                     {"observations", obs}});
  }
  j["poses"] = poses;
  Json outliers = Json::array();
  for (std::size_t i : s.suspected_outliers) {
    const ObservationResidual& r = s.residuals[i];
    const Observation& o = m.observations[r.observation];
    outliers.push_back({{"line", r.line}, {"pose", m.poses[o.pose].id}, {"kind", name(o.kind)}, {"target", o.target()},
                        {"whitened_after", r.whitened_after}, {"weight", r.weight}});
  }
  j["suspected_outliers"] = outliers;
  j["ceres"] = {{"brief_report", s.ceres_brief_report}};
  return j;
}

Json to_json(const PlanSummary& s, const Model& prior, ObservationKind kind) {
  Json j;
  j["format"] = kPlanFormat;
  j["machine"] = prior.machine().name;
  j["kind"] = name(kind);
  j["candidates"] = s.candidates;
  j["log_det_gain"] = s.log_det_gain;
  Json poses = Json::array();
  for (const PlannedPose& p : s.poses)
    poses.push_back({{"boom_cyl_mm", p.boom_cyl_mm}, {"bucket_cyl_mm", p.bucket_cyl_mm},
                     {"boom_angle_deg", p.boom_angle_deg}, {"bucket_angle_deg", p.bucket_angle_deg}});
  j["poses"] = poses;
  Json lengths = Json::object();
  for (int i = 0; i < kBorePairCount; ++i)
    lengths[s.length_keys[static_cast<std::size_t>(i)]] = {{"prior_std", s.prior_std_mm[static_cast<std::size_t>(i)]},
                                                           {"planned_std", s.planned_std_mm[static_cast<std::size_t>(i)]}};
  j["link_lengths_mm"] = lengths;
  return j;
}

}  // namespace zbar::calibration
