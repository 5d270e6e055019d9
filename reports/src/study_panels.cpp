#include "study_panels.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>

#include <Eigen/LU>

#include "zbar/kinematics/pose.hpp"
#include "zbar/kinematics/topology.hpp"

namespace zbar::reports::study {


Curve outline_curve(const Eigen::Vector2d& centre, const Ellipse& e, std::string label, Color color, bool dashed, double scale) {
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
  // A spread below the mean's resolution (std 1e-12 of a mean of 1e6) leaves no range to draw over.
  if (mean && std && *std > 0.0 && std::isfinite(*mean - 4 * *std) && std::isfinite(*mean + 4 * *std) &&
      std::max(*hi, *mean + 4 * *std) > std::min(*lo, *mean - 4 * *std))
    h.overlays.push_back(normal_density_curve(*mean, *std, std::min(*lo, *mean - 4 * *std), std::max(*hi, *mean + 4 * *std), "fitted normal"));
  if (nominal) {
    h.marker = nominal;
    h.marker_label = "nominal";
  }
  return h;
}

double round_down_125(double x) {
  const double p = std::pow(10.0, std::floor(std::log10(x)));
  for (double m : {5.0, 2.0, 1.0})
    if (m * p <= x) return m * p;
  return p;
}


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

}  // namespace zbar::reports::study
