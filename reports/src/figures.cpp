#include "zbar/reports/figures.hpp"
#include "zbar/reports/io.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <numbers>
#include <memory>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <system_error>

#include <plplot.h>
#include <png.h>
#include <tbb/task_group.h>

namespace zbar::reports {

bool FigureOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (!png && !svg && !pdf) return fail("figure options: png, svg and pdf are all off; enable at least one");
  if (width_px < 200 || width_px > 6000)
    return fail("figure options: width_px " + std::to_string(width_px) + " is outside 200..6000");
  if (height_px < 200 || height_px > 6000)
    return fail("figure options: height_px " + std::to_string(height_px) + " is outside 200..6000");
  if (png_compression < -1 || png_compression > 9)
    return fail("figure options: png_compression " + std::to_string(png_compression) + " is outside -1..9");
  return true;
}

void FigureOptions::validate() const {
  if (std::string why; !IsValid(&why)) throw std::invalid_argument(why);
}

int Plot::width_px(const FigureOptions& o) const { return static_cast<int>(std::lround(o.width_px * relative_width)); }
int Plot::height_px(const FigureOptions& o) const { return static_cast<int>(std::lround(o.height_px * relative_height)); }

std::vector<std::string> FigureOptions::extensions() const {
  std::vector<std::string> e;
  if (png) e.emplace_back(".png");
  if (svg) e.emplace_back(".svg");
  if (pdf) e.emplace_back(".pdf");
  return e;
}

Curve normal_density_curve(double mean, double std, double lo, double hi, std::string label, Color color) {
  if (!(std > 0.0) || !std::isfinite(std) || !std::isfinite(mean))
    throw std::invalid_argument("normal_density_curve: std " + std::to_string(std) + " must be positive and finite");
  if (!(hi > lo)) throw std::invalid_argument("normal_density_curve: empty range");
  Curve c;
  c.label = std::move(label);
  c.color = color;
  c.width = 2.0;
  const int n = 200;
  for (int i = 0; i <= n; ++i) {
    const double x = lo + (hi - lo) * i / n;
    const double z = (x - mean) / std;
    c.x.push_back(x);
    c.y.push_back(std::exp(-0.5 * z * z) / (std * std::sqrt(2.0 * std::numbers::pi)));
  }
  return c;
}

BarChart pareto_chart(std::string title, std::vector<std::pair<std::string, double>> shares, int max_bars) {
  if (max_bars < 1) throw std::invalid_argument("pareto_chart: max_bars " + std::to_string(max_bars) + " must be positive");
  for (const auto& [name, share] : shares)
    if (!std::isfinite(share) || share < 0.0)
      throw std::invalid_argument("pareto_chart: share of '" + name + "' is " + std::to_string(share));
  std::stable_sort(shares.begin(), shares.end(), [](const auto& l, const auto& r) { return l.second > r.second; });
  BarChart chart;
  chart.title = std::move(title);
  chart.y_label = "share of variance (%)";
  chart.cumulative_percent = true;
  BarSeries s;
  s.label = "share";
  double rest = 0.0;
  for (size_t i = 0; i < shares.size(); ++i) {
    if (static_cast<int>(i) < max_bars) {
      chart.categories.push_back(shares[i].first);
      s.values.push_back(100.0 * shares[i].second);
    } else {
      rest += shares[i].second;
    }
  }
  if (rest > 0.0) {
    chart.categories.emplace_back("other");
    s.values.push_back(100.0 * rest);
  }
  chart.series.push_back(std::move(s));
  return chart;
}

namespace {

std::mutex plplot_mutex;
std::string plplot_abort_message;
// Several panels on one page: smaller text and no legends (the caption explains the colours).
bool compact_panels = false;
double text_scale() { return compact_panels ? 0.75 : 0.85; }

void on_plplot_abort(PLCHAR_VECTOR message) {
  if (plplot_abort_message.empty()) plplot_abort_message = message ? message : "unknown PLplot error";
}

// PLplot treats '#' as its escape character.
std::string pl_text(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    out += c;
    if (c == '#') out += '#';
  }
  return out;
}

int pl_color(Color c) { return static_cast<int>(c); }

void set_palette() {
  // 0 is the background.
  static const PLINT r[] = {255, 0, 31, 255, 44, 214, 148, 127, 140, 227, 188, 23, 200, 174};
  static const PLINT g[] = {255, 0, 119, 127, 160, 39, 103, 127, 86, 119, 189, 190, 200, 199};
  static const PLINT b[] = {255, 0, 180, 14, 44, 40, 189, 127, 75, 194, 34, 207, 200, 232};
  plscmap0(r, g, b, 14);
  // cmap1: a perceptually ordered dark-blue -> green -> yellow ramp (viridis control points).
  static const PLFLT pos[] = {0.0, 0.25, 0.5, 0.75, 1.0};
  static const PLFLT cr[] = {0.267, 0.231, 0.128, 0.369, 0.993};
  static const PLFLT cg[] = {0.005, 0.322, 0.567, 0.789, 0.906};
  static const PLFLT cb[] = {0.329, 0.546, 0.551, 0.383, 0.144};
  plscmap1n(256);
  plscmap1l(1, 5, pos, cr, cg, cb, nullptr);
}

