#include "zbar/tolerance/study_json.hpp"

#include <cmath>

#include <algorithm>
#include <stdexcept>
#include <utility>
#include <vector>

#include <tbb/info.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include "json_text.hpp"
#include "zbar/kinematics/number_text.hpp"

namespace zbar::tolerance {

namespace {

using json = nlohmann::ordered_json;
using detail::JsonText;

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
    out[c.output] = std::move(shares);
  }
  return out;
}

// summary: only the members keep_pose_summary keeps (the same tree, without building the rest).
json pose_json(const StudyResult& res, const PoseResult& r, std::size_t number, bool summary) {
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
    if (!summary) jj["std"] = pair(s.std);
    jj["ellipse9973"] = ellipse(s.cov, 0.9973);
    if (sampled && !summary) jj["se"] = {{"mean", pair(s.se_mean)}, {"std", pair(s.se_std)}};
    joints[std::string(kJointNames[j])] = std::move(jj);
  }
  p["joints"] = std::move(joints);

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
    p["lift_capacity_kg"] = std::move(lj);
  } else {
    p["lift_capacity_kg"] = nullptr;
  }
  if (summary) {
    json dlm;
    json dj = json::object();
    for (int j = 0; j < kJointCount; ++j) dj[std::string(kJointNames[j])] = {{"cov", matrix(r.dlm.joint_cov[j])}};
    dlm["joints"] = std::move(dj);
    dlm["lift_capacity_kg"] = r.lift_defined ? json{{"std", r.dlm.lift_capacity_std_kg}} : json(nullptr);
    p["dlm"] = std::move(dlm);
    return p;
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
  p["link_lengths_mm"] = std::move(links);
  json rot = json::object();
  for (int k = 0; k < kMovingBodyCount; ++k) rot[std::string(name(static_cast<Body>(k + 1)))] = scalar(r.rotations_deg[k], false);
  p["rotations_deg"] = std::move(rot);
  p["contributions"] = contributions(r.contributions, res.perturbation);
  if (sampled) p["contributions_regression"] = contributions(r.contributions_regression, res.perturbation);

  json dlm;
  json dj = json::object();
  for (int j = 0; j < kJointCount; ++j) dj[std::string(kJointNames[j])] = {{"cov", matrix(r.dlm.joint_cov[j])}};
  dlm["joints"] = std::move(dj);
  dlm["lift_capacity_kg"] = r.lift_defined ? json{{"std", r.dlm.lift_capacity_std_kg}} : json(nullptr);
  dlm["cylinder_force_N"] = {{"boom", {{"std", r.dlm.boom_force_std_N}}}, {"bucket", {{"std", r.dlm.bucket_force_std_N}}}};
  json dl = json::object();
  for (int k = 0; k < kBorePairCount; ++k) dl[bore_pair_name(bore_pairs()[k])] = {{"std", r.dlm.link_length_std_mm[k]}};
  dlm["link_lengths_mm"] = std::move(dl);
  json dr = json::object();
  for (int k = 0; k < kMovingBodyCount; ++k) dr[std::string(name(static_cast<Body>(k + 1)))] = {{"std", r.dlm.rotation_std_deg[k]}};
  dlm["rotations_deg"] = std::move(dr);
  p["dlm"] = std::move(dlm);

  if (sampled && res.options.plot_samples > 0 && r.plot.kept) {
    const PlotSamples& ps = r.plot;
    json pj;
    pj["count"] = ps.count;
    json pjj = json::object();
    for (int j = 0; j < kJointCount; ++j)
      pjj[std::string(kJointNames[j])] = {{"dx", rounded(ps.dx[j], 6)}, {"dy", rounded(ps.dy[j], 6)}};
    pj["joints"] = std::move(pjj);
    pj["lift_capacity_kg"] = rounded(ps.lift_capacity_kg, 4);
    pj["cylinder_force_N"] = {{"boom", rounded(ps.boom_force_N, 2)}, {"bucket", rounded(ps.bucket_force_N, 2)}};
    json pl = json::object();
    for (int k = 0; k < kBorePairCount; ++k) pl[bore_pair_name(bore_pairs()[k])] = rounded(ps.link_length_mm[k], 6);
    pj["link_lengths_mm"] = std::move(pl);
    p["plot_samples"] = std::move(pj);
  }
  return p;
}

