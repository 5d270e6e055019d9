#include "zbar/reports/study_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <optional>
#include <set>

#include <Eigen/Core>
#include <Eigen/LU>

#include "zbar/kinematics/pose.hpp"
#include "zbar/kinematics/topology.hpp"
#include "zbar/reports/envelope.hpp"
#include "json_node.hpp"

namespace zbar::reports {

using json = nlohmann::ordered_json;

void StudyReportOptions::validate() const {
  figures.validate();
  if (max_scatter_points < 10 || max_scatter_points > 1000000)
    throw std::invalid_argument("study report options: max_scatter_points " + std::to_string(max_scatter_points) +
                                " is outside 10..1000000");
  if (!(linkage_magnification >= 0.0) || !std::isfinite(linkage_magnification))
    throw std::invalid_argument("study report options: linkage_magnification " + std::to_string(linkage_magnification) +
                                " must be zero (automatic) or positive");
  if (!(machine_match_tolerance_mm > 0.0) || !std::isfinite(machine_match_tolerance_mm))
    throw std::invalid_argument("study report options: machine_match_tolerance_mm " +
                                std::to_string(machine_match_tolerance_mm) + " must be positive");
}

namespace {

constexpr double kP95 = 0.95;
constexpr double kP9973 = 0.9973;

// The study reader: the shared one plus the study's ellipse blocks.
class Node : public detail::JsonNode<StudyFormatError> {
 public:
  using detail::JsonNode<StudyFormatError>::JsonNode;
  Node(const detail::JsonNode<StudyFormatError>& n) : detail::JsonNode<StudyFormatError>(n) {}  // NOLINT: implicit on purpose
  Node at(std::string_view key) const { return Node(JsonNode::at(key)); }
  Node at(size_t i) const { return Node(JsonNode::at(i)); }
  std::optional<Node> find(std::string_view key) const {
    if (auto n = JsonNode::find(key)) return Node(*n);
    return std::nullopt;
  }
  Ellipse ellipse() const { return {at("a").number(), at("b").number(), at("angle_deg").number()}; }
};

std::optional<double> optional_number(const Node& n, std::string_view key) {
  if (auto c = n.find(key)) return c->number();
  return std::nullopt;
}

// ---- number formatting: fixed so that re-plotting reproduces the tables byte for byte ----

using detail::fixed;
using detail::sig;
std::string fixed_or_dash(const std::optional<double>& v, int decimals) { return v ? fixed(*v, decimals) : "—"; }
std::string sig_or_dash(const std::optional<double>& v, int digits) { return v ? sig(*v, digits) : "—"; }
std::string ratio_text(const std::optional<double>& num, const std::optional<double>& den) {
  if (!num || !den || !(*den > 0.0)) return "—";
  return fixed(*num / *den, 3);
}
std::string percent(double fraction, int decimals) { return fixed(100.0 * fraction, decimals) + " %"; }

// ---- the study, read once into plain structures ----

struct JointSamples {
  std::vector<double> dx, dy;
};

struct JointStats {
  std::string name;
  Eigen::Vector2d nominal = Eigen::Vector2d::Zero();
  Eigen::Vector2d mean_offset = Eigen::Vector2d::Zero();  // mean - nominal
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  Ellipse e95, e9973;
  std::optional<Eigen::Vector2d> max_dev;
  std::optional<Eigen::Matrix2d> dlm_cov;
  std::optional<JointSamples> samples;
};

struct ScalarStats {  // a named output with nominal / mean / std and optional extras
  std::string name;
  std::optional<double> nominal, mean, std, min, max, dlm_std;
  std::vector<double> samples;
};

struct PoseStats {
  size_t index = 0;
  double boom_cyl_mm = 0.0, bucket_cyl_mm = 0.0;
  std::optional<double> assembled_fraction;
  // Set when the nominal linkage does not assemble at this pose: the study then holds
  // no statistics for it.
  std::optional<std::string> nominal_status;
  std::vector<JointStats> joints;
  std::optional<Node> lift;  // the lift_capacity_kg block
  std::optional<double> lift_dlm_std;
  std::vector<double> lift_samples;
  std::vector<ScalarStats> forces, links;
  std::optional<Node> rotations, dlm_rotations, contributions, contributions_regression;
  size_t sample_count = 0;
};

bool is_sampled(const std::string& method) { return method != "dlm"; }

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
    js.cov = j.at("cov").mat2();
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
        if (auto d = dj->find(name)) js.dlm_cov = d->at("cov").mat2();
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
  if (auto lift = p.find("lift_capacity_kg"); lift && lift->raw().is_object()) ps.lift = lift;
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

std::string pose_heading(const PoseStats& p) {
  return "Pose " + std::to_string(p.index + 1) + ": boom cylinder " + fixed(p.boom_cyl_mm, 1) + " mm, bucket cylinder " +
         fixed(p.bucket_cyl_mm, 1) + " mm";
}

std::string pose_stem(const PoseStats& p) { return "pose" + std::to_string(p.index + 1); }

double sigma(const Eigen::Matrix2d& cov, int axis) { return std::sqrt(std::max(cov(axis, axis), 0.0)); }

// The largest |sigma_MC / sigma_DLM - 1| over the joints' axes, and where.
struct Agreement {
  double worst = 0.0;
  std::string where;
  bool any = false;
};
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

// ---- tables ----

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
    std::optional<double> nominal, std;
    if (p.lift) {
      nominal = optional_number(*p.lift, "nominal");
      std = optional_number(*p.lift, "std");
    }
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

// rotations_deg: {body: number | {field: number}}; shown as they come.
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

// ---- figures ----

Curve outline_curve(const Eigen::Vector2d& centre, const Ellipse& e, std::string label, Color color, bool dashed, double scale = 1.0) {
  Ellipse s = e;
  s.a *= scale;
  s.b *= scale;
  Curve c;
  for (const Eigen::Vector2d& q : ellipse_outline(centre, s)) {
    c.x.push_back(q.x());
    c.y.push_back(q.y());
  }
  c.label = std::move(label);
  c.color = color;
  c.dashed = dashed;
  c.width = 2.0;
  return c;
}

std::vector<size_t> subsample(size_t n, size_t at_most) {
  std::vector<size_t> idx;
  const size_t stride = std::max<size_t>(1, (n + at_most - 1) / at_most);
  for (size_t i = 0; i < n; i += stride) idx.push_back(i);
  return idx;
}

XYPlot joint_panel(const JointStats& j, size_t max_points) {
  XYPlot p;
  p.title = "Joint " + j.name;
  p.x_label = "Δx from nominal (mm)";
  p.y_label = "Δy from nominal (mm)";
  p.equal_aspect = true;
  if (j.samples && !j.samples->dx.empty()) {
    Points pts;
    for (size_t i : subsample(j.samples->dx.size(), max_points)) {
      pts.x.push_back(j.samples->dx[i]);
      pts.y.push_back(j.samples->dy[i]);
    }
    pts.label = std::to_string(pts.x.size()) + " samples";
    pts.color = Color::Grey;
    pts.size = 0.5;
    p.points.push_back(std::move(pts));
    const std::vector<Eigen::Vector2d> hull = convex_hull(j.samples->dx, j.samples->dy);
    if (hull.size() >= 3) {
      Curve h;
      for (const auto& q : hull) {
        h.x.push_back(q.x());
        h.y.push_back(q.y());
      }
      h.closed = true;
      h.color = Color::Green;
      h.width = 1.5;
      h.label = "hull of all " + std::to_string(j.samples->dx.size());
      p.curves.push_back(std::move(h));
    }
  }
  p.curves.push_back(outline_curve(j.mean_offset, j.e95, "95 % ellipse", Color::Blue, false));
  p.curves.push_back(outline_curve(j.mean_offset, j.e9973, "99.73 % ellipse", Color::Red, false));
  if (j.dlm_cov) p.curves.push_back(outline_curve(Eigen::Vector2d::Zero(), ellipse_from_covariance(*j.dlm_cov, kP9973), "DLM 99.73 %", Color::Black, true));
  return p;
}

Histogram marginal_panel(const JointStats& j, int axis) {
  Histogram h;
  const char* a = axis == 0 ? "x" : "y";
  h.title = "Joint " + j.name + ": Δ" + a;
  h.x_label = std::string("Δ") + a + " from nominal (mm)";
  h.y_label = "density (1/mm)";
  h.values = axis == 0 ? j.samples->dx : j.samples->dy;
  const double s = sigma(j.cov, axis);
  const auto [lo, hi] = std::minmax_element(h.values.begin(), h.values.end());
  if (s > 0.0) {
    const double m = j.mean_offset(axis);
    h.overlays.push_back(normal_density_curve(m, s, std::min(*lo, m - 4 * s), std::max(*hi, m + 4 * s), "fitted normal"));
  }
  return h;
}

Histogram radial_panel(const JointStats& j) {
  Histogram h;
  h.title = "Joint " + j.name + ": radial deviation";
  h.x_label = "|Δ| from nominal (mm)";
  h.y_label = "density (1/mm)";
  for (size_t i = 0; i < j.samples->dx.size(); ++i) h.values.push_back(std::hypot(j.samples->dx[i], j.samples->dy[i]));
  if (j.cov.determinant() > 0.0 && !h.values.empty()) {
    const double hi = *std::max_element(h.values.begin(), h.values.end()) * 1.05;
    Curve c;
    c.label = "fitted normal (radius)";
    c.color = Color::Red;
    c.width = 2.0;
    for (int i = 0; i <= 150; ++i) {
      const double r = hi * i / 150;
      c.x.push_back(r);
      c.y.push_back(radial_density(j.mean_offset, j.cov, r));
    }
    h.overlays.push_back(std::move(c));
  }
  return h;
}

Histogram scalar_histogram(const std::string& title, const std::string& x_label, const std::string& unit, const std::vector<double>& samples,
                           const std::optional<double>& mean, const std::optional<double>& std,
                           const std::optional<double>& nominal) {
  Histogram h;
  h.title = title;
  h.x_label = x_label;
  h.y_label = "density (1/" + unit + ")";
  h.values = samples;
  const auto [lo, hi] = std::minmax_element(samples.begin(), samples.end());
  if (mean && std && *std > 0.0)
    h.overlays.push_back(normal_density_curve(*mean, *std, std::min(*lo, *mean - 4 * *std), std::max(*hi, *mean + 4 * *std), "fitted normal"));
  if (nominal) {
    h.marker = nominal;
    h.marker_label = "nominal";
  }
  return h;
}

// A round 1-2-5 factor at most `x`.
double round_down_125(double x) {
  const double p = std::pow(10.0, std::floor(std::log10(x)));
  for (double m : {5.0, 2.0, 1.0})
    if (m * p <= x) return m * p;
  return p;
}

struct LinkageFigure {
  Plot plot;
  double magnification = 0.0;
};

LinkageFigure linkage_figure(const Model& model, const PoseStats& pose, const StudyReportOptions& o) {
  PoseData<double> d;
  if (solve_pose(model.geometry(), pose.boom_cyl_mm, pose.bucket_cyl_mm, d) != PoseStatus::Ok)
    throw StudyMachineMismatch("pose " + std::to_string(pose.index + 1) + " (boom " + fixed(pose.boom_cyl_mm, 3) + " mm, bucket " +
                               fixed(pose.bucket_cyl_mm, 3) + " mm) does not assemble on machine '" + model.machine().name + "'");
  auto at = [&](Joint j) { return d.joints[index(j)]; };
  XYPlot p;
  p.title = "Linkage at pose " + std::to_string(pose.index + 1);
  p.x_label = "x (mm, front frame)";
  p.y_label = "y (mm)";
  p.equal_aspect = true;
  auto polygon = [&](std::initializer_list<Joint> joints, Color fill, const std::string& label) {
    std::vector<double> x, y;
    for (Joint j : joints) {
      x.push_back(at(j).x());
      y.push_back(at(j).y());
    }
    Curve c;
    if (joints.size() >= 3) {
      for (const auto& q : convex_hull(x, y)) {
        c.x.push_back(q.x());
        c.y.push_back(q.y());
      }
      c.closed = true;
      c.fill = fill;
    } else {
      c.x = x;
      c.y = y;
      c.width = 5.0;
    }
    c.color = joints.size() >= 3 ? Color::Black : fill;
    if (joints.size() >= 3) c.width = 1.0;
    (void)label;  // bodies are named by their pins; the legend keeps to what needs a key
    p.curves.push_back(std::move(c));
  };
  polygon({Joint::A, Joint::B, Joint::C}, Color::LightGrey, "frame");
  polygon({Joint::A, Joint::D, Joint::E, Joint::F}, Color::LightBlue, "boom");
  polygon({Joint::E, Joint::G, Joint::H}, Color::Olive, "bell crank");
  polygon({Joint::G, Joint::I}, Color::Brown, "bucket link");
  polygon({Joint::F, Joint::I}, Color::Purple, "bucket (F-I)");
  auto cylinder = [&](Joint a, Joint b, const std::string& label) {
    Curve c;
    c.x = {at(a).x(), at(b).x()};
    c.y = {at(a).y(), at(b).y()};
    c.color = Color::Orange;
    c.width = 4.0;
    c.label = label;
    p.curves.push_back(std::move(c));
  };
  cylinder(Joint::B, Joint::D, "cylinders");
  cylinder(Joint::C, Joint::H, "");

  double extent = 0.0;
  for (const auto& q : d.joints)
    for (const auto& r : d.joints) extent = std::max(extent, (q - r).norm());
  double a_max = 0.0;
  for (const JointStats& j : pose.joints) a_max = std::max(a_max, j.e9973.a);
  LinkageFigure out;
  out.magnification = o.linkage_magnification > 0.0 ? o.linkage_magnification
                      : a_max > 0.0                  ? std::max(1.0, round_down_125(0.08 * extent / a_max))
                                                     : 1.0;
  const double pin_radius = 0.005 * extent;
  bool first_ellipse = true;
  for (const JointStats& j : pose.joints) {
    const std::optional<Joint> joint = joint_from_name(j.name);
    if (!joint) continue;
    const Vec2 c = at(*joint);
    Curve pin = outline_curve(c, {pin_radius, pin_radius, 0.0}, "", Color::Black, false);
    pin.width = 1.0;
    p.curves.push_back(std::move(pin));
    p.curves.push_back(outline_curve(c + out.magnification * j.mean_offset, j.e9973,
                                     first_ellipse ? "99.73 % × " + sig(out.magnification, 3) : "", Color::Red, false,
                                     out.magnification));
    first_ellipse = false;
    p.labels.push_back({c.x() + 1.6 * pin_radius, c.y() + 1.6 * pin_radius, j.name, Color::Black, 0.0});
  }
  p.title += " (ellipses × " + sig(out.magnification, 3) + ")";
  out.plot.panels.emplace_back(std::move(p));
  return out;
}

// The poses that lie on a grid of boom x bucket lengths: those whose boom length and
// bucket length each recur in another pose (a lone reference pose is left out).
struct GridCells {
  std::vector<double> boom, bucket;
  std::vector<std::vector<const PoseStats*>> cell;  // [bucket row][boom column]
};
std::optional<GridCells> stroke_grid(const std::vector<PoseStats>& poses) {
  auto key = [](double v) { return std::llround(v * 1e6); };
  std::map<long long, int> boom_count, bucket_count;
  for (const PoseStats& p : poses) {
    ++boom_count[key(p.boom_cyl_mm)];
    ++bucket_count[key(p.bucket_cyl_mm)];
  }
  std::map<long long, double> booms, buckets;
  std::vector<const PoseStats*> on_grid;
  for (const PoseStats& p : poses)
    if (boom_count[key(p.boom_cyl_mm)] > 1 && bucket_count[key(p.bucket_cyl_mm)] > 1) {
      on_grid.push_back(&p);
      booms[key(p.boom_cyl_mm)] = p.boom_cyl_mm;
      buckets[key(p.bucket_cyl_mm)] = p.bucket_cyl_mm;
    }
  if (booms.size() < 2 || buckets.size() < 2) return std::nullopt;
  GridCells g;
  for (const auto& [k, v] : booms) g.boom.push_back(v);
  for (const auto& [k, v] : buckets) g.bucket.push_back(v);
  g.cell.assign(g.bucket.size(), std::vector<const PoseStats*>(g.boom.size(), nullptr));
  for (const PoseStats* p : on_grid) {
    const auto c = std::distance(booms.begin(), booms.find(key(p->boom_cyl_mm)));
    const auto r = std::distance(buckets.begin(), buckets.find(key(p->bucket_cyl_mm)));
    if (!g.cell[r][c]) g.cell[r][c] = p;
  }
  return g;
}

template <class Value>
HeatMap grid_map(const Model& model, const GridCells& g, std::string title, std::string z_label, Value&& value) {
  HeatMap m;
  // The cells cover the strokes, not beyond them: the grid's outer poses are the stroke ends.
  const CylinderSpec& boom = model.boom_cylinder();
  const CylinderSpec& bucket = model.bucket_cylinder();
  m.x_bounds = std::array<double, 2>{boom.retracted_mm, boom.retracted_mm + boom.stroke_mm};
  m.y_bounds = std::array<double, 2>{bucket.retracted_mm, bucket.retracted_mm + bucket.stroke_mm};
  m.title = std::move(title);
  m.x_label = "boom cylinder length (mm)";
  m.y_label = "bucket cylinder length (mm)";
  m.z_label = std::move(z_label);
  m.x = g.boom;
  m.y = g.bucket;
  m.z.assign(g.bucket.size(), std::vector<double>(g.boom.size(), std::numeric_limits<double>::quiet_NaN()));
  for (size_t r = 0; r < g.bucket.size(); ++r)
    for (size_t c = 0; c < g.boom.size(); ++c)
      if (g.cell[r][c])
        if (const std::optional<double> v = value(*g.cell[r][c])) m.z[r][c] = *v;
  return m;
}

void check_machine(const Model& model, const PoseStats& p, double tolerance_mm) {
  PoseData<double> d;
  if (solve_pose(model.geometry(), p.boom_cyl_mm, p.bucket_cyl_mm, d) != PoseStatus::Ok)
    throw StudyMachineMismatch("pose " + std::to_string(p.index + 1) + " does not assemble on machine '" + model.machine().name +
                               "': was the study run on another machine?");
  for (const JointStats& j : p.joints) {
    const std::optional<Joint> joint = joint_from_name(j.name);
    if (!joint) continue;
    const Vec2 posed = d.joints[index(*joint)];
    if ((posed - j.nominal).norm() > tolerance_mm)
      throw StudyMachineMismatch("pose " + std::to_string(p.index + 1) + ", joint " + j.name + ": the study has it at (" +
                                 fixed(j.nominal.x(), 3) + ", " + fixed(j.nominal.y(), 3) + ") mm, machine '" + model.machine().name +
                                 "' puts it at (" + fixed(posed.x(), 3) + ", " + fixed(posed.y(), 3) +
                                 ") mm: was the study run on another machine?");
  }
}

Section pose_section(const PoseStats& p, const Model& model, const StudyReportOptions& o, bool sampled) {
  Section s;
  s.heading = pose_heading(p);
  const std::string stem = pose_stem(p);
  std::string intro = "Deviations are in mm from each joint's nominal position at this pose, in the front-frame system (x forward, y up).";
  if (p.assembled_fraction) intro += " Assembled fraction: " + percent(*p.assembled_fraction, 3) + ".";
  if (p.sample_count > 0) intro += " The figures use the " + std::to_string(p.sample_count) + " samples the study stored for plotting.";
  s.blocks.emplace_back(Paragraph{intro});

  // Linkage and joints.
  Section joints;
  joints.heading = "Joints";
  const LinkageFigure lf = linkage_figure(model, p, o);
  joints.blocks.emplace_back(Figure{stem + "-linkage",
                                    "The linkage at this pose to scale, each joint's 99.73 % error ellipse (red) magnified " +
                                        sig(lf.magnification, 3) + " times about its pin; pin circles are markers, not pin diameters; cylinders orange.",
                                    lf.plot});
  joints.blocks.emplace_back(joint_spread_table(p, sampled));
  joints.blocks.emplace_back(ellipse_table(p));
  if (p.rotations && p.rotations->raw().is_object() && p.rotations->size() > 0) joints.blocks.emplace_back(rotations_table(*p.rotations, p.dlm_rotations));
  for (const JointStats& j : p.joints) {
    Plot plot;
    plot.panels.emplace_back(joint_panel(j, static_cast<size_t>(o.max_scatter_points)));
    std::string caption = "Joint " + j.name + ": ";
    caption += j.samples ? "samples, convex hull of every stored sample (CGAL), 95 % and 99.73 % ellipses" : "95 % and 99.73 % ellipses";
    if (j.dlm_cov) caption += ", linearised (DLM) 99.73 % ellipse dashed";
    caption += "; equal axes, mm from nominal.";
    joints.blocks.emplace_back(Figure{stem + "-joint-" + j.name, caption, std::move(plot)});
  }
  s.subsections.push_back(std::move(joints));

  // Probability plots.
  Section prob;
  prob.heading = "Probability plots";
  for (const JointStats& j : p.joints) {
    if (!j.samples || j.samples->dx.size() < 2) continue;
    Plot plot;
    plot.columns = 3;
    plot.relative_width = 1.8;
    plot.relative_height = 0.75;
    plot.panels.emplace_back(radial_panel(j));
    plot.panels.emplace_back(marginal_panel(j, 0));
    plot.panels.emplace_back(marginal_panel(j, 1));
    prob.blocks.emplace_back(Figure{stem + "-probability-" + j.name,
                                    "Joint " + j.name +
                                        ": histograms of the radial deviation and of the x and y marginals, with the normal fitted by the study's "
                                        "mean and covariance in red (for the radius, the distribution of |Δ| it implies).",
                                    std::move(plot)});
  }
  if (prob.blocks.empty()) prob.blocks.emplace_back(Paragraph{"The study holds no samples for plotting at this pose (no plot_samples block)."});
  s.subsections.push_back(std::move(prob));

  // Lift capacity and cylinder forces.
  Section loads;
  loads.heading = "Lift capacity and cylinder forces";
  if (p.lift) {
    loads.blocks.emplace_back(lift_table(p));
    if (p.lift_samples.size() >= 2) {
      Plot plot;
      plot.panels.emplace_back(scalar_histogram("Lift capacity", "lift capacity (kg)", "kg", p.lift_samples, optional_number(*p.lift, "mean"),
                                                optional_number(*p.lift, "std"), optional_number(*p.lift, "nominal")));
      loads.blocks.emplace_back(Figure{stem + "-lift-capacity", "Lift capacity of the stored samples: histogram, fitted normal in red, nominal dashed.", std::move(plot)});
    }
  }
  if (!p.forces.empty()) {
    loads.blocks.emplace_back(scalar_table("Cylinder forces at full-scale payload", p.forces, 1, "N"));
    Plot plot;
    plot.columns = 2;
    plot.relative_width = 1.6;
    plot.relative_height = 0.8;
    for (const ScalarStats& f : p.forces)
      if (f.samples.size() >= 2)
        plot.panels.emplace_back(scalar_histogram(f.name + " cylinder force", f.name + " cylinder force (N)", "N", f.samples, f.mean, f.std, f.nominal));
    if (!plot.panels.empty())
      loads.blocks.emplace_back(Figure{stem + "-cylinder-forces", "Cylinder forces of the stored samples at full-scale payload: histogram, fitted normal in red, nominal dashed.", std::move(plot)});
  }
  if (!loads.blocks.empty()) s.subsections.push_back(std::move(loads));

  // Link lengths.
  if (!p.links.empty()) {
    Section links;
    links.heading = "Link lengths";
    links.blocks.emplace_back(scalar_table("Intra-body bore distances", p.links, 3, "mm"));
    Plot plot;
    plot.columns = 4;
    plot.relative_width = 1.8;
    plot.relative_height = 1.8;
    for (const ScalarStats& l : p.links)
      if (l.samples.size() >= 2 && l.nominal) {
        // Deviations, so that the axis reads in tenths of a mm rather than in repeated thousands.
        std::vector<double> dev(l.samples);
        for (double& v : dev) v -= *l.nominal;
        std::optional<double> mean_dev;
        if (l.mean) mean_dev = *l.mean - *l.nominal;
        Histogram h = scalar_histogram(l.name + " (" + fixed(*l.nominal, 1) + " mm)", "Δ length (mm)", "mm", dev, mean_dev, l.std, 0.0);
        plot.panels.emplace_back(std::move(h));
      }
    if (!plot.panels.empty())
      links.blocks.emplace_back(Figure{stem + "-link-lengths", "Every intra-body bore distance of the stored samples, as the deviation from its nominal (in the panel title): histogram, fitted normal in red, nominal dashed.", std::move(plot)});
    s.subsections.push_back(std::move(links));
  }

  // Contributions.
  if (p.contributions && p.contributions->raw().is_object() && p.contributions->size() > 0) {
    Section contrib;
    contrib.heading = "Contributions";
    const Node& c = *p.contributions;
    contrib.blocks.emplace_back(contributions_table(c, "Largest contributions to each output's variance (linearised, share of variance)"));
    if (p.contributions_regression && p.contributions_regression->raw().is_object() && p.contributions_regression->size() > 0)
      contrib.blocks.emplace_back(contributions_table(*p.contributions_regression,
                                                      "Largest contributions to each output's variance (regression on the samples)"));
    std::vector<std::string> charts;
    if (c.has("lift_capacity")) charts.emplace_back("lift_capacity");
    if (const JointStats* big = largest_ellipse_joint(p)) {
      for (const char* axis : {"x", "y"}) {
        const std::string key = "joint:" + big->name + ":" + axis;
        if (c.has(key)) charts.push_back(key);
      }
    }
    for (const std::string& key : charts) {
      Plot plot;
      plot.panels.emplace_back(pareto_chart("Contributions to " + key, shares_of(c.at(key))));
      std::string file_key = key;
      std::replace(file_key.begin(), file_key.end(), ':', '-');
      std::replace(file_key.begin(), file_key.end(), '_', '-');
      contrib.blocks.emplace_back(Figure{stem + "-pareto-" + file_key, "Which bores drive " + key + ": share of its variance, largest first, with the cumulative share.", std::move(plot)});
    }
    s.subsections.push_back(std::move(contrib));
  }
  return s;
}

}  // namespace

Page build_study_page(const json& study_json, const Model& model, const StudyReportOptions& options) {
  options.validate();
  const Node study(study_json, "", options.source_name);
  if (!study_json.is_object()) study.fail("expected a JSON object (a zbar study)");
  const std::string machine = study.at("machine").text();
  const std::string method = study.at("method").text();
  const bool sampled = is_sampled(method);
  const Node poses_node = study.at("poses");
  if (poses_node.size() == 0) poses_node.fail("holds no pose");
  std::vector<PoseStats> poses;
  for (size_t i = 0; i < poses_node.size(); ++i) poses.push_back(read_pose(poses_node.at(i), i, method));
  for (const PoseStats& p : poses)
    if (!p.nominal_status) check_machine(model, p, options.machine_match_tolerance_mm);

  Page page;
  page.title = options.title.empty() ? "Tolerance study: " + machine : options.title;
  page.subtitle = "method " + method;
  if (auto m = study.find("model")) page.subtitle += " · " + m->text() + " model";
  if (auto s = study.find("samples"); s && sampled) page.subtitle += " · " + s->text() + " samples";
  if (auto s = study.find("seed"); s && sampled) page.subtitle += " · seed " + s->text();
  page.subtitle += " · " + std::to_string(poses.size()) + (poses.size() == 1 ? " pose" : " poses");

  Section settings;
  settings.heading = "Settings";
  settings.blocks.emplace_back(settings_table(study, poses.size(), options, method));
  page.sections.push_back(std::move(settings));

  Section summary;
  summary.heading = "All poses: spread over the stroke and MC-vs-DLM agreement";
  summary.blocks.emplace_back(grid_table(poses));
  if (const std::optional<GridCells> g = stroke_grid(poses)) {
    Plot ellipse_map;
    ellipse_map.panels.emplace_back(grid_map(model, *g, "Largest 99.73 % ellipse semi-axis", "semi-axis (mm)", [](const PoseStats& p) -> std::optional<double> {
      const JointStats* j = largest_ellipse_joint(p);
      return j ? std::optional<double>(j->e9973.a) : std::nullopt;
    }));
    summary.blocks.emplace_back(Figure{"grid-largest-ellipse", "Over the stroke grid: the largest 99.73 % ellipse semi-axis of any joint (mm).", std::move(ellipse_map)});
    Plot lift_map;
    lift_map.panels.emplace_back(grid_map(model, *g, "Lift-capacity spread", "σ (kg)", [](const PoseStats& p) -> std::optional<double> {
      return p.lift ? optional_number(*p.lift, "std") : std::nullopt;
    }));
    summary.blocks.emplace_back(Figure{"grid-lift-capacity-std", "Over the stroke grid: the standard deviation of the lift capacity (kg).", std::move(lift_map)});
  } else if (poses.size() > 1) {
    summary.blocks.emplace_back(Paragraph{"The poses do not form a grid over both strokes, so there is no stroke map."});
  }
  page.sections.push_back(std::move(summary));

  // First: the first pose that assembles (the reference pose of a default study).
  for (const PoseStats& p : poses) {
    if (p.nominal_status) continue;
    page.sections.push_back(pose_section(p, model, options, sampled));
    if (options.detailed_poses == DetailedPoses::First) break;
  }
  return page;
}

void write_study_report(const json& study, const Model& model, const std::filesystem::path& dir, const StudyReportOptions& options) {
  const Page page = build_study_page(study, model, options);
  write_page(page, dir, options.figures);
}

}  // namespace zbar::reports
