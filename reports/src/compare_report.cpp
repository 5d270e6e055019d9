#include "zbar/reports/compare_report.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "json_node.hpp"
#include "zbar/reports/envelope.hpp"

namespace zbar::reports {

namespace {

using detail::fixed;
using detail::json;
using Node = detail::JsonNode<CompareFormatError>;
constexpr double kP9973 = 0.9973;

std::optional<double> ratio(double b, double a) {
  if (a > 0.0) return b / a;
  if (b == 0.0) return 1.0;
  return std::nullopt;
}

std::string ratio_text(const std::optional<double>& r) { return r ? fixed(*r, 3) : std::string("-"); }

struct PoseView {
  int number = 0;
  double boom = 0, bucket = 0;
  std::optional<Node> joints;
  std::optional<double> lift_std;
};

std::vector<PoseView> poses_of(const Node& root) {
  std::vector<PoseView> out;
  const Node poses = root.at("poses");
  for (size_t i = 0; i < poses.array_size(); ++i) {
    const Node p = poses.at(i);
    PoseView v;
    v.number = static_cast<int>(i) + 1;
    v.boom = p.at("boom_cyl_mm").number();
    v.bucket = p.at("bucket_cyl_mm").number();
    if (p.has("joints")) v.joints = p.at("joints");  // absent: the pose did not assemble
    if (const auto l = p.find("lift_capacity_kg")) v.lift_std = l->at("std").number();
    out.push_back(v);
  }
  return out;
}

std::string setting(const Node& root, const char* key) {
  const auto n = root.find(key);
  return n ? n->text() : std::string("-");
}

}  // namespace

void CompareOptions::validate() const {
  if (!(pose_match_mm > 0.0) || !std::isfinite(pose_match_mm))
    throw std::invalid_argument("pose_match_mm: value " + detail::sig(pose_match_mm, 6) + " must be positive");
}

StudyComparison compare_studies(const json& ja, const std::string& source_a, const json& jb,
                                const std::string& source_b, const CompareOptions& options) {
  options.validate();
  const Node a(ja, "", source_a), b(jb, "", source_b);
  StudyComparison c;
  c.source_a = source_a;
  c.source_b = source_b;
  c.machine_a = a.at("machine").text();
  c.machine_b = b.at("machine").text();
  if (c.machine_a != c.machine_b) c.differences.push_back("machine: " + c.machine_a + " -> " + c.machine_b);
  for (const char* key : {"method", "model", "samples", "seed"})
    if (setting(a, key) != setting(b, key)) c.differences.push_back(std::string(key) + ": " + setting(a, key) + " -> " + setting(b, key));
  const Node ta = a.at("tolerance"), tb = b.at("tolerance");
  for (const char* key : {"distribution", "radius_mm", "containment", "truncated"})
    if (setting(ta, key) != setting(tb, key))
      c.differences.push_back(std::string("tolerance ") + key + ": " + setting(ta, key) + " -> " + setting(tb, key));
  if (ta.has("overrides") && tb.has("overrides") && ta.at("overrides").raw() != tb.at("overrides").raw())
    c.differences.push_back("tolerance overrides: " + ta.at("overrides").raw().dump() + " -> " + tb.at("overrides").raw().dump());

  const std::vector<PoseView> pa = poses_of(a), pb = poses_of(b);
  std::vector<bool> used(pb.size(), false);
  for (const PoseView& x : pa) {
    std::optional<size_t> match;
    for (size_t k = 0; k < pb.size() && !match; ++k)
      if (!used[k] && std::abs(pb[k].boom - x.boom) <= options.pose_match_mm &&
          std::abs(pb[k].bucket - x.bucket) <= options.pose_match_mm)
        match = k;
    char where[128];
    std::snprintf(where, sizeof where, "boom %.3f mm, bucket %.3f mm", x.boom, x.bucket);
    if (!match) {
      c.unmatched.push_back("pose " + std::to_string(x.number) + " of A (" + where + ") is not in B");
      continue;
    }
    used[*match] = true;
    const PoseView& y = pb[*match];
    if (!x.joints || !y.joints) {
      c.unmatched.push_back("pose " + std::to_string(x.number) + " of A (" + where + ") does not assemble in " +
                            (!x.joints ? "A" : "B"));
      continue;
    }
    PoseComparison pc;
    pc.pose_a = x.number;
    pc.pose_b = y.number;
    pc.boom_cyl_mm = x.boom;
    pc.bucket_cyl_mm = x.bucket;
    for (const std::string& name : x.joints->keys()) {
      JointComparison jc;
      jc.joint = name;
      jc.cov_a = x.joints->at(name).at("cov").mat2();
      jc.cov_b = y.joints->at(name).at("cov").mat2();
      jc.sigma_a = x.joints->at(name).at("std").vec2();
      jc.sigma_b = y.joints->at(name).at("std").vec2();
      const Ellipse ea = ellipse_from_covariance(jc.cov_a, kP9973), eb = ellipse_from_covariance(jc.cov_b, kP9973);
      jc.a9973_a = ea.a;
      jc.b9973_a = ea.b;
      jc.a9973_b = eb.a;
      jc.b9973_b = eb.b;
      jc.sigma_x_ratio = ratio(jc.sigma_b.x(), jc.sigma_a.x());
      jc.sigma_y_ratio = ratio(jc.sigma_b.y(), jc.sigma_a.y());
      jc.a9973_ratio = ratio(eb.a, ea.a);
      jc.b9973_ratio = ratio(eb.b, ea.b);
      pc.joints.push_back(jc);
    }
    pc.lift_std_a_kg = x.lift_std;
    pc.lift_std_b_kg = y.lift_std;
    if (x.lift_std && y.lift_std) pc.lift_std_ratio = ratio(*y.lift_std, *x.lift_std);
    c.poses.push_back(std::move(pc));
  }
  for (size_t k = 0; k < pb.size(); ++k)
    if (!used[k]) {
      char where[128];
      std::snprintf(where, sizeof where, "boom %.3f mm, bucket %.3f mm", pb[k].boom, pb[k].bucket);
      c.unmatched.push_back("pose " + std::to_string(pb[k].number) + " of B (" + where + ") is not in A");
    }
  if (c.poses.empty())
    throw std::invalid_argument(source_a + " and " + source_b +
                                " share no pose that assembles in both (poses are matched by their cylinder lengths)");
  return c;
}

json to_json(const StudyComparison& c) {
  auto opt = [](const std::optional<double>& v) { return v ? json(*v) : json(nullptr); };
  json j;
  j["a"] = {{"source", c.source_a}, {"machine", c.machine_a}};
  j["b"] = {{"source", c.source_b}, {"machine", c.machine_b}};
  j["differences"] = c.differences;
  j["ratios"] = "B / A";
  json poses = json::array();
  for (const PoseComparison& p : c.poses) {
    json joints = json::object();
    for (const JointComparison& jc : p.joints)
      joints[jc.joint] = {{"sigma_a", {jc.sigma_a.x(), jc.sigma_a.y()}},
                          {"sigma_b", {jc.sigma_b.x(), jc.sigma_b.y()}},
                          {"sigma_ratio", {opt(jc.sigma_x_ratio), opt(jc.sigma_y_ratio)}},
                          {"ellipse9973_a", {{"a", jc.a9973_a}, {"b", jc.b9973_a}}},
                          {"ellipse9973_b", {{"a", jc.a9973_b}, {"b", jc.b9973_b}}},
                          {"ellipse9973_ratio", {{"a", opt(jc.a9973_ratio)}, {"b", opt(jc.b9973_ratio)}}}};
    poses.push_back({{"pose_a", p.pose_a},
                     {"pose_b", p.pose_b},
                     {"boom_cyl_mm", p.boom_cyl_mm},
                     {"bucket_cyl_mm", p.bucket_cyl_mm},
                     {"lift_capacity_std_kg", {{"a", opt(p.lift_std_a_kg)}, {"b", opt(p.lift_std_b_kg)}}},
                     {"lift_capacity_std_ratio", opt(p.lift_std_ratio)},
                     {"joints", joints}});
  }
  j["poses"] = poses;
  j["unmatched"] = c.unmatched;
  return j;
}

std::string to_text(const StudyComparison& c) {
  std::ostringstream os;
  os << "A: " << c.source_a << " (" << c.machine_a << ")\nB: " << c.source_b << " (" << c.machine_b << ")\n";
  os << (c.differences.empty() ? std::string("settings: the same") : "differences:");
  for (const std::string& d : c.differences) os << "\n  " << d;
  os << "\nratios are B / A\n";
  char line[256];
  for (const PoseComparison& p : c.poses) {
    std::snprintf(line, sizeof line, "\npose %d (B: %d), boom %.3f mm, bucket %.3f mm; lift-capacity std %s -> %s kg, ratio %s\n",
                  p.pose_a, p.pose_b, p.boom_cyl_mm, p.bucket_cyl_mm,
                  p.lift_std_a_kg ? fixed(*p.lift_std_a_kg, 3).c_str() : "-",
                  p.lift_std_b_kg ? fixed(*p.lift_std_b_kg, 3).c_str() : "-", ratio_text(p.lift_std_ratio).c_str());
    os << line;
    os << "joint  sigma_x A mm  sigma_x B mm  ratio  sigma_y A mm  sigma_y B mm  ratio  a9973 A mm  a9973 B mm  ratio  "
          "b9973 ratio\n";
    for (const JointComparison& j : p.joints) {
      std::snprintf(line, sizeof line, "  %-3s  %12.4f  %12.4f  %5s  %12.4f  %12.4f  %5s  %10.4f  %10.4f  %5s  %11s\n",
                    j.joint.c_str(), j.sigma_a.x(), j.sigma_b.x(), ratio_text(j.sigma_x_ratio).c_str(), j.sigma_a.y(),
                    j.sigma_b.y(), ratio_text(j.sigma_y_ratio).c_str(), j.a9973_a, j.a9973_b,
                    ratio_text(j.a9973_ratio).c_str(), ratio_text(j.b9973_ratio).c_str());
      os << line;
    }
  }
  for (const std::string& u : c.unmatched) os << "\nnot compared: " << u;
  if (!c.unmatched.empty()) os << "\n";
  return os.str();
}

namespace {

Curve outline(const Ellipse& e, Color color, bool dashed, const std::string& label) {
  Curve c;
  for (const Eigen::Vector2d& q : ellipse_outline(Eigen::Vector2d::Zero(), e)) {
    c.x.push_back(q.x());
    c.y.push_back(q.y());
  }
  c.color = color;
  c.dashed = dashed;
  c.width = 2.0;
  c.label = label;
  return c;
}

}  // namespace

Page build_compare_page(const StudyComparison& c, bool all_poses) {
  Page page;
  page.title = "Comparison of two tolerance studies";
  page.subtitle = "A: " + c.source_a + " (" + c.machine_a + "); B: " + c.source_b + " (" + c.machine_b + ")";
  Section settings;
  settings.heading = "What differs";
  settings.blocks.push_back(Paragraph{c.differences.empty() ? std::string("The settings the studies record are the same.")
                                                            : "Settings that differ, A -> B:"});
  if (!c.differences.empty()) {
    Table t;
    t.caption = "Settings, A -> B";
    t.header = {"setting"};
    for (const std::string& d : c.differences) t.rows.push_back({d});
    settings.blocks.push_back(t);
  }
  for (const std::string& u : c.unmatched) settings.blocks.push_back(Paragraph{"Not compared: " + u + "."});
  page.sections.push_back(settings);

  Section lift;
  lift.heading = "Lift-capacity spread";
  Table lt;
  lt.caption = "Lift-capacity standard deviation per pose (kg); ratio B / A";
  lt.header = {"pose", "boom mm", "bucket mm", "std A kg", "std B kg", "ratio"};
  for (const PoseComparison& p : c.poses)
    lt.rows.push_back({std::to_string(p.pose_a), fixed(p.boom_cyl_mm, 3), fixed(p.bucket_cyl_mm, 3),
                       p.lift_std_a_kg ? fixed(*p.lift_std_a_kg, 3) : "-", p.lift_std_b_kg ? fixed(*p.lift_std_b_kg, 3) : "-",
                       ratio_text(p.lift_std_ratio)});
  lift.blocks.push_back(lt);
  page.sections.push_back(lift);

  for (size_t k = 0; k < c.poses.size(); ++k) {
    const PoseComparison& p = c.poses[k];
    Section s;
    s.heading = "Pose " + std::to_string(p.pose_a) + " (boom " + fixed(p.boom_cyl_mm, 3) + " mm, bucket " +
                fixed(p.bucket_cyl_mm, 3) + " mm)";
    Table t;
    t.caption = "Joint sigmas and 99.73% ellipse semi-axes (mm); ratios B / A";
    t.header = {"joint", "σx A", "σx B", "ratio", "σy A", "σy B", "ratio", "a A", "a B", "ratio", "b A", "b B", "ratio"};
    for (const JointComparison& j : p.joints)
      t.rows.push_back({j.joint, fixed(j.sigma_a.x(), 4), fixed(j.sigma_b.x(), 4), ratio_text(j.sigma_x_ratio),
                        fixed(j.sigma_a.y(), 4), fixed(j.sigma_b.y(), 4), ratio_text(j.sigma_y_ratio), fixed(j.a9973_a, 4),
                        fixed(j.a9973_b, 4), ratio_text(j.a9973_ratio), fixed(j.b9973_a, 4), fixed(j.b9973_b, 4),
                        ratio_text(j.b9973_ratio)});
    s.blocks.push_back(t);
    if (k == 0 || all_poses) {
      Figure f;
      f.stem = "pose" + std::to_string(p.pose_a) + "-ellipses";
      f.caption = "Pose " + std::to_string(p.pose_a) +
                  ": the 99.73% ellipse of every joint's deviation from its nominal (mm, equal axes), A blue, B orange "
                  "dashed";
      f.plot.columns = 3;
      for (const JointComparison& j : p.joints) {
        XYPlot xy;
        xy.title = "joint " + j.joint;
        xy.x_label = "dx (mm)";
        xy.y_label = "dy (mm)";
        xy.equal_aspect = true;
        xy.curves.push_back(outline(ellipse_from_covariance(j.cov_a, kP9973), Color::Blue, false, "A"));
        xy.curves.push_back(outline(ellipse_from_covariance(j.cov_b, kP9973), Color::Orange, true, "B"));
        f.plot.panels.push_back(xy);
      }
      s.blocks.push_back(f);
    }
    page.sections.push_back(s);
  }
  return page;
}

void write_compare_report(const StudyComparison& c, const std::filesystem::path& dir, const FigureOptions& figures,
                          bool all_poses) {
  figures.validate();
  write_page(build_compare_page(c, all_poses), dir, figures);
}

}  // namespace zbar::reports