void require_finite(const std::vector<double>& v, const char* what) {
  for (double x : v)
    if (!std::isfinite(x)) throw std::invalid_argument(std::string("plot: ") + what + " holds a non-finite value");
}

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(hi >= lo); }
  // A margin on both sides; a degenerate range gets a width of its own.
  void pad(double fraction) {
    if (empty()) {
      lo = 0.0;
      hi = 1.0;
      return;
    }
    double w = hi - lo;
    if (!(w > 0.0)) w = std::max(std::abs(lo), 1.0) * 0.1;
    lo -= fraction * w;
    hi += fraction * w;
  }
};

// The viewport of the current subpage, leaving room for the labels and, on the right,
// for a legend or colour bar when asked.
void standard_viewport(bool room_on_right) {
  plschr(0.0, text_scale());
  plvpor(compact_panels ? 0.20 : 0.12, room_on_right && !compact_panels ? 0.70 : 0.95, 0.14, compact_panels ? 0.88 : 0.91);
}

// Widens the smaller of the two ranges so that one unit is as long on both axes in the
// current viewport.
void make_equal_aspect(Range& x, Range& y) {
  PLFLT xmin_mm, xmax_mm, ymin_mm, ymax_mm;
  plgspa(&xmin_mm, &xmax_mm, &ymin_mm, &ymax_mm);  // subpage, mm
  PLFLT vx0, vx1, vy0, vy1;
  plgvpd(&vx0, &vx1, &vy0, &vy1);  // viewport in normalised subpage coordinates
  const double w_mm = (xmax_mm - xmin_mm) * (vx1 - vx0);
  const double h_mm = (ymax_mm - ymin_mm) * (vy1 - vy0);
  const double per_mm_x = (x.hi - x.lo) / w_mm;
  const double per_mm_y = (y.hi - y.lo) / h_mm;
  if (per_mm_x > per_mm_y) {
    const double c = 0.5 * (y.lo + y.hi), half = 0.5 * per_mm_x * h_mm;
    y.lo = c - half;
    y.hi = c + half;
  } else {
    const double c = 0.5 * (x.lo + x.hi), half = 0.5 * per_mm_y * w_mm;
    x.lo = c - half;
    x.hi = c + half;
  }
}

void frame_and_labels(const std::string& x_label, const std::string& y_label, const std::string& title) {
  plwidth(0.5);
  pllsty(1);
  plcol0(pl_color(Color::LightGrey));
  plbox("g", 0.0, 0, "g", 0.0, 0);
  plcol0(pl_color(Color::Black));
  plwidth(1.0);
  plbox("bcnst", 0.0, 0, "bcnstv", 0.0, 0);
  pllab(pl_text(x_label).c_str(), "", pl_text(title).c_str());
  // Farther out than pllab puts it, so that five-digit tick labels never run into it.
  plmtex("l", 5.8, 0.5, 0.5, pl_text(y_label).c_str());
}

struct LegendEntry {
  std::string text;
  Color color;
  bool is_symbol;
  bool dashed;
  double width;
};

void draw_legend(const std::vector<LegendEntry>& entries) {
  if (entries.empty() || compact_panels) return;
  const int n = static_cast<int>(entries.size());
  std::vector<PLINT> opt(n), text_colors(n), line_colors(n), line_styles(n), symbol_colors(n), symbol_numbers(n),
      box_colors(n, 0), box_patterns(n, 0);
  std::vector<PLFLT> line_widths(n), symbol_scales(n), box_scales(n, 0.0), box_line_widths(n, 0.0);
  std::vector<std::string> texts(n), symbols(n);
  std::vector<const char*> text_ptrs(n), symbol_ptrs(n);
  for (int i = 0; i < n; ++i) {
    const LegendEntry& e = entries[i];
    opt[i] = e.is_symbol ? PL_LEGEND_SYMBOL : PL_LEGEND_LINE;
    text_colors[i] = pl_color(Color::Black);
    line_colors[i] = symbol_colors[i] = pl_color(e.color);
    line_styles[i] = e.dashed ? 2 : 1;
    line_widths[i] = e.width;
    symbol_scales[i] = 1.0;
    symbol_numbers[i] = 1;
    texts[i] = pl_text(e.text);
    symbols[i] = "•";
    text_ptrs[i] = texts[i].c_str();
    symbol_ptrs[i] = symbols[i].c_str();
  }
  PLFLT w, h;
  plschr(0.0, 0.75 * text_scale());
  pllegend(&w, &h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX, PL_POSITION_OUTSIDE | PL_POSITION_RIGHT, 0.02, 0.0, 0.05, 0, pl_color(Color::Black), 1, 0, 0, n, opt.data(), 0.8, 0.8, 2.0, 0.0, text_colors.data(),
           text_ptrs.data(), box_colors.data(), box_patterns.data(), box_scales.data(), box_line_widths.data(),
           line_colors.data(), line_styles.data(), line_widths.data(), symbol_colors.data(), symbol_scales.data(),
           symbol_numbers.data(), symbol_ptrs.data());
  plschr(0.0, text_scale());
}

