#include "zbar/reports/study_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <functional>
#include <map>
#include <numbers>
#include <optional>
#include <set>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Core>
#include <Eigen/LU>

#include "zbar/kinematics/pose.hpp"
#include "zbar/kinematics/topology.hpp"
#include "zbar/reports/envelope.hpp"
#include "study_document.hpp"
#include "zbar/tolerance/study_json.hpp"
#include "study_panels.hpp"
#include "study_tables.hpp"

namespace zbar::reports {

using json = nlohmann::ordered_json;

bool StudyReportOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (!figures.IsValid(error)) return false;
  if (max_scatter_points < 10 || max_scatter_points > 1000000)
    return fail("study report options: max_scatter_points " + std::to_string(max_scatter_points) +
                " is outside 10..1000000");
  if (!(linkage_magnification >= 0.0) || !std::isfinite(linkage_magnification))
    return fail("study report options: linkage_magnification " + std::to_string(linkage_magnification) +
                " must be zero (automatic) or positive");
  if (!(machine_match_tolerance_mm > 0.0) || !std::isfinite(machine_match_tolerance_mm))
    return fail("study report options: machine_match_tolerance_mm " + std::to_string(machine_match_tolerance_mm) +
                " must be positive");
  return true;
}

void StudyReportOptions::validate() const {
  if (std::string why; !IsValid(&why)) throw std::invalid_argument(why);
}

namespace {

using namespace study;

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

namespace {

// The page of a study document whose poses k for which summarised(k) is true are null: those
// come from make_summary(k) (the result itself), the others are read from the document.
Page study_page(const json& study_json, const std::function<bool(size_t)>& summarised, const std::function<PoseStats(size_t)>& make_summary,
                const Model& model, const StudyReportOptions& options) {
  options.validate();
  const Node study(study_json, "", options.source_name);
  if (!study_json.is_object()) study.fail("expected a JSON object (a zbar study)");
  const std::string machine = study.at("machine").text();
  const std::string method = study.at("method").text();
  const bool sampled = is_sampled(method);
  const Node poses_node = study.at("poses");
  if (poses_node.size() == 0) poses_node.fail("holds no pose");
  // The poses are read on TBB's threads (a 100x100 grid has 10,000); a bad document is
  // refused for its first bad pose, as a loop over them would.
  const size_t pose_count = poses_node.size();
  std::vector<PoseStats> poses(pose_count);
  std::vector<std::exception_ptr> errors(pose_count);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, pose_count, 64), [&](const tbb::blocked_range<size_t>& range) {
    for (size_t i = range.begin(); i != range.end(); ++i) {
      try {
        poses[i] = summarised(i) ? make_summary(i) : read_pose(poses_node.at(i), i, method);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  });
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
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
      return p.lift_std;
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

}  // namespace

Page build_study_page(const json& study, const Model& model, const StudyReportOptions& options) {
  return study_page(study, [](size_t) { return false; }, {}, model, options);
}

Page build_study_page(const tolerance::StudyResult& result, const Model& model, const StudyReportOptions& options) {
  // The poses the page details whole (the first that assembles, or all), as a document; the
  // others' summaries straight from the result.
  std::vector<bool> detailed(result.poses.size(), false);
  for (size_t k = 0; k < result.poses.size(); ++k) {
    if (result.poses[k].nominal_status != PoseStatus::Ok) continue;
    detailed[k] = true;
    if (options.detailed_poses == DetailedPoses::First) break;
  }
  const json study = tolerance::to_json_detailed_only(result, [&](size_t k) { return detailed[k]; });
  return study_page(study, [&](size_t k) { return !detailed[k]; },
                    [&](size_t k) { return summary_pose(result, k, options.source_name); }, model, options);
}

void write_study_report(const tolerance::StudyResult& result, const Model& model, const std::filesystem::path& dir,
                        const StudyReportOptions& options) {
  const Page page = build_study_page(result, model, options);
  write_page(page, dir, options.figures);
}

void write_study_report(const json& study, const Model& model, const std::filesystem::path& dir, const StudyReportOptions& options) {
  const Page page = build_study_page(study, model, options);
  write_page(page, dir, options.figures);
}

}  // namespace zbar::reports