// pose_json's document written as text (JsonText), member for member in pose_json's order:
// the streamed writer's path, which must give dump()'s bytes of pose_json
// (Study.StreamedJsonEqualsTheWholeDocument and StudyCli.StreamedStudyEqualsTheWholeDocument).
void write_pose_text(JsonText& w, const StudyResult& res, const PoseResult& r, std::size_t number) {
  const bool sampled = res.options.method != Method::Dlm;
  w.begin_object();
  w.key("pose");
  w.integer(static_cast<std::int64_t>(number));
  w.key("boom_cyl_mm");
  w.number(r.pose.boom_cyl_mm);
  w.key("bucket_cyl_mm");
  w.number(r.pose.bucket_cyl_mm);
  if (r.nominal_status != PoseStatus::Ok) {
    w.key("assembled_fraction");
    w.number(0.0);
    w.key("nominal_status");
    w.text(describe(r.nominal_status));
    w.end_object();
    return;
  }
  w.key("assembled_fraction");
  w.number(sampled ? r.assembled_fraction() : 1.0);
  auto pair = [&](const Vec2& v) { w.pair(v.x(), v.y()); };
  auto matrix = [&](const Eigen::Matrix2d& m) {
    w.begin_array();
    w.pair(m(0, 0), m(0, 1));
    w.pair(m(1, 0), m(1, 1));
    w.end_array();
  };
  auto ellipse = [&](const Eigen::Matrix2d& cov, double p) {
    const Ellipse e = error_ellipse(cov, p);
    w.begin_object();
    w.key("a");
    w.number(e.a);
    w.key("b");
    w.number(e.b);
    w.key("angle_deg");
    w.number(e.angle_deg);
    w.end_object();
  };
  w.key("joints");
  w.begin_object();
  for (int j = 0; j < kJointCount; ++j) {
    const JointStats& s = r.joints[j];
    w.key(kJointNames[j]);
    w.begin_object();
    w.key("nominal");
    pair(s.nominal);
    w.key("mean");
    pair(s.mean);
    w.key("cov");
    matrix(s.cov);
    w.key("ellipse95");
    ellipse(s.cov, 0.95);
    if (sampled) {
      w.key("max_dev");
      pair(s.max_dev);
    }
    w.key("std");
    pair(s.std);
    w.key("ellipse9973");
    ellipse(s.cov, 0.9973);
    if (sampled) {
      w.key("se");
      w.begin_object();
      w.key("mean");
      pair(s.se_mean);
      w.key("std");
      pair(s.se_std);
      w.end_object();
    }
    w.end_object();
  }
  w.end_object();

  auto member = [&](std::string_view k, double v) {
    w.key(k);
    w.number(v);
  };
  auto scalar = [&](const ScalarStats& s, bool with_range) {
    w.begin_object();
    member("nominal", s.nominal);
    member("mean", s.mean);
    member("std", s.std);
    if (with_range && sampled) {
      member("min", s.min);
      member("max", s.max);
    }
    if (sampled) {
      member("se_mean", s.se_mean);
      member("se_std", s.se_std);
    }
    w.end_object();
  };
  w.key("lift_capacity_kg");
  if (r.lift_defined) {
    const ScalarStats& l = r.lift_capacity_kg;
    w.begin_object();
    member("nominal", l.nominal);
    member("mean", l.mean);
    member("std", l.std);
    if (sampled) {
      member("min", l.min);
      member("max", l.max);
    }
    member("q00135", r.q00135.value);
    member("q99865", r.q99865.value);
    if (sampled) {
      member("se_mean", l.se_mean);
      member("se_std", l.se_std);
      w.key("q00135_ci");
      w.pair(r.q00135.ci_low, r.q00135.ci_high);
      w.key("q99865_ci");
      w.pair(r.q99865.ci_low, r.q99865.ci_high);
      w.key("count");
      w.integer(l.count);
    }
    w.end_object();
  } else {
    w.null();
  }
  w.key("cylinder_force_N");
  w.begin_object();
  w.key("boom");
  scalar(r.boom_force_N, true);
  w.key("bucket");
  scalar(r.bucket_force_N, true);
  w.end_object();
  auto pressure = [&](const ScalarStats& force, double area_mm2) {
    ScalarStats s = force;
    for (double* v : {&s.nominal, &s.mean, &s.std, &s.min, &s.max, &s.se_mean, &s.se_std}) *v /= area_mm2;
    scalar(s, true);
  };
  if (res.boom_head_area_mm2 > 0.0 && res.bucket_head_area_mm2 > 0.0) {
    w.key("cylinder_head_pressure_MPa");
    w.begin_object();
    w.key("boom");
    pressure(r.boom_force_N, res.boom_head_area_mm2);
    w.key("bucket");
    pressure(r.bucket_force_N, res.bucket_head_area_mm2);
    w.end_object();
  }
  static const std::array<std::string, kBorePairCount> link_names = [] {
    std::array<std::string, kBorePairCount> n;
    for (int k = 0; k < kBorePairCount; ++k) n[k] = bore_pair_name(bore_pairs()[k]);
    return n;
  }();
  w.key("link_lengths_mm");
  w.begin_object();
  for (int k = 0; k < kBorePairCount; ++k) {
    w.key(link_names[k]);
    scalar(r.link_lengths_mm[k], true);
  }
  w.end_object();
  w.key("rotations_deg");
  w.begin_object();
  for (int k = 0; k < kMovingBodyCount; ++k) {
    w.key(name(static_cast<Body>(k + 1)));
    scalar(r.rotations_deg[k], false);
  }
  w.end_object();
  std::vector<std::string> inputs(static_cast<std::size_t>(res.perturbation.input_count()));
  for (int k = 0; k < res.perturbation.input_count(); ++k) inputs[k] = res.perturbation.input_name(k);
  auto contributions = [&](const std::vector<Contribution>& list) {
    // As pose_json's object: a repeated output would keep its first place with the last shares.
    std::vector<const Contribution*> unique;
    for (const Contribution& c : list) {
      auto same = std::find_if(unique.begin(), unique.end(), [&](const Contribution* u) { return u->output == c.output; });
      if (same == unique.end()) unique.push_back(&c);
      else *same = &c;
    }
    w.begin_object();
    for (const Contribution* c : unique) {
      w.key(c->output);
      w.begin_object();
      for (int k = 0; k < res.perturbation.input_count(); ++k) member(inputs[k], c->shares[k]);
      w.end_object();
    }
    w.end_object();
  };
  w.key("contributions");
  contributions(r.contributions);
  if (sampled) {
    w.key("contributions_regression");
    contributions(r.contributions_regression);
  }

  w.key("dlm");
  w.begin_object();
  w.key("joints");
  w.begin_object();
  for (int j = 0; j < kJointCount; ++j) {
    w.key(kJointNames[j]);
    w.begin_object();
    w.key("cov");
    matrix(r.dlm.joint_cov[j]);
    w.end_object();
  }
  w.end_object();
  auto std_only = [&](double v) {
    w.begin_object();
    member("std", v);
    w.end_object();
  };
  w.key("lift_capacity_kg");
  if (r.lift_defined) std_only(r.dlm.lift_capacity_std_kg);
  else w.null();
  w.key("cylinder_force_N");
  w.begin_object();
  w.key("boom");
  std_only(r.dlm.boom_force_std_N);
  w.key("bucket");
  std_only(r.dlm.bucket_force_std_N);
  w.end_object();
  w.key("link_lengths_mm");
  w.begin_object();
  for (int k = 0; k < kBorePairCount; ++k) {
    w.key(link_names[k]);
    std_only(r.dlm.link_length_std_mm[k]);
  }
  w.end_object();
  w.key("rotations_deg");
  w.begin_object();
  for (int k = 0; k < kMovingBodyCount; ++k) {
    w.key(name(static_cast<Body>(k + 1)));
    std_only(r.dlm.rotation_std_deg[k]);
  }
  w.end_object();
  w.end_object();

  if (sampled && res.options.plot_samples > 0 && r.plot.kept) {
    const PlotSamples& ps = r.plot;
    auto rounded = [&](const std::vector<double>& v, int decimals) {
      const double scale = std::pow(10.0, decimals);
      w.begin_array();
      for (double x : v) w.rounded_number(x, scale);
      w.end_array();
    };
    w.key("plot_samples");
    w.begin_object();
    w.key("count");
    w.integer(ps.count);
    w.key("joints");
    w.begin_object();
    for (int j = 0; j < kJointCount; ++j) {
      w.key(kJointNames[j]);
      w.begin_object();
      w.key("dx");
      rounded(ps.dx[j], 6);
      w.key("dy");
      rounded(ps.dy[j], 6);
      w.end_object();
    }
    w.end_object();
    w.key("lift_capacity_kg");
    rounded(ps.lift_capacity_kg, 4);
    w.key("cylinder_force_N");
    w.begin_object();
    w.key("boom");
    rounded(ps.boom_force_N, 2);
    w.key("bucket");
    rounded(ps.bucket_force_N, 2);
    w.end_object();
    w.key("link_lengths_mm");
    w.begin_object();
    for (int k = 0; k < kBorePairCount; ++k) {
      w.key(link_names[k]);
      rounded(ps.link_length_mm[k], 6);
    }
    w.end_object();
    w.end_object();
  }
  w.end_object();
}