void draw_curve(const Curve& c) {
  if (c.x.size() < 2) return;
  std::vector<double> x = c.x, y = c.y;
  if (c.closed) {
    x.push_back(x.front());
    y.push_back(y.front());
  }
  if (c.fill) {
    plcol0(pl_color(*c.fill));
    plfill(static_cast<PLINT>(c.x.size()), c.x.data(), c.y.data());
  }
  plcol0(pl_color(c.color));
  plwidth(c.width);
  pllsty(c.dashed ? 2 : 1);
  plline(static_cast<PLINT>(x.size()), x.data(), y.data());
  pllsty(1);
  plwidth(1.0);
}

void check_curve(const Curve& c) {
  if (c.x.size() != c.y.size()) throw std::invalid_argument("plot: curve '" + c.label + "' has x and y of different lengths");
  require_finite(c.x, "a curve");
  require_finite(c.y, "a curve");
}

void draw(const XYPlot& p) {
  Range x, y;
  for (const Points& s : p.points) {
    if (s.x.size() != s.y.size()) throw std::invalid_argument("plot: points '" + s.label + "' have x and y of different lengths");
    require_finite(s.x, "points");
    require_finite(s.y, "points");
    for (double v : s.x) x.add(v);
    for (double v : s.y) y.add(v);
  }
  for (const Curve& c : p.curves) {
    check_curve(c);
    for (double v : c.x) x.add(v);
    for (double v : c.y) y.add(v);
  }
  for (const Label& l : p.labels) {
    if (!std::isfinite(l.x) || !std::isfinite(l.y)) throw std::invalid_argument("plot: label '" + l.text + "' is not at a finite position");
    x.add(l.x);
    y.add(l.y);
  }
  if (p.range) {
    x.lo = (*p.range)[0];
    x.hi = (*p.range)[1];
    y.lo = (*p.range)[2];
    y.hi = (*p.range)[3];
    if (!(x.hi > x.lo) || !(y.hi > y.lo)) throw std::invalid_argument("plot '" + p.title + "': empty range");
  } else {
    x.pad(0.06);
    y.pad(0.06);
  }
  std::vector<LegendEntry> legend;
  for (const Points& s : p.points)
    if (!s.label.empty()) legend.push_back({s.label, s.color, true, false, 1.0});
  for (const Curve& c : p.curves)
    if (!c.label.empty()) legend.push_back({c.label, c.color, false, c.dashed, c.width});
  pladv(0);
  standard_viewport(!legend.empty());
  if (p.equal_aspect) make_equal_aspect(x, y);
  plwind(x.lo, x.hi, y.lo, y.hi);
  for (const Points& s : p.points) {
    plcol0(pl_color(s.color));
    plssym(0.0, s.size);
    plpoin(static_cast<PLINT>(s.x.size()), s.x.data(), s.y.data(), 17);
  }
  plssym(0.0, 1.0);
  for (const Curve& c : p.curves) draw_curve(c);
  plschr(0.0, 0.8 * text_scale());
  for (const Label& l : p.labels) {
    plcol0(pl_color(l.color));
    plptex(l.x, l.y, 1.0, 0.0, l.justification, pl_text(l.text).c_str());
  }
  plschr(0.0, text_scale());
  frame_and_labels(p.x_label, p.y_label, p.title);
  draw_legend(legend);
}

