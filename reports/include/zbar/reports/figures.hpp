#pragma once
// Figures as data: what to draw (points, curves, histograms, bars, error bars, heat maps),
// rendered with PLplot's cairo drivers to PNG, SVG and PDF from one description, so the
// formats never disagree. Units are the caller's; every axis label should carry them.
//
// Text goes through PLplot, whose escape character '#' is doubled by the renderer, so
// labels are plain UTF-8 (σ, ±, ° render as such).

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace zbar::reports {

struct FigureOptions {
  bool png = true;
  bool svg = true;
  bool pdf = true;
  // PNG size in pixels; SVG and PDF get the same size in points.
  int width_px = 900;
  int height_px = 720;
  // zlib level of the PNG files, 0..9, with no row filters: drawn plots are mostly flat colour,
  // which deflate packs about as well unfiltered. Level 2 takes half the CPU of cairo's own
  // writer (level 6 and libpng's filter search) for the same pixels and ~12% more bytes
  // (bench_reports, README "Scale in poses"); -1 writes cairo's exact bytes.
  int png_compression = 2;

  // Throws std::invalid_argument naming the field and its value (no format, size out of 200..6000).
  // Ceres-style: true, or false with the reason (naming the field and its value) in *error.
  bool IsValid(std::string* error) const;
  // Throws std::invalid_argument with IsValid's reason.
  void validate() const;
  // ".png", ".svg", ".pdf" in that order, those enabled.
  std::vector<std::string> extensions() const;
};

// A small qualitative palette (PLplot cmap0 indices 1..).
enum class Color : std::uint8_t { Black = 1, Blue, Orange, Green, Red, Purple, Grey, Brown, Pink, Olive, Cyan, LightGrey, LightBlue };

struct Points {
  std::vector<double> x, y;
  std::string label;  // empty: not in the legend
  Color color = Color::Grey;
  double size = 0.6;  // relative symbol size
};

struct Curve {
  std::vector<double> x, y;
  std::string label;  // empty: not in the legend
  Color color = Color::Black;
  double width = 1.5;  // line width, PLplot units
  bool dashed = false;
  bool closed = false;  // join the last point to the first
  std::optional<Color> fill;  // fill the (closed) outline first
};

struct Label {
  double x = 0.0, y = 0.0;  // data coordinates
  std::string text;
  Color color = Color::Black;
  double justification = 0.0;  // 0 left, 0.5 centre, 1 right of (x, y)
};

// Points and lines on plain axes; equal_aspect makes one unit as long on both axes.
struct XYPlot {
  std::string title, x_label, y_label;
  bool equal_aspect = false;
  std::vector<Points> points;
  std::vector<Curve> curves;  // drawn over the points
  std::vector<Label> labels;
  // [xmin, xmax, ymin, ymax]; absent: everything drawn plus a margin.
  std::optional<std::array<double, 4>> range;
};

// A probability-density histogram of `values`, with overlays in the same density units.
struct Histogram {
  std::string title, x_label, y_label;
  std::vector<double> values;
  int bins = 0;  // 0: Freedman-Diaconis, kept within 8..60
  std::vector<Curve> overlays;
  std::optional<double> marker;  // a vertical dashed line, e.g. the nominal value
  std::string marker_label;
};

struct BarSeries {
  std::string label;
  std::vector<double> values;  // one per category
  Color color = Color::Blue;
};

// Grouped bars over named categories; `cumulative_percent` adds the running sum of the
// first series on a 0-100 % right axis (a Pareto chart when the bars are sorted).
struct BarChart {
  std::string title, y_label;
  std::vector<std::string> categories;
  std::vector<BarSeries> series;
  bool cumulative_percent = false;
};

// One value with a symmetric error bar per category, e.g. a calibrated link-length shift ± 2σ.
struct ErrorBarChart {
  std::string title, y_label;
  std::vector<std::string> categories;
  std::vector<double> values;
  std::vector<double> half_widths;
  std::string value_label;  // legend entry for the points
  std::optional<double> reference;  // a horizontal dashed line (e.g. 0)
  // Optional, one per category (or empty): a light band of +/- spread around `reference`
  // (0 when absent) behind the points, e.g. the tolerance sigma for scale.
  std::vector<double> spreads;
  std::string spread_label;  // legend entry for the bands
};

// Cells over a regular or irregular grid of centres; NaN cells stay blank.
struct HeatMap {
  std::string title, x_label, y_label, z_label;
  std::vector<double> x;  // column centres, increasing
  std::vector<double> y;  // row centres, increasing
  std::vector<std::vector<double>> z;  // z[row][column]
  bool annotate = true;  // print each cell's value
  int annotate_digits = 3;  // significant digits of the annotation
  // Outer edges of the first and last cells, e.g. the ends of a stroke whose ends are the
  // outer centres (used when they enclose the centres); absent: mirrored from the inner edges.
  std::optional<std::array<double, 2>> x_bounds, y_bounds;
};

using Panel = std::variant<XYPlot, Histogram, BarChart, ErrorBarChart, HeatMap>;

// One figure: panels in a grid, row by row.
// Several panels get smaller text and no legends, so captions should name the colours.
struct Plot {
  std::vector<Panel> panels;
  int columns = 1;
  // The page size relative to FigureOptions' (0.25..4), for wide rows of panels.
  double relative_width = 1.0;
  double relative_height = 1.0;

  int width_px(const FigureOptions& o) const;
  int height_px(const FigureOptions& o) const;
};

// Writes stem + each enabled extension; every file goes to a temporary name in the same
// directory and is renamed into place once PLplot has finished it. Returns the files
// written. Throws std::invalid_argument for an empty plot or a panel whose data is not
// finite or mismatched in length, std::runtime_error when a file cannot be written or
// PLplot reports an error. Serialised internally (PLplot keeps global state).
std::vector<std::filesystem::path> render_plot(const Plot& plot, const std::filesystem::path& stem,
                                               const FigureOptions& options);

// render_plot for each (plot, stem) in turn, with each PNG encoded (libpng, on TBB's threads)
// while the next plot is drawn: the same files. The first error is thrown once every started
// encoding has finished.
void render_plots(const std::vector<std::pair<const Plot*, std::filesystem::path>>& plots, const FigureOptions& options);

// A closed-form helper curve: the normal density N(mean, std^2) over [lo, hi].
Curve normal_density_curve(double mean, double std, double lo, double hi, std::string label,
                           Color color = Color::Red);

// A Pareto chart of shares (fractions that sum to at most 1), largest first, at most
// max_bars bars; the rest are summed into one "other" bar.
BarChart pareto_chart(std::string title, std::vector<std::pair<std::string, double>> shares, int max_bars = 12);

}  // namespace zbar::reports