// Every study-level member, before the poses.
json study_head(const StudyResult& res) {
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
  return j;
}

}  // namespace

nlohmann::ordered_json to_json(const StudyResult& res) {
  json j = study_head(res);
  json poses = json::array();
  for (std::size_t k = 0; k < res.poses.size(); ++k) poses.push_back(pose_json(res, res.poses[k], k + 1, false));
  j["poses"] = std::move(poses);
  return j;
}

nlohmann::ordered_json to_json(const StudyResult& res, const std::function<bool(std::size_t)>& detailed) {
  json j = study_head(res);
  json poses = json::array();
  for (std::size_t k = 0; k < res.poses.size(); ++k) poses.push_back(pose_json(res, res.poses[k], k + 1, !detailed(k)));
  j["poses"] = std::move(poses);
  return j;
}

nlohmann::ordered_json to_json_detailed_only(const StudyResult& res, const std::function<bool(std::size_t)>& detailed) {
  json j = study_head(res);
  json poses = json::array();
  for (std::size_t k = 0; k < res.poses.size(); ++k) poses.push_back(detailed(k) ? pose_json(res, res.poses[k], k + 1, false) : json(nullptr));
  j["poses"] = std::move(poses);
  return j;
}

void keep_pose_summary(nlohmann::ordered_json& pose) {
  auto keep_only = [](json& object, std::initializer_list<std::string_view> keys) {
    if (!object.is_object()) return;
    for (auto it = object.begin(); it != object.end();) {
      if (std::find(keys.begin(), keys.end(), std::string_view(it.key())) == keys.end())
        it = object.erase(it);
      else
        ++it;
    }
  };
  keep_only(pose, {"pose", "boom_cyl_mm", "bucket_cyl_mm", "assembled_fraction", "nominal_status", "joints",
                   "lift_capacity_kg", "dlm"});
  if (!pose.is_object()) return;
  if (auto joints = pose.find("joints"); joints != pose.end() && joints->is_object())
    for (auto& j : *joints) keep_only(j, {"nominal", "mean", "cov", "ellipse95", "max_dev", "ellipse9973"});
  if (auto dlm = pose.find("dlm"); dlm != pose.end()) keep_only(*dlm, {"joints", "lift_capacity_kg"});
}

