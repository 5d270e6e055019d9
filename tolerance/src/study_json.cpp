#include "zbar/tolerance/study_json.hpp"

#include <cmath>

#include "zbar/kinematics/number_text.hpp"

namespace zbar::tolerance {

namespace {

using json = nlohmann::ordered_json;

json pair(const Vec2& v) { return json::array({v.x(), v.y()}); }
json matrix(const Eigen::Matrix2d& m) {
  return json::array({json::array({m(0, 0), m(0, 1)}), json::array({m(1, 0), m(1, 1)})});
}
json ellipse(const Eigen::Matrix2d& cov, double p) {
  const Ellipse e = error_ellipse(cov, p);
  return json{{"a", e.a}, {"b", e.b}, {"angle_deg", e.angle_deg}};
}

// Plot samples are for plots: a fixed resolution keeps files small and still far below
// any spread they show.
// Dividing by the (exact) power of ten gives the double nearest the decimal, so the
// shortest round-trip text is the short decimal.
json rounded(const std::vector<double>& v, int decimals) {
  const double scale = std::pow(10.0, decimals);
  json a = json::array();
  for (double x : v) a.push_back(std::round(x * scale) / scale);
  return a;
}

json contributions(const std::vector<Contribution>& list, const Perturbation& pert) {
  json out = json::object();
  for (const Contribution& c : list) {
    json shares = json::object();
    for (int k = 0; k < pert.input_count(); ++k) shares[pert.input_name(k)] = c.shares[k];
    out[c.output] = shares;
  }
  return out;
}

json pose_json(const StudyResult& res, const PoseResult& r, std::size_t number) {
  const bool sampled = res.options.method != Method::Dlm;
  json p;
  p["pose"] = number;  // from 1, as on the terminal, in the CSV, the page and the figure names
  p["boom_cyl_mm"] = r.pose.boom_cyl_mm;
  p["bucket_cyl_mm"] = r.pose.bucket_cyl_mm;
  if (r.nominal_status != PoseStatus::Ok) {
    p["assembled_fraction"] = 0.0;
    p["nominal_status"] = describe(r.nominal_status);
    return p;
  }
  p["assembled_fraction"] = sampled ? r.assembled_fraction() : 1.0;
  json joints = json::object();
  for (int j = 0; j < kJointCount; ++j) {
    const JointStats& s = r.joints[j];
    json jj;
    jj["nominal"] = pair(s.nominal);
    jj["mean"] = pair(s.mean);
    jj["cov"] = matrix(s.cov);
    jj["ellipse95"] = ellipse(s.cov, 0.95);
    if (sampled) jj["max_dev"] = pair(s.max_dev);
    jj["std"] = pair(s.std);
    jj["ellipse9973"] = ellipse(s.cov, 0.9973);
    if (sampled) jj["se"] = {{"mean", pair(s.se_mean)}, {"std", pair(s.se_std)}};
    joints[std::string(kJointNames[j])] = jj;
  }
  p["joints"] = joints;

  auto scalar = [&](const ScalarStats& s, bool with_range) {
    json o;
    o["nominal"] = s.nominal;
    o["mean"] = s.mean;
    o["std"] = s.std;
    if (with_range && sampled) {
      o["min"] = s.min;
      o["max"] = s.max;
    }
    if (sampled) {
      o["se_mean"] = s.se_mean;
      o["se_std"] = s.se_std;
    }
    return o;
  };
  if (r.lift_defined) {
    const ScalarStats& l = r.lift_capacity_kg;
    json lj;
    lj["nominal"] = l.nominal;
    lj["mean"] = l.mean;
    lj["std"] = l.std;
    if (sampled) {
      lj["min"] = l.min;
      lj["max"] = l.max;
    }
    lj["q00135"] = r.q00135.value;
    lj["q99865"] = r.q99865.value;
    if (sampled) {
      lj["se_mean"] = l.se_mean;
      lj["se_std"] = l.se_std;
      lj["q00135_ci"] = json::array({r.q00135.ci_low, r.q00135.ci_high});
      lj["q99865_ci"] = json::array({r.q99865.ci_low, r.q99865.ci_high});
      lj["count"] = l.count;
    }
    p["lift_capacity_kg"] = lj;
  } else {
    p["lift_capacity_kg"] = nullptr;
  }
  p["cylinder_force_N"] = {{"boom", scalar(r.boom_force_N, true)}, {"bucket", scalar(r.bucket_force_N, true)}};
  // The same forces as head-side pressures (all cylinders of a kind together; negative: the
  // cylinder pulls, and the rod side carries it).
  auto pressure = [&](const ScalarStats& force, double area_mm2) {
    ScalarStats s = force;
    for (double* v : {&s.nominal, &s.mean, &s.std, &s.min, &s.max, &s.se_mean, &s.se_std}) *v /= area_mm2;
    return scalar(s, true);
  };
  if (res.boom_head_area_mm2 > 0.0 && res.bucket_head_area_mm2 > 0.0)
    p["cylinder_head_pressure_MPa"] = {{"boom", pressure(r.boom_force_N, res.boom_head_area_mm2)},
                                       {"bucket", pressure(r.bucket_force_N, res.bucket_head_area_mm2)}};
  json links = json::object();
  for (int k = 0; k < kBorePairCount; ++k) links[bore_pair_name(bore_pairs()[k])] = scalar(r.link_lengths_mm[k], true);
  p["link_lengths_mm"] = links;
  json rot = json::object();
  for (int k = 0; k < kMovingBodyCount; ++k) rot[std::string(name(static_cast<Body>(k + 1)))] = scalar(r.rotations_deg[k], false);
  p["rotations_deg"] = rot;
  p["contributions"] = contributions(r.contributions, res.perturbation);
  if (sampled) p["contributions_regression"] = contributions(r.contributions_regression, res.perturbation);

  json dlm;
  json dj = json::object();
  for (int j = 0; j < kJointCount; ++j) dj[std::string(kJointNames[j])] = {{"cov", matrix(r.dlm.joint_cov[j])}};
  dlm["joints"] = dj;
  dlm["lift_capacity_kg"] = r.lift_defined ? json{{"std", r.dlm.lift_capacity_std_kg}} : json(nullptr);
  dlm["cylinder_force_N"] = {{"boom", {{"std", r.dlm.boom_force_std_N}}}, {"bucket", {{"std", r.dlm.bucket_force_std_N}}}};
  json dl = json::object();
  for (int k = 0; k < kBorePairCount; ++k) dl[bore_pair_name(bore_pairs()[k])] = {{"std", r.dlm.link_length_std_mm[k]}};
  dlm["link_lengths_mm"] = dl;
  json dr = json::object();
  for (int k = 0; k < kMovingBodyCount; ++k) dr[std::string(name(static_cast<Body>(k + 1)))] = {{"std", r.dlm.rotation_std_deg[k]}};
  dlm["rotations_deg"] = dr;
  p["dlm"] = dlm;

  if (sampled && res.options.plot_samples > 0 && r.plot.kept) {
    const PlotSamples& ps = r.plot;
    json pj;
    pj["count"] = ps.count;
    json pjj = json::object();
    for (int j = 0; j < kJointCount; ++j)
      pjj[std::string(kJointNames[j])] = {{"dx", rounded(ps.dx[j], 6)}, {"dy", rounded(ps.dy[j], 6)}};
    pj["joints"] = pjj;
    pj["lift_capacity_kg"] = rounded(ps.lift_capacity_kg, 4);
    pj["cylinder_force_N"] = {{"boom", rounded(ps.boom_force_N, 2)}, {"bucket", rounded(ps.bucket_force_N, 2)}};
    json pl = json::object();
    for (int k = 0; k < kBorePairCount; ++k) pl[bore_pair_name(bore_pairs()[k])] = rounded(ps.link_length_mm[k], 6);
    pj["link_lengths_mm"] = pl;
    p["plot_samples"] = pj;
  }
  return p;
}

}  // namespace

nlohmann::ordered_json to_json(const StudyResult& res) {
  json j;
  j["format"] = kStudyFormat;
  j["machine"] = res.machine;
  j["method"] = ToString(res.options.method);
  j["model"] = ToString(res.tolerance.model);
  j["samples"] = res.options.method == Method::Dlm ? 0 : res.options.samples;
  j["seed"] = res.options.seed;
  // Cylinder forces and pressures are those holding this payload (the full-scale payload).
  j["cylinder_forces_payload_kg"] = res.force_payload_kg;
  json t;
  t["distribution"] = ToString(res.tolerance.distribution);
  t["radius_mm"] = res.tolerance.radius_mm;
  t["containment"] = res.tolerance.containment;
  t["truncated"] = res.options.truncated && res.tolerance.distribution == ToleranceDistribution::Normal;
  if (res.tolerance.distribution == ToleranceDistribution::Normal)
    t["sigma_mm"] = normal_sigma_mm(res.tolerance.radius_mm, res.tolerance.containment);
  json ov = json::object();
  for (int k = 0; k < kJointCount; ++k)
    if (res.tolerance.joint_radius_mm[k]) ov[std::string(kJointNames[k])] = *res.tolerance.joint_radius_mm[k];
  t["overrides"] = ov;
  j["tolerance"] = t;
  if (res.options.method == Method::Qmc || res.options.method == Method::LatinHypercube)
    j["replicates"] = res.options.replicates;
  json poses = json::array();
  for (std::size_t k = 0; k < res.poses.size(); ++k) poses.push_back(pose_json(res, res.poses[k], k + 1));
  j["poses"] = poses;
  return j;
}

std::string summary_csv(const StudyResult& res) {
  std::string s = "pose,boom_cyl_mm,bucket_cyl_mm,assembled_fraction";
  for (int j = 0; j < kJointCount; ++j) {
    const std::string J(kJointNames[j]);
    s += "," + J + "_std_x_mm," + J + "_std_y_mm," + J + "_ellipse95_a_mm," + J + "_ellipse95_b_mm";
  }
  s += ",lift_nominal_kg,lift_mean_kg,lift_std_kg,lift_min_kg,lift_max_kg,lift_q00135_kg,lift_q99865_kg";
  s += ",force_payload_kg,boom_force_mean_N,boom_force_std_N,bucket_force_mean_N,bucket_force_std_N";
  s += ",boom_head_pressure_mean_MPa,boom_head_pressure_std_MPa,bucket_head_pressure_mean_MPa,bucket_head_pressure_std_MPa\n";
  auto num = [&](double v) {
    s += ',';
    append_exact_text(s, v);
  };
  for (std::size_t p = 0; p < res.poses.size(); ++p) {
    const PoseResult& r = res.poses[p];
    s += std::to_string(p + 1);  // poses are numbered from 1 everywhere
    num(r.pose.boom_cyl_mm);
    num(r.pose.bucket_cyl_mm);
    if (r.nominal_status != PoseStatus::Ok) {
      num(0.0);
      for (int k = 0; k < 4 * kJointCount + 16; ++k) s += ',';
      s += '\n';
      continue;
    }
    num(res.options.method == Method::Dlm ? 1.0 : r.assembled_fraction());
    for (int j = 0; j < kJointCount; ++j) {
      const Ellipse e = error_ellipse(r.joints[j].cov, 0.95);
      num(r.joints[j].std.x());
      num(r.joints[j].std.y());
      num(e.a);
      num(e.b);
    }
    if (r.lift_defined) {
      const ScalarStats& l = r.lift_capacity_kg;
      for (double v : {l.nominal, l.mean, l.std, l.min, l.max, r.q00135.value, r.q99865.value}) num(v);
    } else {
      s += ",,,,,,,";
    }
    num(res.force_payload_kg);
    num(r.boom_force_N.mean);
    num(r.boom_force_N.std);
    num(r.bucket_force_N.mean);
    num(r.bucket_force_N.std);
    const double boom_area = res.boom_head_area_mm2 > 0.0 ? res.boom_head_area_mm2 : 1.0;
    const double bucket_area = res.bucket_head_area_mm2 > 0.0 ? res.bucket_head_area_mm2 : 1.0;
    num(r.boom_force_N.mean / boom_area);
    num(r.boom_force_N.std / boom_area);
    num(r.bucket_force_N.mean / bucket_area);
    num(r.bucket_force_N.std / bucket_area);
    s += '\n';
  }
  return s;
}

}  // namespace zbar::tolerance
