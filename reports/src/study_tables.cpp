#include "study_tables.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

namespace zbar::reports::study {


Table settings_table(const Node& study, size_t pose_count, const StudyReportOptions& o, const std::string& method) {
  Table t;
  t.caption = "Run settings";
  t.header = {"setting", "value"};
  auto row = [&](const std::string& k, const std::string& v) { t.rows.push_back({k, v}); };
  row("machine", study.at("machine").text());
  row("method", method);
  if (auto m = study.find("model")) row("tolerance model", m->text());
  if (auto s = study.find("samples")) row("samples", s->text());
  if (auto s = study.find("seed")) row("seed", s->text());
  if (auto r = study.find("replicates")) row("replicates", r->text());
  if (auto tol = study.find("tolerance")) {
    if (auto d = tol->find("distribution")) row("distribution", d->text());
    if (auto r = tol->find("radius_mm")) row("zone radius (mm)", sig(r->number(), 6));
    if (auto c = tol->find("containment")) row("containment", sig(c->number(), 6));
    if (auto tr = tol->find("truncated")) row("truncated at the zone", tr->text());
    if (auto s = tol->find("sigma_mm")) row("σ per axis (mm)", sig(s->number(), 6));
    if (auto ov = tol->find("overrides")) {
      std::string text;
      if (ov->raw().is_object()) {
        for (const std::string& k : ov->keys()) text += (text.empty() ? "" : ", ") + k + ": " + ov->at(k).raw().dump();
      } else {
        text = ov->raw().dump();
      }
      row("zone radius overrides (mm)", text.empty() ? "none" : text);
    }
  }
  row("poses", std::to_string(pose_count));
  // What a panel shows: every stored sample, or an even subsample of them.
  size_t stored = 0;
  if (auto ps = study.at("poses").array_size() > 0 ? study.at("poses").at(0).find("plot_samples") : std::nullopt)
    if (auto c = ps->find("count")) stored = static_cast<size_t>(c->number());
  row("scatter points per joint panel",
      stored == 0 ? std::string("none (the study stored no samples for plotting)")
                  : std::to_string(std::min(stored, static_cast<size_t>(o.max_scatter_points))) + " of the " +
                        std::to_string(stored) + " samples stored at the first pose");
  return t;
}

Table grid_table(const std::vector<PoseStats>& poses) {
  Table t;
  t.caption = "Every pose of the study";
  t.header = {"pose",
              "boom cyl (mm)",
              "bucket cyl (mm)",
              "assembled",
              "largest 99.73 % semi-axis (mm)",
              "at joint",
              "lift capacity nominal (kg)",
              "lift capacity σ (kg)",
              "DLM σ (kg)",
              "worst |σ MC/DLM − 1| (joint axis)"};
  for (const PoseStats& p : poses) {
    if (p.nominal_status) {
      std::vector<std::string> row{std::to_string(p.index + 1), fixed(p.boom_cyl_mm, 3), fixed(p.bucket_cyl_mm, 3),
                                   "does not assemble: " + *p.nominal_status};
      row.resize(t.header.size(), "—");
      t.rows.push_back(std::move(row));
      continue;
    }
    const JointStats* big = largest_ellipse_joint(p);
    const Agreement a = joint_agreement(p);
    const std::optional<double> nominal = p.lift_nominal, std = p.lift_std;
    t.rows.push_back({std::to_string(p.index + 1), fixed(p.boom_cyl_mm, 3), fixed(p.bucket_cyl_mm, 3),
                      p.assembled_fraction ? percent(*p.assembled_fraction, 2) : "—", big ? sig(big->e9973.a, 4) : "—",
                      big ? big->name : "—", fixed_or_dash(nominal, 1), sig_or_dash(std, 4), sig_or_dash(p.lift_dlm_std, 4),
                      a.any ? percent(a.worst, 2) + " (" + a.where + ")" : "—"});
  }
  t.note = "σ MC/DLM compares each joint's sampled standard deviation with the linearised (DLM) one; semi-axes are of the 99.73 % "
           "error ellipse of the joint's position.";
  return t;
}

Table joint_spread_table(const PoseStats& p, bool sampled) {
  Table t;
  t.caption = "Joint positions and spread (deviations from nominal, mm)";
  t.header = {"joint", "nominal x", "nominal y", "mean Δx", "mean Δy", "σx", "σy", "ρxy", "DLM σx", "DLM σy", "σx MC/DLM", "σy MC/DLM"};
  for (const JointStats& j : p.joints) {
    const double sx = sigma(j.cov, 0), sy = sigma(j.cov, 1);
    const std::string rho = sx > 0.0 && sy > 0.0 ? fixed(j.cov(0, 1) / (sx * sy), 3) : "—";
    std::optional<double> dx, dy;
    if (j.dlm_cov) {
      dx = sigma(*j.dlm_cov, 0);
      dy = sigma(*j.dlm_cov, 1);
    }
    t.rows.push_back({j.name, fixed(j.nominal.x(), 3), fixed(j.nominal.y(), 3), fixed(j.mean_offset.x(), 4),
                      fixed(j.mean_offset.y(), 4), sig(sx, 4), sig(sy, 4), rho, sig_or_dash(dx, 4), sig_or_dash(dy, 4),
                      sampled ? ratio_text(sx, dx) : "—", sampled ? ratio_text(sy, dy) : "—"});
  }
  t.note = sampled ? "σ and ρ from the sampled covariance; DLM from the first-order (linearised) covariance S Σ Sᵀ."
                   : "A linearised (DLM) study: σ and ρ are the linearised ones.";
  return t;
}

Table ellipse_table(const PoseStats& p) {
  Table t;
  t.caption = "Error ellipses (semi-axes mm, orientation of the major axis deg from +x)";
  t.header = {"joint", "95 % a", "95 % b", "95 % angle", "99.73 % a", "99.73 % b", "99.73 % angle", "DLM 99.73 % a", "DLM 99.73 % b",
              "max |Δx|", "max |Δy|"};
  for (const JointStats& j : p.joints) {
    std::optional<Ellipse> d;
    if (j.dlm_cov) d = ellipse_from_covariance(*j.dlm_cov, kP9973);
    t.rows.push_back({j.name, sig(j.e95.a, 4), sig(j.e95.b, 4), fixed(j.e95.angle_deg, 1), sig(j.e9973.a, 4), sig(j.e9973.b, 4),
                      fixed(j.e9973.angle_deg, 1), d ? sig(d->a, 4) : "—", d ? sig(d->b, 4) : "—",
                      j.max_dev ? sig(j.max_dev->x(), 4) : "—", j.max_dev ? sig(j.max_dev->y(), 4) : "—"});
  }
  return t;
}

Table lift_table(const PoseStats& p) {
  Table t;
  t.caption = "Lift capacity at this pose (kg)";
  t.header = {"statistic", "value", "± standard error / [confidence interval]"};
  const Node& l = *p.lift;
  const std::optional<double> nominal = optional_number(l, "nominal");
  auto row = [&](const std::string& k, std::string_view key, std::string_view err_key, int decimals) {
    const std::optional<double> v = optional_number(l, key);
    if (!v) return;
    std::string err = "";
    if (!err_key.empty())
      if (auto e = optional_number(l, err_key)) err = "± " + sig(*e, 3);
    t.rows.push_back({k, fixed(*v, decimals), err});
  };
  row("nominal", "nominal", "", 1);
  row("mean", "mean", "se_mean", 2);
  row("standard deviation", "std", "se_std", 3);
  row("minimum", "min", "", 1);
  row("maximum", "max", "", 1);
  auto quantile_row = [&](const std::string& k, std::string_view key, std::string_view ci_key) {
    const std::optional<double> v = optional_number(l, key);
    if (!v) return;
    std::string ci;
    if (auto c = l.find(ci_key)) {
      const std::vector<double> b = c->numbers();
      if (b.size() != 2) c->fail("expected [low, high]");
      ci = "[" + fixed(b[0], 1) + ", " + fixed(b[1], 1) + "]";
    }
    t.rows.push_back({k, fixed(*v, 1), ci});
  };
  quantile_row("0.135 % quantile", "q00135", "q00135_ci");
  quantile_row("99.865 % quantile", "q99865", "q99865_ci");
  if (p.lift_dlm_std) t.rows.push_back({"DLM standard deviation", fixed(*p.lift_dlm_std, 3), ""});
  const std::optional<double> lo = optional_number(l, "q00135"), hi = optional_number(l, "q99865");
  if (nominal && lo && hi && *nominal != 0.0)
    t.rows.push_back({"quantile range relative to nominal", fixed(100.0 * (*lo - *nominal) / *nominal, 3) + " % to +" +
                                                                 fixed(100.0 * (*hi - *nominal) / *nominal, 3) + " %",
                      ""});
  return t;
}

Table scalar_table(const std::string& caption, const std::vector<ScalarStats>& rows, int decimals, const std::string& unit) {
  Table t;
  t.caption = caption;
  t.header = {"output", "nominal (" + unit + ")", "mean (" + unit + ")", "σ (" + unit + ")", "DLM σ (" + unit + ")", "σ MC/DLM"};
  for (const ScalarStats& s : rows)
    t.rows.push_back({s.name, fixed_or_dash(s.nominal, decimals), fixed_or_dash(s.mean, decimals), sig_or_dash(s.std, 4),
                      sig_or_dash(s.dlm_std, 4), ratio_text(s.std, s.dlm_std)});
  return t;
}

Table rotations_table(const Node& r, const std::optional<Node>& dlm) {
  Table t;
  t.caption = "Body rotations from the reference orientation (deg)";
  std::vector<std::string> fields;
  for (const std::string& body : r.keys()) {
    const Node b = r.at(body);
    if (b.raw().is_object())
      for (const std::string& f : b.keys())
        if (std::find(fields.begin(), fields.end(), f) == fields.end()) fields.push_back(f);
  }
  if (fields.empty()) fields.push_back("value");
  t.header = {"body"};
  for (const std::string& f : fields) t.header.push_back(f);
  if (dlm) t.header.emplace_back("DLM std");
  for (const std::string& body : r.keys()) {
    const Node b = r.at(body);
    std::vector<std::string> row{body};
    for (const std::string& f : fields) {
      if (b.raw().is_number() && f == "value") {
        row.push_back(sig(b.number(), 6));
      } else if (auto v = b.find(f); v && v->raw().is_number()) {
        row.push_back(sig(v->number(), 6));
      } else {
        row.push_back("—");
      }
    }
    if (dlm) {
      const std::optional<Node> d = dlm->find(body);
      const std::optional<double> v = d ? optional_number(*d, "std") : std::nullopt;
      row.push_back(sig_or_dash(v, 6));
    }
    t.rows.push_back(std::move(row));
  }
  return t;
}

std::vector<std::pair<std::string, double>> shares_of(const Node& output) {
  std::vector<std::pair<std::string, double>> s;
  for (const std::string& bore : output.keys()) s.emplace_back(bore, output.at(bore).number());
  std::stable_sort(s.begin(), s.end(), [](const auto& l, const auto& r) { return l.second > r.second; });
  return s;
}

Table contributions_table(const Node& c, const std::string& caption) {
  Table t;
  t.caption = caption;
  t.header = {"output", "1st", "2nd", "3rd", "sum of the three"};
  for (const std::string& output : c.keys()) {
    const auto s = shares_of(c.at(output));
    std::vector<std::string> row{output};
    double sum = 0.0;
    for (size_t i = 0; i < 3; ++i) {
      if (i < s.size()) {
        row.push_back(s[i].first + " " + percent(s[i].second, 1));
        sum += s[i].second;
      } else {
        row.push_back("—");
      }
    }
    row.push_back(percent(sum, 1));
    t.rows.push_back(std::move(row));
  }
  return t;
}
}  // namespace zbar::reports::study