void draw(const Histogram& h) {
  if (h.values.empty()) throw std::invalid_argument("histogram '" + h.title + "' has no values");
  require_finite(h.values, "a histogram");
  std::vector<double> v = h.values;
  std::sort(v.begin(), v.end());
  const auto n = static_cast<double>(v.size());
  double lo = v.front(), hi = v.back();
  int bins = h.bins;
  if (bins <= 0) {
    const double iqr = v[static_cast<size_t>(0.75 * (n - 1))] - v[static_cast<size_t>(0.25 * (n - 1))];
    const double width = 2.0 * iqr / std::cbrt(n);
    bins = width > 0.0 ? static_cast<int>(std::ceil((hi - lo) / width)) : 1;
    bins = std::clamp(bins, 8, 60);
  }
  if (!(hi > lo)) {
    const double w = std::max(std::abs(lo) * 1e-6, 1e-12);
    lo -= w;
    hi += w;
  }
  const double bw = (hi - lo) / bins;
  std::vector<double> density(bins, 0.0);
  for (double x : v) {
    const int k = std::min(bins - 1, static_cast<int>((x - lo) / bw));
    density[k] += 1.0;
  }
  for (double& d : density) d /= n * bw;
  Range xr, yr;
  xr.add(lo);
  xr.add(hi);
  yr.add(0.0);
  for (double d : density) yr.add(d);
  std::vector<LegendEntry> legend;
  legend.push_back({"samples (" + std::to_string(v.size()) + ")", Color::LightBlue, true, false, 1.0});
  for (const Curve& c : h.overlays) {
    check_curve(c);
    for (double x : c.x) xr.add(x);
    for (double y : c.y) yr.add(y);
    if (!c.label.empty()) legend.push_back({c.label, c.color, false, c.dashed, c.width});
  }
  if (h.marker) {
    if (!std::isfinite(*h.marker)) throw std::invalid_argument("histogram '" + h.title + "': marker is not finite");
    xr.add(*h.marker);
    if (!h.marker_label.empty()) legend.push_back({h.marker_label, Color::Black, false, true, 1.5});
  }
  xr.pad(0.04);
  yr.hi *= 1.08;
  pladv(0);
  standard_viewport(true);
  plwind(xr.lo, xr.hi, 0.0, yr.hi);
  for (int k = 0; k < bins; ++k) {
    const double x0 = lo + k * bw, x1 = x0 + bw;
    const PLFLT bx[] = {x0, x1, x1, x0};
    const PLFLT by[] = {0.0, 0.0, density[k], density[k]};
    plcol0(pl_color(Color::LightBlue));
    plfill(4, bx, by);
    plcol0(pl_color(Color::Blue));
    plwidth(0.5);
    plline(4, bx, by);
  }
  for (const Curve& c : h.overlays) draw_curve(c);
  if (h.marker) {
    const PLFLT mx[] = {*h.marker, *h.marker};
    const PLFLT my[] = {0.0, yr.hi};
    plcol0(pl_color(Color::Black));
    pllsty(2);
    plwidth(1.5);
    plline(2, mx, my);
    pllsty(1);
  }
  frame_and_labels(h.x_label, h.y_label, h.title);
  draw_legend(legend);
}

// Category names under the axis, written vertically so that long bore names fit.
void category_labels(const std::vector<std::string>& categories) {
  plcol0(pl_color(Color::Black));
  plschr(0.0, 0.8 * text_scale());
  const auto n = static_cast<double>(categories.size());
  for (size_t i = 0; i < categories.size(); ++i)
    plmtex("bv", 0.6, (static_cast<double>(i) + 0.5) / n, 1.0, pl_text(categories[i]).c_str());
  plschr(0.0, text_scale());
}

void categorical_viewport(bool room_on_right) {
  plschr(0.0, text_scale());
  plvpor(compact_panels ? 0.20 : 0.12, room_on_right && !compact_panels ? 0.70 : 0.88, 0.26, 0.91);
}

void draw(const BarChart& c) {
  const size_t n = c.categories.size();
  if (n == 0 || c.series.empty()) throw std::invalid_argument("bar chart '" + c.title + "' has no bars");
  Range yr;
  yr.add(0.0);
  for (const BarSeries& s : c.series) {
    if (s.values.size() != n)
      throw std::invalid_argument("bar chart '" + c.title + "': series '" + s.label + "' has " + std::to_string(s.values.size()) +
                                  " values for " + std::to_string(n) + " categories");
    require_finite(s.values, "a bar series");
    for (double v : s.values) yr.add(v);
  }
  const bool all_positive = yr.lo >= 0.0;
  yr.pad(0.05);
  if (all_positive) yr.lo = 0.0;
  std::vector<LegendEntry> legend;
  if (c.series.size() > 1)
    for (const BarSeries& s : c.series) legend.push_back({s.label, s.color, true, false, 1.0});
  pladv(0);
  categorical_viewport(!legend.empty());
  plwind(0.0, static_cast<double>(n), yr.lo, yr.hi);
  const double group = 0.8, bar = group / static_cast<double>(c.series.size());
  for (size_t si = 0; si < c.series.size(); ++si) {
    const BarSeries& s = c.series[si];
    for (size_t i = 0; i < n; ++i) {
      const double x0 = static_cast<double>(i) + 0.1 + bar * static_cast<double>(si), x1 = x0 + bar;
      const PLFLT bx[] = {x0, x1, x1, x0};
      const PLFLT by[] = {0.0, 0.0, s.values[i], s.values[i]};
      plcol0(pl_color(s.color));
      plfill(4, bx, by);
      plcol0(pl_color(Color::Black));
      plwidth(0.5);
      plline(4, bx, by);
    }
  }
  plcol0(pl_color(Color::LightGrey));
  plwidth(0.5);
  plbox("", 0.0, 0, "g", 0.0, 0);
  plcol0(pl_color(Color::Black));
  plwidth(1.0);
  plbox("bc", 0.0, 0, "bnstv", 0.0, 0);
  category_labels(c.categories);
  pllab("", pl_text(c.y_label).c_str(), pl_text(c.title).c_str());
  if (c.cumulative_percent) {
    std::vector<double> cx(n), cy(n);
    double sum = 0.0;
    for (size_t i = 0; i < n; ++i) {
      sum += c.series.front().values[i];
      cx[i] = static_cast<double>(i) + 0.5;
      cy[i] = sum;
    }
    plwind(0.0, static_cast<double>(n), 0.0, 105.0);
    plcol0(pl_color(Color::Red));
    plwidth(2.0);
    plline(static_cast<PLINT>(n), cx.data(), cy.data());
    plssym(0.0, 0.8);
    plpoin(static_cast<PLINT>(n), cx.data(), cy.data(), 17);
    plssym(0.0, 1.0);
    plwidth(1.0);
    plbox("", 0.0, 0, "cmstv", 0.0, 0);
    plmtex("r", 3.5, 0.5, 0.5, "cumulative (%)");
  }
  draw_legend(legend);
}

