#include "study_document.hpp"

#include <algorithm>
#include <cmath>

namespace zbar::reports::study {

std::optional<double> optional_number(const Node& n, std::string_view key) {
  if (auto c = n.find(key)) return c->number();
  return std::nullopt;
}

std::string ratio_text(const std::optional<double>& num, const std::optional<double>& den) {
  if (!num || !den || !(*den > 0.0)) return "—";
  return fixed(*num / *den, 3);
}

ScalarStats scalar_stats(const Node& n, const std::string& name) {
  ScalarStats s;
  s.name = name;
  s.nominal = optional_number(n, "nominal");
  s.mean = optional_number(n, "mean");
  s.std = optional_number(n, "std");
  s.min = optional_number(n, "min");
  s.max = optional_number(n, "max");
  return s;
}

PoseStats read_pose(const Node& p, size_t index, const std::string& method) {
  PoseStats ps;
  ps.index = index;
  ps.boom_cyl_mm = p.at("boom_cyl_mm").number();
  ps.bucket_cyl_mm = p.at("bucket_cyl_mm").number();
  ps.assembled_fraction = optional_number(p, "assembled_fraction");
  if (auto status = p.find("nominal_status")) {
    ps.nominal_status = status->text();
    return ps;
  }
  const std::optional<Node> dlm = p.find("dlm");
  const std::optional<Node> plot = p.find("plot_samples");
  const Node joints = p.at("joints");
  for (const std::string& name : joints.keys()) {
    const Node j = joints.at(name);
    JointStats js;
    js.name = name;
    js.nominal = j.at("nominal").vec2();
    js.mean_offset = j.at("mean").vec2() - js.nominal;
    // Every covariance is drawn as an ellipse somewhere, so each must be one (symmetric,
    // positive semi-definite) when read, not when a figure needs it.
    auto covariance = [](const Node& n) {
      const Eigen::Matrix2d c = n.mat2();
      try {
        (void)ellipse_from_covariance(c, kP95);
      } catch (const std::invalid_argument& e) {
        n.fail(e.what());
      }
      return c;
    };
    js.cov = covariance(j.at("cov"));
    try {
      // The engine's ellipses when it wrote them, otherwise the same definition here.
      js.e95 = j.has("ellipse95") ? j.at("ellipse95").ellipse() : ellipse_from_covariance(js.cov, kP95);
      js.e9973 = j.has("ellipse9973") ? j.at("ellipse9973").ellipse() : ellipse_from_covariance(js.cov, kP9973);
    } catch (const std::invalid_argument& e) {
      j.at("cov").fail(e.what());
    }
    if (auto m = j.find("max_dev")) js.max_dev = m->vec2();
    if (dlm)
      if (auto dj = dlm->find("joints"))
        if (auto d = dj->find(name)) js.dlm_cov = covariance(d->at("cov"));
    if (plot)
      if (auto pj = plot->find("joints"))
        if (auto d = pj->find(name)) {
          JointSamples s;
          s.dx = d->at("dx").numbers();
          s.dy = d->at("dy").numbers();
          if (s.dx.size() != s.dy.size()) d->fail("dx and dy differ in length");
          js.samples = std::move(s);
        }
    ps.joints.push_back(std::move(js));
  }
  if (auto lift = p.find("lift_capacity_kg"); lift && lift->raw().is_object()) {
    ps.lift = lift;
    ps.has_lift = true;
    ps.lift_nominal = optional_number(*lift, "nominal");
    ps.lift_std = optional_number(*lift, "std");
  }
  if (dlm) {
    if (auto l = dlm->find("lift_capacity_kg")) ps.lift_dlm_std = optional_number(*l, "std");
  }
  if (auto f = p.find("cylinder_force_N")) {
    for (const std::string& name : f->keys()) {
      ScalarStats s = scalar_stats(f->at(name), name);
      if (dlm)
        if (auto df = dlm->find("cylinder_force_N"))
          if (auto d = df->find(name)) s.dlm_std = optional_number(*d, "std");
      ps.forces.push_back(std::move(s));
    }
  }
  if (auto l = p.find("link_lengths_mm")) {
    for (const std::string& name : l->keys()) {
      ScalarStats s = scalar_stats(l->at(name), name);
      if (dlm)
        if (auto dl = dlm->find("link_lengths_mm"))
          if (auto d = dl->find(name)) s.dlm_std = optional_number(*d, "std");
      ps.links.push_back(std::move(s));
    }
  }
  if (plot) {
    if (auto c = plot->find("count")) ps.sample_count = static_cast<size_t>(c->number());
    if (auto l = plot->find("lift_capacity_kg")) ps.lift_samples = l->numbers();
    if (auto f = plot->find("cylinder_force_N"))
      for (ScalarStats& s : ps.forces)
        if (auto v = f->find(s.name)) s.samples = v->numbers();
    if (auto l = plot->find("link_lengths_mm"))
      for (ScalarStats& s : ps.links)
        if (auto v = l->find(s.name)) s.samples = v->numbers();
  }
  ps.rotations = p.find("rotations_deg");
  if (dlm) ps.dlm_rotations = dlm->find("rotations_deg");
  ps.contributions = p.find("contributions");
  ps.contributions_regression = p.find("contributions_regression");
  (void)method;
  return ps;
}

PoseStats summary_pose(const tolerance::StudyResult& res, size_t index, const std::string& source) {
  const tolerance::PoseResult& r = res.poses.at(index);
  const std::string at = "/poses/" + std::to_string(index);
  auto fail = [&](const std::string& pointer, const std::string& what) -> void {
    throw StudyFormatError(source + ": " + at + pointer + ": " + what);
  };
  auto finite = [&](double v, const std::string& pointer) {
    if (!std::isfinite(v)) fail(pointer, "is not finite");
    return v;
  };
  auto finite2 = [&](const Eigen::Vector2d& v, const std::string& pointer) {
    for (int i = 0; i < 2; ++i) (void)finite(v(i), pointer + "/" + std::to_string(i));
    return v;
  };
  // As read_pose's: every covariance is drawn as an ellipse somewhere. Returns its 95 %
  // ellipse (zbar::error_ellipse's, once the covariance is checked: what the document holds).
  auto covariance = [&](const Eigen::Matrix2d& c, const std::string& pointer) {
    for (int i = 0; i < 2; ++i)
      for (int k = 0; k < 2; ++k) (void)finite(c(i, k), pointer + "/" + std::to_string(i) + "/" + std::to_string(k));
    Ellipse e95;
    try {
      e95 = ellipse_from_covariance(c, kP95);
    } catch (const std::invalid_argument& e) {
      fail(pointer, e.what());
    }
    return e95;
  };
  const bool sampled = res.options.method != tolerance::Method::Dlm;
  PoseStats ps;
  ps.index = index;
  ps.boom_cyl_mm = finite(r.pose.boom_cyl_mm, "/boom_cyl_mm");
  ps.bucket_cyl_mm = finite(r.pose.bucket_cyl_mm, "/bucket_cyl_mm");
  if (r.nominal_status != PoseStatus::Ok) {
    ps.assembled_fraction = 0.0;
    ps.nominal_status = describe(r.nominal_status);
    return ps;
  }
  ps.assembled_fraction = finite(sampled ? r.assembled_fraction() : 1.0, "/assembled_fraction");
  for (int j = 0; j < kJointCount; ++j) {
    const tolerance::JointStats& s = r.joints[j];
    JointStats js;
    js.name = std::string(kJointNames[j]);
    const std::string jp = "/joints/" + js.name;
    js.nominal = finite2(s.nominal, jp + "/nominal");
    js.mean_offset = finite2(s.mean, jp + "/mean") - js.nominal;
    js.cov = s.cov;
    // The engine's ellipses, as the document writes them.
    js.e95 = covariance(s.cov, jp + "/cov");
    js.e9973 = error_ellipse(s.cov, kP9973);
    for (double v : {js.e95.a, js.e95.b, js.e95.angle_deg}) (void)finite(v, jp + "/ellipse95");
    for (double v : {js.e9973.a, js.e9973.b, js.e9973.angle_deg}) (void)finite(v, jp + "/ellipse9973");
    if (sampled) js.max_dev = finite2(s.max_dev, jp + "/max_dev");
    (void)covariance(r.dlm.joint_cov[j], "/dlm/joints/" + js.name + "/cov");
    js.dlm_cov = r.dlm.joint_cov[j];
    ps.joints.push_back(std::move(js));
  }
  if (r.lift_defined) {
    ps.has_lift = true;
    ps.lift_nominal = finite(r.lift_capacity_kg.nominal, "/lift_capacity_kg/nominal");
    ps.lift_std = finite(r.lift_capacity_kg.std, "/lift_capacity_kg/std");
    ps.lift_dlm_std = finite(r.dlm.lift_capacity_std_kg, "/dlm/lift_capacity_kg/std");
  }
  return ps;
}

std::string pose_heading(const PoseStats& p) {
  return "Pose " + std::to_string(p.index + 1) + ": boom cylinder " + fixed(p.boom_cyl_mm, 1) + " mm, bucket cylinder " +
         fixed(p.bucket_cyl_mm, 1) + " mm";
}

Agreement joint_agreement(const PoseStats& p) {
  Agreement a;
  for (const JointStats& j : p.joints) {
    if (!j.dlm_cov) continue;
    for (int axis = 0; axis < 2; ++axis) {
      const double d = sigma(*j.dlm_cov, axis);
      if (!(d > 0.0)) continue;
      const double dev = std::abs(sigma(j.cov, axis) / d - 1.0);
      if (!a.any || dev > a.worst) {
        a.worst = dev;
        a.where = j.name + (axis == 0 ? " x" : " y");
        a.any = true;
      }
    }
  }
  return a;
}

const JointStats* largest_ellipse_joint(const PoseStats& p) {
  const JointStats* best = nullptr;
  for (const JointStats& j : p.joints)
    if (!best || j.e9973.a > best->e9973.a) best = &j;
  return best;
}
}  // namespace zbar::reports::study