void write_json_text(const StudyResult& res, int indent, const std::function<void(std::string_view)>& sink, int threads,
                     std::size_t poses_per_block) {
  if (threads < 0) throw std::invalid_argument("write_json_text: threads " + std::to_string(threads) + " must be 0 (all cores) or positive");
  if (poses_per_block == 0) throw std::invalid_argument("write_json_text: poses_per_block must be positive");
  json head = study_head(res);
  head["poses"] = json::array();
  std::string text = head.dump(indent);
  // The document ends with its poses: `"poses":[]}` or `"poses": []\n}`.
  const std::string_view empty_tail = indent < 0 ? "[]}" : "[]\n}";
  if (text.size() < empty_tail.size() || text.compare(text.size() - empty_tail.size(), empty_tail.size(), empty_tail) != 0)
    throw std::logic_error("study JSON: the document does not end with its poses");
  text.resize(text.size() - empty_tail.size());
  text += '[';
  sink(text);
  // A block of poses as text: each pose's text depends on nothing but the pose and its
  // number, so blocks formatted on any thread, handed to the sink in order, are the bytes of
  // one loop over the poses.
  const std::size_t pose_count = res.poses.size();
  auto format_block = [&](std::size_t b, std::string& out) {
    const std::size_t first = b * poses_per_block;
    for (std::size_t p = first; p < first + std::min(pose_count - first, poses_per_block); ++p) {
      if (p > 0) out += ',';
      if (indent >= 0) {
        out += '\n';
        out.append(2 * static_cast<std::size_t>(indent), ' ');
      }
      detail::JsonText w(out, indent, 2);
      write_pose_text(w, res, res.poses[p], p + 1);
    }
  };
  // (Not (count + block - 1) / block: that wraps for a block near SIZE_MAX, "all in one".)
  const std::size_t blocks = pose_count / poses_per_block + (pose_count % poses_per_block != 0 ? 1 : 0);
  const int workers = threads > 0 ? threads : tbb::info::default_concurrency();
  if (workers == 1 || blocks <= 1) {
    for (std::size_t b = 0; b < blocks; ++b) {
      text.clear();
      format_block(b, text);
      sink(text);
    }
  } else {
    // At most two blocks per thread in flight: the text held stays bounded in the pose count.
    // The blocks' text lives in slots owned here, not in the items TBB passes between filters:
    // a pipeline cancelled by an exception (a pose that cannot be written, a sink that fails)
    // does not destroy the items still in flight, so a std::string item leaked its text
    // (LeakSanitizer, Study.StreamedJsonEqualsTheWholeDocument). Block b uses slot b % tokens:
    // the last filter is serial in order, so blocks leave in order and block b has left before
    // block b + tokens can enter.
    const std::size_t tokens = static_cast<std::size_t>(2 * workers);
    std::vector<std::string> slots(tokens);
    tbb::task_arena arena(workers);
    arena.execute([&] {
      std::size_t next = 0;
      tbb::parallel_pipeline(
          tokens,
          tbb::make_filter<void, std::size_t>(tbb::filter_mode::serial_in_order,
                                              [&](tbb::flow_control& fc) -> std::size_t {
                                                if (next == blocks) fc.stop();
                                                return next++;
                                              }) &
              tbb::make_filter<std::size_t, std::size_t>(tbb::filter_mode::parallel,
                                                         [&](std::size_t b) {
                                                           std::string& out = slots[b % tokens];
                                                           out.clear();
                                                           format_block(b, out);
                                                           return b;
                                                         }) &
              tbb::make_filter<std::size_t, void>(tbb::filter_mode::serial_in_order, [&](std::size_t b) {
                std::string& out = slots[b % tokens];
                sink(out);
                // Freed once written, so that memory is bounded by the blocks in flight.
                std::string().swap(out);
              }));
    });
  }
  text.clear();
  if (!res.poses.empty() && indent >= 0) {
    text += '\n';
    text.append(static_cast<std::size_t>(indent), ' ');
  }
  text += indent < 0 ? "]}\n" : "]\n}\n";
  sink(text);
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