void draw(const ErrorBarChart& c) {
  const size_t n = c.categories.size();
  if (n == 0) throw std::invalid_argument("error-bar chart '" + c.title + "' has no categories");
  if (c.values.size() != n || c.half_widths.size() != n)
    throw std::invalid_argument("error-bar chart '" + c.title + "': values and half widths must have one entry per category");
  require_finite(c.values, "an error-bar chart");
  require_finite(c.half_widths, "an error-bar chart");
  if (!c.spreads.empty() && c.spreads.size() != n)
    throw std::invalid_argument("error-bar chart '" + c.title + "': spreads must be empty or one per category");
  require_finite(c.spreads, "an error-bar chart");
  const double centre = c.reference.value_or(0.0);
  Range yr;
  for (double s : c.spreads) {
    if (s < 0.0) throw std::invalid_argument("error-bar chart '" + c.title + "': negative spread");
    yr.add(centre - s);
    yr.add(centre + s);
  }
  std::vector<double> x(n), lo(n), hi(n);
  for (size_t i = 0; i < n; ++i) {
    if (c.half_widths[i] < 0.0) throw std::invalid_argument("error-bar chart '" + c.title + "': negative half width");
    x[i] = static_cast<double>(i) + 0.5;
    lo[i] = c.values[i] - c.half_widths[i];
    hi[i] = c.values[i] + c.half_widths[i];
    yr.add(lo[i]);
    yr.add(hi[i]);
  }
  if (c.reference) yr.add(*c.reference);
  yr.pad(0.08);
  std::vector<LegendEntry> legend;
  if (!c.value_label.empty()) legend.push_back({c.value_label, Color::Blue, true, false, 1.0});
  if (!c.spreads.empty() && !c.spread_label.empty()) legend.push_back({c.spread_label, Color::LightBlue, false, false, 6.0});
  pladv(0);
  categorical_viewport(!legend.empty());
  plwind(0.0, static_cast<double>(n), yr.lo, yr.hi);
  for (size_t i = 0; i < c.spreads.size(); ++i) {
    const double x0 = static_cast<double>(i) + 0.2, x1 = static_cast<double>(i) + 0.8;
    const PLFLT bx[] = {x0, x1, x1, x0};
    const PLFLT by[] = {centre - c.spreads[i], centre - c.spreads[i], centre + c.spreads[i], centre + c.spreads[i]};
    plcol0(pl_color(Color::LightBlue));
    plfill(4, bx, by);
  }
  if (c.reference) {
    const PLFLT rx[] = {0.0, static_cast<double>(n)};
    const PLFLT ry[] = {*c.reference, *c.reference};
    plcol0(pl_color(Color::Grey));
    pllsty(2);
    plline(2, rx, ry);
    pllsty(1);
  }
  plcol0(pl_color(Color::Blue));
  plwidth(1.5);
  plerry(static_cast<PLINT>(n), x.data(), lo.data(), hi.data());
  plssym(0.0, 1.0);
  plpoin(static_cast<PLINT>(n), x.data(), c.values.data(), 17);
  plwidth(1.0);
  plcol0(pl_color(Color::LightGrey));
  plwidth(0.5);
  plbox("", 0.0, 0, "g", 0.0, 0);
  plwidth(1.0);
  plcol0(pl_color(Color::Black));
  plbox("bc", 0.0, 0, "bnstv", 0.0, 0);
  category_labels(c.categories);
  pllab("", pl_text(c.y_label).c_str(), pl_text(c.title).c_str());
  draw_legend(legend);
}

