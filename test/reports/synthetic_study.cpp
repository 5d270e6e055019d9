#include "synthetic_study.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "zbar/kinematics/derivatives.hpp"
#include "zbar/kinematics/pose.hpp"
#include "zbar/kinematics/statics.hpp"
#include "zbar/reports/envelope.hpp"

namespace zbar::test {

namespace {

using json = nlohmann::ordered_json;

json ellipse_json(const reports::Ellipse& e) { return {{"a", e.a}, {"b", e.b}, {"angle_deg", e.angle_deg}}; }

json cov_json(const Eigen::Matrix2d& c) { return json::array({{c(0, 0), c(0, 1)}, {c(1, 0), c(1, 1)}}); }

double quantile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const double h = p * static_cast<double>(v.size() - 1);
  const auto i = static_cast<size_t>(std::floor(h));
  const size_t j = std::min(i + 1, v.size() - 1);
  return v[i] + (h - static_cast<double>(i)) * (v[j] - v[i]);
}

struct Moments {
  double mean = 0.0, std = 0.0;
};
Moments moments(const std::vector<double>& v) {
  Moments m;
  for (double x : v) m.mean += x;
  m.mean /= static_cast<double>(v.size());
  for (double x : v) m.std += (x - m.mean) * (x - m.mean);
  m.std = std::sqrt(m.std / static_cast<double>(v.size() - 1));
  return m;
}

}  // namespace

