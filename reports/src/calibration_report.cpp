#include "zbar/reports/calibration_report.hpp"

#include "json_node.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string_view>
#include <vector>

namespace zbar::reports {

using json = nlohmann::ordered_json;

namespace {

using Node = detail::JsonNode<CalibrationFormatError>;

using detail::fixed;
using detail::sig;
std::string yes_no(bool b) { return b ? "yes" : "no"; }

// Decimals of every mm value in the length and offset tables: the fit's std reaches a few µm.
constexpr int kMmDecimals = 4;

struct PoseResiduals {
  std::string id;
  double boom_cyl_mm = 0.0, bucket_cyl_mm = 0.0;
  double whitened_before = 0.0, whitened_after = 0.0;  // RMS in sigmas, from the JSON
  int point_values = 0, angle_values = 0;
  double point_sq_before = 0.0, point_sq_after = 0.0, angle_sq_before = 0.0, angle_sq_after = 0.0;
  double point_rms(bool after) const { return std::sqrt((after ? point_sq_after : point_sq_before) / point_values); }
  double angle_rms(bool after) const { return std::sqrt((after ? angle_sq_after : angle_sq_before) / angle_values); }
};

std::vector<PoseResiduals> read_poses(const Node& root) {
  const Node poses = root.at("poses");
  std::vector<PoseResiduals> out;
  for (size_t p = 0; p < poses.array_size(); ++p) {
    const Node n = poses.at(p);
    PoseResiduals r;
    r.id = n.at("pose").text();
    r.boom_cyl_mm = n.at("boom_cyl_mm").number();
    r.bucket_cyl_mm = n.at("bucket_cyl_mm").number();
    r.whitened_before = n.at("rms_before").number();
    r.whitened_after = n.at("rms_after").number();
    const Node obs = n.at("observations");
    for (size_t i = 0; i < obs.array_size(); ++i) {
      const Node o = obs.at(i);
      const std::string kind = o.at("kind").text();
      if (kind == "point") {
        for (const char* key : {"residual_before", "residual_after"}) {
          const Node v = o.at(key);
          if (v.array_size() != 2) v.fail("expected 2 numbers (x, y in mm)");
          const double sq = v.at(0).number() * v.at(0).number() + v.at(1).number() * v.at(1).number();
          (std::string_view(key) == "residual_before" ? r.point_sq_before : r.point_sq_after) += sq;
        }
        r.point_values += 2;
      } else if (kind == "angle") {
        const double b = o.at("residual_before").number(), a = o.at("residual_after").number();
        r.angle_sq_before += b * b;
        r.angle_sq_after += a * a;
        r.angle_values += 1;
      } else {
        o.at("kind").fail("unknown kind '" + kind + "'; expected point or angle");
      }
    }
    out.push_back(std::move(r));
  }
  return out;
}

Section summary_section(const Node& root) {
  Section s;
  s.heading = "Fit summary";
  Table t;
  t.caption = "Settings and fit";
  t.header = {"quantity", "value"};
  auto row = [&](std::string k, std::string v) { t.rows.push_back({std::move(k), std::move(v)}); };
  row("machine", root.at("machine").text());
  row("measurements", root.at("measurements").text());
  row("status", root.at("status").text());
  row("iterations", root.at("iterations").text());
  row("robust loss", root.at("loss").text());
  const Node ps = root.at("prior_scale");
  row("prior scale (prior σ / tolerance σ)",
      fixed(ps.at("value").number(), 3) + (ps.at("estimated").boolean() ? " (estimated from the data)" : " (given)"));
  row("chi-square", sig(root.at("chi_square").number(), 6));
  row("degrees of freedom", root.at("degrees_of_freedom").text());
  row("chi-square per degree of freedom", fixed(root.at("chi_square_per_dof").number(), 3));
  row("condition number of the whitened Jacobian", sig(root.at("condition_number").number(), 4));
  const Node rms = root.at("residual_rms");
  row("whitened residual RMS before (σ)", sig(rms.at("before").number(), 4));
  row("whitened residual RMS after (σ)", sig(rms.at("after").number(), 4));
  if (auto mm = root.find("residual_rms_mm")) {
    row("point residual RMS before (mm)", sig(mm->at("before").number(), 4));
    row("point residual RMS after (mm)", sig(mm->at("after").number(), 4));
  }
  if (auto deg = root.find("residual_rms_deg")) {
    row("angle residual RMS before (deg)", sig(deg->at("before").number(), 4));
    row("angle residual RMS after (deg)", sig(deg->at("after").number(), 4));
  }
  t.note = "Residual RMS per component (x and y of a point count separately); whitened residuals are divided by "
           "each row's sigma. A chi-square per degree of freedom near 1 means the residuals match the stated sigmas.";
  s.blocks.emplace_back(std::move(t));

  Table o;
  o.caption = "Stroke-sensor offsets (true length = reading + offset)";
  o.header = {"sensor", "estimate (mm)", "std (mm)", "fitted"};
  const Node offsets = root.at("sensor_offsets_mm");
  for (const char* sensor : {"boom", "bucket"}) {
    const Node n = offsets.at(sensor);
    const bool fitted = n.at("fitted").boolean();
    o.rows.push_back({sensor, fixed(n.at("estimate").number(), kMmDecimals), fixed(n.at("std").number(), kMmDecimals),
                      fitted ? "yes" : "no (fixed at zero)"});
  }
  s.blocks.emplace_back(std::move(o));
  return s;
}

Figure bar_figure(std::string stem, std::string caption, std::string title, std::string y_label,
                  const std::vector<std::string>& categories, std::vector<BarSeries> series) {
  BarChart c;
  c.title = std::move(title);
  c.y_label = std::move(y_label);
  c.categories = categories;
  c.series = std::move(series);
  Plot plot;
  plot.panels.emplace_back(std::move(c));
  plot.relative_height = 0.75;
  return Figure{std::move(stem), std::move(caption), std::move(plot)};
}

Section residual_section(const std::vector<PoseResiduals>& poses) {
  Section s;
  s.heading = "Residuals per pose";
  std::vector<std::string> ids;
  bool any_point = false, any_angle = false;
  for (const PoseResiduals& p : poses) {
    ids.push_back(p.id);
    any_point = any_point || p.point_values > 0;
    any_angle = any_angle || p.angle_values > 0;
  }
  if (poses.empty()) {
    s.blocks.emplace_back(Paragraph{"The calibration holds no poses."});
    return s;
  }
  s.blocks.emplace_back(Paragraph{
      "Point residuals (mm) and angle residuals (deg) are shown apart; poses without rows of a kind show no bar in "
      "that kind's figure. The after-calibration residuals get a figure of their own because they are usually far "
      "smaller than those of the nominal machine."});
  auto kind_figures = [&](bool point) {
    const std::string unit = point ? "mm" : "deg";
    const std::string what = point ? "point" : "angle";
    std::vector<double> before, after;
    for (const PoseResiduals& p : poses) {
      const bool has = point ? p.point_values > 0 : p.angle_values > 0;
      before.push_back(has ? (point ? p.point_rms(false) : p.angle_rms(false)) : 0.0);
      after.push_back(has ? (point ? p.point_rms(true) : p.angle_rms(true)) : 0.0);
    }
    s.blocks.emplace_back(bar_figure(
        "residuals_" + unit,
        "RMS of the " + what + " residuals at each pose (" + unit + "), with the prior machine (orange) and the "
            "calibrated one (blue).",
        what + " residual RMS per pose", "RMS (" + unit + ")", ids,
        {BarSeries{"before", before, Color::Orange}, BarSeries{"after", after, Color::Blue}}));
    s.blocks.emplace_back(bar_figure("residuals_" + unit + "_after",
                                     "RMS of the " + what + " residuals at each pose after calibration (" + unit +
                                         "), on its own scale.",
                                     what + " residual RMS per pose after calibration", "RMS (" + unit + ")", ids,
                                     {BarSeries{"after", after, Color::Blue}}));
  };
  if (any_point) kind_figures(true);
  if (any_angle) kind_figures(false);

  Table t;
  t.caption = "Residual RMS per pose";
  t.header = {"pose", "boom cylinder (mm)", "bucket cylinder (mm)", "whitened before (σ)", "whitened after (σ)",
              "point before (mm)", "point after (mm)", "angle before (deg)", "angle after (deg)"};
  for (const PoseResiduals& p : poses) {
    auto opt = [](bool has, double v) { return has ? sig(v, 4) : std::string("—"); };
    t.rows.push_back({p.id, fixed(p.boom_cyl_mm, 3), fixed(p.bucket_cyl_mm, 3), sig(p.whitened_before, 4),
                      sig(p.whitened_after, 4), opt(p.point_values > 0, p.point_values ? p.point_rms(false) : 0.0),
                      opt(p.point_values > 0, p.point_values ? p.point_rms(true) : 0.0),
                      opt(p.angle_values > 0, p.angle_values ? p.angle_rms(false) : 0.0),
                      opt(p.angle_values > 0, p.angle_values ? p.angle_rms(true) : 0.0)});
  }
  t.note = "Whitened: every residual divided by its row's sigma, so points and angles can be pooled.";
  s.blocks.emplace_back(std::move(t));
  return s;
}

Section length_section(const Node& root) {
  Section s;
  s.heading = "Link lengths";
  const Node lengths = root.at("link_lengths_mm");
  const std::vector<std::string> keys = lengths.keys();
  if (keys.empty()) lengths.fail("holds no link length");
  ErrorBarChart chart;
  chart.title = "link-length shift from nominal";
  chart.y_label = "estimate − nominal (mm)";
  chart.value_label = "estimate ± 1σ";
  chart.reference = 0.0;
  chart.spread_label = "tolerance ± 1σ";
  BarSeries tol{"tolerance σ", {}, Color::LightGrey}, prior{"prior σ", {}, Color::Orange}, post{"calibrated σ", {}, Color::Blue};
  Table t;
  t.caption = "Link lengths (mm)";
  t.header = {"length", "nominal", "prior", "estimate", "estimate − nominal", "std", "prior std", "tolerance std",
              "identified"};
  for (const std::string& k : keys) {
    const Node n = lengths.at(k);
    const double nominal = n.at("nominal").number(), prior_mm = n.at("prior").number(),
                 estimate = n.at("estimate").number(), std_mm = n.at("std").number(),
                 prior_std = n.at("prior_std").number(), tol_std = n.at("tolerance_std").number();
    const bool identified = n.at("identified").boolean();
    chart.categories.push_back(k);
    chart.values.push_back(estimate - nominal);
    chart.half_widths.push_back(std_mm);
    chart.spreads.push_back(tol_std);
    tol.values.push_back(tol_std);
    prior.values.push_back(prior_std);
    post.values.push_back(std_mm);
    t.rows.push_back({k, fixed(nominal, kMmDecimals), fixed(prior_mm, kMmDecimals), fixed(estimate, kMmDecimals),
                      fixed(estimate - nominal, kMmDecimals), fixed(std_mm, kMmDecimals), fixed(prior_std, kMmDecimals),
                      fixed(tol_std, kMmDecimals), yes_no(identified)});
  }
  Plot plot;
  plot.panels.emplace_back(std::move(chart));
  plot.relative_height = 0.8;
  s.blocks.emplace_back(Figure{"length_shifts",
                               "Each link length's calibrated shift from its nominal (mm, blue) with its ±1σ error "
                               "bar, over the tolerance's ±1σ spread (light blue) for scale.",
                               std::move(plot)});
  s.blocks.emplace_back(bar_figure("length_std",
                                   "Standard deviation of each link length (mm): from the tolerance (grey), of the "
                                   "fit's prior (orange) and after calibration (blue).",
                                   "link-length standard deviation", "σ (mm)", keys,
                                   {std::move(tol), std::move(prior), std::move(post)}));
  t.note = "Prior: the machine the fit started from (nominal, or an earlier as-built file). A length is not "
           "identified when the data leave its std close to the prior's.";
  s.blocks.emplace_back(std::move(t));
  return s;
}

Section unseen_section(const Node& root) {
  Section s;
  s.heading = "Unidentifiable directions";
  const Node unseen = root.at("unidentifiable");
  if (unseen.array_size() == 0) {
    s.blocks.emplace_back(Paragraph{"None: the data see every direction of the parameters."});
  } else {
    Table t;
    t.caption = "Directions the data cannot see";
    t.header = {"#", "std / prior std", "direction"};
    for (size_t i = 0; i < unseen.array_size(); ++i) {
      const Node u = unseen.at(i);
      t.rows.push_back({std::to_string(i + 1), fixed(u.at("std_ratio").number(), 3), u.at("description").text()});
    }
    s.blocks.emplace_back(std::move(t));
  }
  if (auto names = root.find("unidentifiable_lengths")) {
    std::string list;
    for (size_t i = 0; i < names->array_size(); ++i) list += (i ? ", " : "") + names->at(i).text();
    s.blocks.emplace_back(Paragraph{"Lengths not identified: " + (list.empty() ? std::string("none") : list) + "."});
  }
  return s;
}

Section outlier_section(const Node& root) {
  Section s;
  s.heading = "Suspected outliers";
  const Node out = root.at("suspected_outliers");
  if (out.array_size() == 0) {
    s.blocks.emplace_back(Paragraph{"None: the robust loss down-weighted no row (or no robust loss was used)."});
    return s;
  }
  Table t;
  t.caption = "Rows the robust loss down-weighted";
  t.header = {"line", "pose", "kind", "target", "whitened residual after (σ)", "weight"};
  for (size_t i = 0; i < out.array_size(); ++i) {
    const Node o = out.at(i);
    t.rows.push_back({o.at("line").text(), o.at("pose").text(), o.at("kind").text(), o.at("target").text(),
                      sig(o.at("whitened_after").number(), 4), sig(o.at("weight").number(), 3)});
  }
  s.blocks.emplace_back(std::move(t));
  return s;
}

}  // namespace

Page build_calibration_page(const json& calibration, const CalibrationReportOptions& options) {
  options.validate();
  const Node root(calibration, "", options.source_name);
  if (!calibration.is_object()) root.fail("expected an object");
  Page page;
  const std::string machine = root.at("machine").text();
  page.title = options.title.empty() ? "Calibration: " + machine : options.title;
  page.subtitle = "Measurements: " + root.at("measurements").text() + "; status " + root.at("status").text();
  page.sections.push_back(summary_section(root));
  page.sections.push_back(residual_section(read_poses(root)));
  page.sections.push_back(length_section(root));
  page.sections.push_back(unseen_section(root));
  page.sections.push_back(outlier_section(root));
  return page;
}

void write_calibration_report(const json& calibration, const std::filesystem::path& dir,
                              const CalibrationReportOptions& options) {
  write_page(build_calibration_page(calibration, options), dir, options.figures);
}

}  // namespace zbar::reports