// Cell edges halfway between centres, the outer ones mirrored.
std::vector<double> edges_of(const std::vector<double>& centres) {
  const size_t n = centres.size();
  std::vector<double> e(n + 1);
  if (n == 1) {
    const double w = std::max(std::abs(centres[0]) * 0.05, 1.0);
    e[0] = centres[0] - w;
    e[1] = centres[0] + w;
    return e;
  }
  for (size_t i = 1; i < n; ++i) e[i] = 0.5 * (centres[i - 1] + centres[i]);
  e[0] = centres[0] - (e[1] - centres[0]);
  e[n] = centres[n - 1] + (centres[n - 1] - e[n - 1]);
  return e;
}

std::string significant(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

void draw(const HeatMap& m) {
  if (m.x.empty() || m.y.empty()) throw std::invalid_argument("heat map '" + m.title + "' has no cells");
  require_finite(m.x, "heat-map x centres");
  require_finite(m.y, "heat-map y centres");
  for (size_t i = 1; i < m.x.size(); ++i)
    if (!(m.x[i] > m.x[i - 1])) throw std::invalid_argument("heat map '" + m.title + "': x centres must increase");
  for (size_t i = 1; i < m.y.size(); ++i)
    if (!(m.y[i] > m.y[i - 1])) throw std::invalid_argument("heat map '" + m.title + "': y centres must increase");
  if (m.z.size() != m.y.size()) throw std::invalid_argument("heat map '" + m.title + "': z needs one row per y centre");
  Range zr;
  for (const auto& row : m.z) {
    if (row.size() != m.x.size()) throw std::invalid_argument("heat map '" + m.title + "': z needs one column per x centre");
    for (double v : row)
      if (std::isfinite(v)) zr.add(v);
  }
  if (zr.empty()) throw std::invalid_argument("heat map '" + m.title + "' has no finite cell");
  if (!(zr.hi > zr.lo)) {
    const double w = std::max(std::abs(zr.lo) * 1e-3, 1e-12);
    zr.lo -= w;
    zr.hi += w;
  }
  std::vector<double> xe = edges_of(m.x), ye = edges_of(m.y);
  auto bound = [](std::vector<double>& e, const std::vector<double>& centres, const std::optional<std::array<double, 2>>& b) {
    if (b && (*b)[0] <= centres.front() && (*b)[1] >= centres.back() && (*b)[1] > (*b)[0]) {
      e.front() = centres.size() > 1 ? std::max((*b)[0], e.front()) : (*b)[0];
      e.back() = centres.size() > 1 ? std::min((*b)[1], e.back()) : (*b)[1];
    }
  };
  bound(xe, m.x, m.x_bounds);
  bound(ye, m.y, m.y_bounds);
  pladv(0);
  standard_viewport(true);
  plwind(xe.front(), xe.back(), ye.front(), ye.back());
  plschr(0.0, 0.8 * text_scale());
  for (size_t r = 0; r < m.y.size(); ++r) {
    for (size_t c = 0; c < m.x.size(); ++c) {
      const double v = m.z[r][c];
      if (!std::isfinite(v)) continue;
      const double t = (v - zr.lo) / (zr.hi - zr.lo);
      const PLFLT bx[] = {xe[c], xe[c + 1], xe[c + 1], xe[c]};
      const PLFLT by[] = {ye[r], ye[r], ye[r + 1], ye[r + 1]};
      plcol1(t);
      plfill(4, bx, by);
      if (m.annotate) {
        plcol0(t > 0.6 ? pl_color(Color::Black) : 0);  // dark text on light cells, white on dark
        // In the middle of the drawn cell (its centre unless bounds clip it).
        plptex(0.5 * (xe[c] + xe[c + 1]), 0.5 * (ye[r] + ye[r + 1]), 1.0, 0.0, 0.5,
               significant(v, m.annotate_digits).c_str());
      }
    }
  }
  plschr(0.0, text_scale());
  plcol0(pl_color(Color::Black));
  plbox("bcnst", 0.0, 0, "bcnstv", 0.0, 0);
  pllab(pl_text(m.x_label).c_str(), pl_text(m.y_label).c_str(), pl_text(m.title).c_str());
  // Colour bar on the right, as filled steps: PLplot's cairo gradient leaks its cairo pattern.
  PLFLT vx0, vx1, vy0, vy1;
  plgvpd(&vx0, &vx1, &vy0, &vy1);
  plvpor(vx1 + 0.04, vx1 + 0.08, vy0 + 0.1 * (vy1 - vy0), vy1 - 0.1 * (vy1 - vy0));
  plwind(0.0, 1.0, zr.lo, zr.hi);
  const int steps = 64;
  for (int k = 0; k < steps; ++k) {
    const double z0 = zr.lo + (zr.hi - zr.lo) * k / steps, z1 = zr.lo + (zr.hi - zr.lo) * (k + 1) / steps;
    const PLFLT bx[] = {0.0, 1.0, 1.0, 0.0};
    const PLFLT by[] = {z0, z0, z1, z1};
    plcol1((k + 0.5) / steps);
    plfill(4, bx, by);
  }
  plcol0(pl_color(Color::Black));
  plschr(0.0, 0.8 * text_scale());
  plbox("bc", 0.0, 0, "bcmstv", 0.0, 0);
  plmtex("r", 5.0, 0.5, 0.5, pl_text(m.z_label).c_str());
  plschr(0.0, text_scale());
}

void draw_panel(const Panel& p) {
  std::visit([](const auto& panel) { draw(panel); }, p);
}

// A fresh PLplot stream on `device` writing to `file`; ended (and freed) by the destructor.
class Stream {
 public:
  Stream(const char* device, const std::filesystem::path& file, int width_px, int height_px, int columns, int rows) {
    plmkstrm(&id_);
    plsdev(device);
    plsfnam(file.c_str());
    plspage(0.0, 0.0, width_px, height_px, 0, 0);
    init(columns, rows);
  }
  // memcairo: draws into `rgb`, width_px x height_px 8-bit RGB pixels.
  Stream(const char* device, unsigned char* rgb, int width_px, int height_px, int columns, int rows) {
    plmkstrm(&id_);
    plsdev(device);
    plsmem(width_px, height_px, rgb);
    plspage(0.0, 0.0, width_px, height_px, 0, 0);
    init(columns, rows);
  }
  ~Stream() {
    plsstrm(id_);
    plend1();
  }
  Stream(const Stream&) = delete;
  Stream& operator=(const Stream&) = delete;

 private:
  void init(int columns, int rows) {
    set_palette();
    plssub(columns, rows);
    plinit();
    plfontld(1);
    // Plain numbers on the axes up to 7 digits, never "(x10^3)".
    plsxax(7, 0);
    plsyax(7, 0);
  }

  PLINT id_ = 0;
};

}  // namespace