json synthetic_study(const Model& model, const SyntheticStudyOptions& o) {
  const Machine& m = model.machine();
  const double radius = m.tolerance.radius_mm;
  const double s = radius / std::sqrt(-2.0 * std::log(1.0 - 0.95));
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> normal(0.0, s);
  std::vector<Eigen::Matrix<double, kBoreParameterCount, 1>> deltas(static_cast<size_t>(o.samples));
  for (auto& d : deltas)
    for (int k = 0; k < kBoreParameterCount; ++k) d(k) = normal(rng);

  std::vector<std::pair<double, double>> poses{{model.reference_boom_cyl_mm(), model.reference_bucket_cyl_mm()}};
  const CylinderSpec& bc = model.boom_cylinder();
  const CylinderSpec& kc = model.bucket_cylinder();
  for (int r = 0; r < o.grid; ++r)
    for (int c = 0; c < o.grid; ++c) {
      const double fb = o.grid == 1 ? 0.5 : 0.15 + 0.7 * c / (o.grid - 1);
      const double fk = o.grid == 1 ? 0.5 : 0.15 + 0.7 * r / (o.grid - 1);
      poses.emplace_back(bc.retracted_mm + fb * bc.stroke_mm, kc.retracted_mm + fk * kc.stroke_mm);
    }

  json study;
  study["machine"] = m.name;
  study["method"] = o.dlm_only ? "dlm" : "mc";
  study["model"] = "bore";
  study["samples"] = o.dlm_only ? 0 : o.samples;
  study["seed"] = o.seed;
  study["tolerance"] = {{"distribution", "normal"}, {"radius_mm", radius}, {"containment", 0.95}, {"truncated", false},
                        {"sigma_mm", s}, {"overrides", json::object()}};
  json pose_list = json::array();
  const auto bores = model.bores();
  for (size_t pi = 0; pi < poses.size(); ++pi) {
    const auto [boom, bucket] = poses[pi];
    PoseData<double> d;
    if (solve_pose(model.geometry(), boom, bucket, d) != PoseStatus::Ok) continue;
    solve_rates(model.geometry(), boom, bucket, d);
    PoseJacobian J;
    pose_jacobian(model, bores, boom, bucket, m.full_scale_payload_kg, J);
    double capacity = 0.0;
    lift_capacity_kg(model, d, capacity);
    const CylinderForces<double> f = cylinder_forces(m, d, m.full_scale_payload_kg);
    json p;
    p["boom_cyl_mm"] = boom;
    p["bucket_cyl_mm"] = bucket;
    p["assembled_fraction"] = 1.0;
    json joints = json::object(), dlm_joints = json::object(), plot_joints = json::object();
    json contributions = json::object();
    auto shares = [&](auto row) {
      json out = json::object();
      double total = 0.0;
      for (int k = 0; k < kBoreParameterCount; ++k) total += row(k) * row(k);
      for (int b = 0; b < kBoreCount; ++b) {
        const double v = row(2 * b) * row(2 * b) + row(2 * b + 1) * row(2 * b + 1);
        out[bore_name(static_cast<Bore>(b))] = total > 0.0 ? v / total : 0.0;
      }
      return out;
    };
    for (int j = 0; j < kJointCount; ++j) {
      const auto S = J.joints.block<2, kBoreParameterCount>(2 * j, 0);
      const Eigen::Matrix2d dlm = s * s * S * S.transpose();
      std::vector<double> dx, dy;
      Eigen::Vector2d mean = Eigen::Vector2d::Zero();
      for (const auto& delta : deltas) {
        const Eigen::Vector2d v = o.dlm_only ? Eigen::Vector2d::Zero() : Eigen::Vector2d(S * delta);
        dx.push_back(v.x());
        dy.push_back(v.y());
        mean += v;
      }
      const std::string name(kJointNames[j]);
      const Vec2 nominal = d.joints[j];
      json js;
      js["nominal"] = {nominal.x(), nominal.y()};
      Eigen::Matrix2d cov = dlm;
      Eigen::Vector2d max_dev(0.0, 0.0);
      if (!o.dlm_only) {
        mean /= static_cast<double>(deltas.size());
        cov.setZero();
        for (size_t i = 0; i < dx.size(); ++i) {
          const Eigen::Vector2d e(dx[i] - mean.x(), dy[i] - mean.y());
          cov += e * e.transpose();
          max_dev = max_dev.cwiseMax(Eigen::Vector2d(std::abs(dx[i]), std::abs(dy[i])));
        }
        cov /= static_cast<double>(dx.size() - 1);
        cov(1, 0) = cov(0, 1);
      }
      js["mean"] = {nominal.x() + mean.x(), nominal.y() + mean.y()};
      js["cov"] = cov_json(cov);
      js["std"] = {std::sqrt(cov(0, 0)), std::sqrt(cov(1, 1))};
      js["ellipse95"] = ellipse_json(reports::ellipse_from_covariance(cov, 0.95));
      js["ellipse9973"] = ellipse_json(reports::ellipse_from_covariance(cov, 0.9973));
      if (!o.dlm_only) js["max_dev"] = {max_dev.x(), max_dev.y()};
      joints[name] = js;
      dlm_joints[name] = {{"cov", cov_json(dlm)}};
      if (pi == 0 && !o.dlm_only) plot_joints[name] = {{"dx", dx}, {"dy", dy}};
      contributions["joint:" + name + ":x"] = shares([&](int k) { return S(0, k); });
      contributions["joint:" + name + ":y"] = shares([&](int k) { return S(1, k); });
    }
    p["joints"] = joints;

    auto linear_samples = [&](const auto& row, double nominal) {
      std::vector<double> v;
      for (const auto& delta : deltas) v.push_back(nominal + (o.dlm_only ? 0.0 : row.dot(delta)));
      return v;
    };
    const Eigen::Matrix<double, 1, kBoreParameterCount> lift_row = J.lift_capacity_kg.block<1, kBoreParameterCount>(0, 0);
    const double lift_dlm = s * lift_row.norm();
    const std::vector<double> lift = linear_samples(lift_row, capacity);
    const Moments lm = o.dlm_only ? Moments{capacity, lift_dlm} : moments(lift);
    p["lift_capacity_kg"] = {{"nominal", capacity},
                             {"mean", lm.mean},
                             {"std", lm.std},
                             {"min", *std::min_element(lift.begin(), lift.end())},
                             {"max", *std::max_element(lift.begin(), lift.end())},
                             {"q00135", o.dlm_only ? capacity - 3 * lift_dlm : quantile(lift, 0.00135)},
                             {"q99865", o.dlm_only ? capacity + 3 * lift_dlm : quantile(lift, 0.99865)},
                             {"se_mean", lm.std / std::sqrt(static_cast<double>(o.samples))},
                             {"se_std", lm.std / std::sqrt(2.0 * (o.samples - 1))}};
    contributions["lift_capacity"] = shares([&](int k) { return lift_row(k); });

    json forces = json::object(), dlm_forces = json::object(), plot_forces = json::object();
    const std::pair<const char*, std::pair<double, Eigen::Matrix<double, 1, kBoreParameterCount>>> force_rows[] = {
        {"boom", {f.boom_N, J.boom_force_N.block<1, kBoreParameterCount>(0, 0)}},
        {"bucket", {f.bucket_N, J.bucket_force_N.block<1, kBoreParameterCount>(0, 0)}}};
    for (const auto& [name, nr] : force_rows) {
      const std::vector<double> v = linear_samples(nr.second, nr.first);
      const Moments fm = o.dlm_only ? Moments{nr.first, s * nr.second.norm()} : moments(v);
      forces[name] = {{"nominal", nr.first}, {"mean", fm.mean}, {"std", fm.std}};
      dlm_forces[name] = {{"std", s * nr.second.norm()}};
      plot_forces[name] = v;
    }
    p["cylinder_force_N"] = forces;

    json links = json::object(), dlm_links = json::object(), plot_links = json::object();
    for (const BorePair& bp : bore_pairs()) {
      const Vec2 a = bores[index(bp.first)], b = bores[index(bp.second)];
      const Vec2 u = (b - a).normalized();
      Eigen::Matrix<double, 1, kBoreParameterCount> row = Eigen::Matrix<double, 1, kBoreParameterCount>::Zero();
      row(2 * index(bp.second)) = u.x();
      row(2 * index(bp.second) + 1) = u.y();
      row(2 * index(bp.first)) = -u.x();
      row(2 * index(bp.first) + 1) = -u.y();
      const double nominal = (b - a).norm();
      const std::vector<double> v = linear_samples(row, nominal);
      const Moments km = o.dlm_only ? Moments{nominal, s * row.norm()} : moments(v);
      const std::string key = bore_pair_name(bp);
      links[key] = {{"nominal", nominal}, {"mean", km.mean}, {"std", km.std}};
      dlm_links[key] = {{"std", s * row.norm()}};
      plot_links[key] = v;
    }
    p["link_lengths_mm"] = links;
    p["contributions"] = contributions;
    p["dlm"] = {{"joints", dlm_joints},
                {"lift_capacity_kg", {{"std", lift_dlm}}},
                {"cylinder_force_N", dlm_forces},
                {"link_lengths_mm", dlm_links}};
    if (pi == 0 && !o.dlm_only)
      p["plot_samples"] = {{"count", o.samples},
                           {"joints", plot_joints},
                           {"lift_capacity_kg", lift},
                           {"cylinder_force_N", plot_forces},
                           {"link_lengths_mm", plot_links}};
    pose_list.push_back(std::move(p));
  }
  study["poses"] = pose_list;
  return study;
}

}  // namespace zbar::test
