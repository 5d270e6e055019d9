#pragma once
// The study report's figures, one function per panel or plot, from the structures of
// study_document.hpp.

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "study_document.hpp"
#include "zbar/kinematics/model.hpp"
#include "zbar/reports/figures.hpp"

namespace zbar::reports::study {

struct LinkageFigure {
  Plot plot;
  double magnification = 0.0;
};

// The poses that lie on a grid of boom x bucket lengths: those whose boom length and
// bucket length each recur in another pose (a lone reference pose is left out).
struct GridCells {
  std::vector<double> boom, bucket;
  std::vector<std::vector<const PoseStats*>> cell;  // [bucket row][boom column]
};

inline constexpr size_t kMaxAnnotatedGridSide = 12;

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
  // A value in every cell while the cells are wide enough to read one (a 100x100 grid's would
  // be 8 px wide, and 10,000 labels cost more to draw than the rest of the page).
  m.annotate = g.boom.size() <= kMaxAnnotatedGridSide && g.bucket.size() <= kMaxAnnotatedGridSide;
  m.x = g.boom;
  m.y = g.bucket;
  m.z.assign(g.bucket.size(), std::vector<double>(g.boom.size(), std::numeric_limits<double>::quiet_NaN()));
  for (size_t r = 0; r < g.bucket.size(); ++r)
    for (size_t c = 0; c < g.boom.size(); ++c)
      if (g.cell[r][c])
        if (const std::optional<double> v = value(*g.cell[r][c])) m.z[r][c] = *v;
  return m;
}

Curve outline_curve(const Eigen::Vector2d& centre, const Ellipse& e, std::string label, Color color, bool dashed, double scale = 1.0);

std::vector<size_t> subsample(size_t n, size_t at_most);

XYPlot joint_panel(const JointStats& j, size_t max_points);

Histogram marginal_panel(const JointStats& j, int axis);

Histogram radial_panel(const JointStats& j);

Histogram scalar_histogram(const std::string& title, const std::string& x_label, const std::string& unit, const std::vector<double>& samples,
                           const std::optional<double>& mean, const std::optional<double>& std,
                           const std::optional<double>& nominal);

// A round 1-2-5 factor at most `x`.
double round_down_125(double x);

LinkageFigure linkage_figure(const Model& model, const PoseStats& pose, const StudyReportOptions& o);

std::optional<GridCells> stroke_grid(const std::vector<PoseStats>& poses);

}  // namespace zbar::reports::study