namespace {

// A figure's PNG drawn but not yet encoded: PLplot's memcairo device draws into `rgb` (8-bit RGB,
// rows top to bottom), prefilled with the background as pngcairo paints it, so that encoding,
// which is most of a figure's time and needs no PLplot, can run off the PLplot lock.
struct PngPixels {
  std::filesystem::path target;
  int width = 0, height = 0;
  std::vector<unsigned char> rgb;
};

// The PNG cairo_surface_write_to_png writes for an opaque surface (what pngcairo wrote: RGB,
// 8 bits, a white bKGD chunk); compression -1 keeps its zlib level and filters too (the same bytes).
// Only this function calls setjmp, and none of its locals is changed after it.
bool encode_png_rows(std::FILE* out, const PngPixels& image, png_bytep* rows, int compression, std::string& error) {
  png_structp png = png_create_write_struct(
      PNG_LIBPNG_VER_STRING, &error,
      [](png_structp p, png_const_charp message) {
        *static_cast<std::string*>(png_get_error_ptr(p)) = message ? message : "unknown libpng error";
        png_longjmp(p, 1);
      },
      [](png_structp, png_const_charp) {});
  if (!png) return false;
  png_infop info = png_create_info_struct(png);
  if (!info || setjmp(png_jmpbuf(png)) != 0) {
    png_destroy_write_struct(&png, info ? &info : nullptr);
    return false;
  }
  png_init_io(png, out);
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width), static_cast<png_uint_32>(image.height), 8, PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_color_16 white{};
  white.red = white.green = white.blue = white.gray = 255;
  png_set_bKGD(png, info, &white);
  if (compression >= 0) {
    png_set_compression_level(png, compression);
    png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_NONE);
  }
  png_write_info(png, info);
  png_write_image(png, rows);
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return true;
}

void encode_png(const PngPixels& image, const std::filesystem::path& file, int compression) {
  std::FILE* out = std::fopen(file.c_str(), "wb");
  if (!out) throw std::runtime_error(image.target.string() + ": cannot write " + file.string());
  std::vector<png_bytep> rows(static_cast<size_t>(image.height));
  for (int y = 0; y < image.height; ++y)
    rows[static_cast<size_t>(y)] = const_cast<png_bytep>(image.rgb.data()) + static_cast<size_t>(y) * 3 * static_cast<size_t>(image.width);
  std::string error;
  const bool ok = encode_png_rows(out, image, rows.data(), compression, error);
  const bool closed = std::fclose(out) == 0;
  if (!ok) throw std::runtime_error(image.target.string() + ": libpng: " + (error.empty() ? std::string("out of memory") : error));
  if (!closed) throw std::runtime_error(image.target.string() + ": cannot write " + file.string());
}

void write_png(const PngPixels& image, int compression) {
  write_file_atomically(image.target, [&](const std::filesystem::path& tmp) { encode_png(image, tmp, compression); });
}

// Draws every format of `plot`: the vector ones written at once, the PNG returned as pixels.
std::optional<PngPixels> draw_plot(const Plot& plot, const std::filesystem::path& stem, const FigureOptions& options) {
  namespace fs = std::filesystem;
  options.validate();
  if (plot.panels.empty()) throw std::invalid_argument("plot " + stem.string() + " has no panels");
  if (!(plot.relative_width >= 0.25 && plot.relative_width <= 4.0) || !(plot.relative_height >= 0.25 && plot.relative_height <= 4.0))
    throw std::invalid_argument("plot " + stem.string() + ": relative size " + std::to_string(plot.relative_width) + " x " +
                                std::to_string(plot.relative_height) + " is outside 0.25..4");
  if (plot.columns < 1) throw std::invalid_argument("plot " + stem.string() + ": columns " + std::to_string(plot.columns) + " must be positive");
  const int columns = std::min<int>(plot.columns, static_cast<int>(plot.panels.size()));
  const int rows = (static_cast<int>(plot.panels.size()) + columns - 1) / columns;
  const fs::path dir = stem.has_parent_path() ? stem.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw std::runtime_error(stem.string() + ": directory " + dir.string() + " does not exist");

  static const std::pair<const char*, const char*> devices[] = {{".svg", "svgcairo"}, {".pdf", "pdfcairo"}};
  const int width = plot.width_px(options), height = plot.height_px(options);
  std::optional<PngPixels> png;
  std::lock_guard lock(plplot_mutex);
  compact_panels = plot.panels.size() > 1;
  plsabort(on_plplot_abort);
  for (const std::string& ext : options.extensions()) {
    const fs::path target = fs::path(stem.string() + ext);
    plplot_abort_message.clear();
    if (ext == ".png") {
      png.emplace();
      png->target = target;
      png->width = width;
      png->height = height;
      // White: palette entry 0, the background pngcairo fills each page with.
      png->rgb.assign(static_cast<size_t>(width) * static_cast<size_t>(height) * 3, 255);
      {
        Stream stream("memcairo", png->rgb.data(), width, height, columns, rows);
        for (const Panel& p : plot.panels) draw_panel(p);
      }
      if (!plplot_abort_message.empty()) throw std::runtime_error(target.string() + ": PLplot: " + plplot_abort_message);
      continue;
    }
    const char* device = nullptr;
    for (const auto& [e, d] : devices)
      if (ext == e) device = d;
    write_file_atomically(target, [&](const fs::path& tmp) {
      // PLplot exits the process when it cannot open its file, so make sure it can.
      {
        std::ofstream probe(tmp, std::ios::binary | std::ios::trunc);
        if (!probe) throw std::runtime_error(target.string() + ": cannot create " + tmp.string());
      }
      {
        Stream stream(device, tmp, width, height, columns, rows);
        for (const Panel& p : plot.panels) draw_panel(p);
      }
      if (!plplot_abort_message.empty()) throw std::runtime_error(target.string() + ": PLplot: " + plplot_abort_message);
      if (std::error_code size_ec; fs::file_size(tmp, size_ec) == 0 || size_ec)
        throw std::runtime_error(target.string() + ": PLplot wrote nothing");
    });
  }
  return png;
}

}  // namespace

std::vector<std::filesystem::path> render_plot(const Plot& plot, const std::filesystem::path& stem,
                                               const FigureOptions& options) {
  const std::optional<PngPixels> png = draw_plot(plot, stem, options);
  if (png) write_png(*png, options.png_compression);
  std::vector<std::filesystem::path> written;
  for (const std::string& ext : options.extensions()) written.emplace_back(stem.string() + ext);
  return written;
}

void render_plots(const std::vector<std::pair<const Plot*, std::filesystem::path>>& plots, const FigureOptions& options) {
  // Drawing is serial (PLplot's state is global); each PNG is encoded on TBB's threads while
  // the next figure is drawn. The pixels live in the tasks, so memory is a few figures' worth.
  tbb::task_group encoders;
  try {
    for (const auto& [plot, stem] : plots)
      if (std::optional<PngPixels> png = draw_plot(*plot, stem, options))
        encoders.run([image = std::make_shared<const PngPixels>(std::move(*png)), level = options.png_compression] { write_png(*image, level); });
  } catch (...) {
    try {
      encoders.wait();
    } catch (...) {
    }
    throw;
  }
  encoders.wait();
}

}  // namespace zbar::reports
