#include "zbar/reports/estimate_report.hpp"

#include "json_node.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

namespace zbar::reports {

using json = nlohmann::ordered_json;

namespace {

using Node = detail::JsonNode<EstimateFormatError>;
using detail::fixed;
using detail::sig;

constexpr double kMpaPerKpa = 1e-3;

struct Segment {
  std::string kind;
  std::size_t first_row = 0, last_row = 0;
  double start_s = 0.0, end_s = 0.0;
};

struct Series {
  std::size_t stride = 1;
  std::vector<std::size_t> row;
  std::vector<double> time_s;
  std::vector<std::optional<double>> payload_kg;
  std::vector<double> true_kg;  // empty without truth
  std::vector<double> boom_pos_pct, boom_head_kPa;
};

// A count or row index: a whole number in [lo, 2^53] (any size_t the writer can have written
// and exactly representable; larger values would overflow the conversion).
std::size_t whole(const Node& n, double lo, const char* what) {
  const double v = n.number();
  if (!(v >= lo && v <= 9007199254740992.0) || v != std::floor(v)) n.fail(std::string("expected ") + what);
  return static_cast<std::size_t>(v);
}

Series read_series(const Node& root, bool truth) {
  const Node s = root.at("series");
  Series out;
  out.stride = whole(s.at("stride"), 1.0, "a whole number of rows >= 1");
  const Node rows = s.at("row");
  for (std::size_t i = 0; i < rows.array_size(); ++i) {
    out.row.push_back(whole(rows.at(i), 0.0, "a row index"));
    if (i > 0 && out.row[i] <= out.row[i - 1]) rows.at(i).fail("row indices do not increase");
  }
  const std::size_t n = out.row.size();
  if (n == 0) rows.fail("holds no row");
  auto same_length = [&](const Node& a, std::size_t size) {
    if (size != n) a.fail("has " + std::to_string(size) + " entries for " + std::to_string(n) + " rows");
  };
  out.time_s = s.at("time_s").numbers();
  same_length(s.at("time_s"), out.time_s.size());
  const Node payload = s.at("payload_kg");
  same_length(payload, payload.array_size());
  for (std::size_t i = 0; i < n; ++i) out.payload_kg.push_back(payload.at(i).number_or_null());
  if (truth) {
    out.true_kg = s.at("true_payload_kg").numbers();
    same_length(s.at("true_payload_kg"), out.true_kg.size());
  }
  out.boom_pos_pct = s.at("boom_pos_pct").numbers();
  same_length(s.at("boom_pos_pct"), out.boom_pos_pct.size());
  out.boom_head_kPa = s.at("boom_head_kPa").numbers();
  same_length(s.at("boom_head_kPa"), out.boom_head_kPa.size());
  for (std::size_t i = 1; i < n; ++i)
    if (!(out.time_s[i] > out.time_s[i - 1])) s.at("time_s").at(i).fail("time does not increase");
  return out;
}

std::vector<Segment> read_segments(const Node& root) {
  const Node a = root.at("segments");
  std::vector<Segment> out;
  for (std::size_t i = 0; i < a.array_size(); ++i) {
    const Node n = a.at(i);
    Segment s;
    s.kind = n.at("kind").text();
    if (s.kind != "not-scored" && s.kind != "settling" && s.kind != "not-served" && s.kind != "parked" && s.kind != "moving")
      n.at("kind").fail("unknown kind '" + s.kind + "'; expected not-scored, settling, not-served, parked or moving");
    s.first_row = whole(n.at("first_row"), 0.0, "a row index");
    s.last_row = whole(n.at("last_row"), 0.0, "a row index");
    if (s.last_row < s.first_row) n.fail("expected first_row <= last_row");
    s.start_s = n.at("start_s").number();
    s.end_s = n.at("end_s").number();
    if (!out.empty() && s.first_row != out.back().last_row + 1) n.fail("does not follow the previous segment's last row");
    out.push_back(std::move(s));
  }
  return out;
}

// The class of each series row, from the run-length segments.
std::vector<std::string> classes_of(const Series& series, const std::vector<Segment>& segments, const Node& where) {
  std::vector<std::string> out;
  std::size_t k = 0;
  for (std::size_t r : series.row) {
    while (k < segments.size() && segments[k].last_row < r) ++k;
    if (k == segments.size() || segments[k].first_row > r)
      where.fail("no segment covers row " + std::to_string(r));
    out.push_back(segments[k].kind);
  }
  return out;
}

Section run_section(const Node& root, bool truth) {
  Section s;
  s.heading = "Run";
  Table t;
  t.caption = "Settings";
  t.header = {"quantity", "value"};
  auto row = [&](std::string k, std::string v) { t.rows.push_back({std::move(k), std::move(v)}); };
  row("log", root.at("log").text());
  row("machine", root.at("machine").text());
  row("full scale (kg)", fixed(root.at("full_scale_kg").number(), 0));
  row("method", root.at("method").text());
  const auto model = root.find("model");
  row("model", model ? model->text() : std::string("none (a parameter-free method)"));
  row("accelerometer", root.at("accelerometer").boolean() ? "used" : "not in the log (g assumed)");
  row("sample period (s)", sig(root.at("sample_period_s").number(), 6));
  const double fc = root.at("input_cutoff_hz").number();
  row("input low-pass (Hz)", fc > 0.0 ? sig(fc, 4) : std::string("none"));
  row("rows", root.at("rows").text());
  row("rows served", root.at("rows_served").text());
  const Node skipped = root.at("skipped_rows");
  row("damaged lines skipped", std::to_string(skipped.array_size()));
  if (truth) {
    const Node sc = root.at("scoring");
    row("scored", root.at("scored").text());
    row("scored from (s)", fixed(sc.at("score_from_s").number(), 3));
    row("not scored after the start and each change of load (s)", sig(sc.at("settle_after_change_s").number(), 4));
    row("parked below ground speed (m/s)", sig(sc.at("parked_speed_mps").number(), 4));
    row("a raise: filtered boom velocity above (mm/s) for at least (s)",
        sig(sc.at("lift_min_velocity_mmps").number(), 4) + " for " + sig(sc.at("lift_min_duration_s").number(), 4));
  }
  s.blocks.emplace_back(std::move(t));
  if (skipped.array_size() > 0) {
    Table k;
    k.caption = "Damaged lines skipped (--skip-bad-rows)";
    k.header = {"line", "column", "reason"};
    for (std::size_t i = 0; i < skipped.array_size(); ++i) {
      const Node n = skipped.at(i);
      k.rows.push_back({n.at("line").text(), n.at("column").text(), n.at("reason").text()});
    }
    s.blocks.emplace_back(std::move(k));
  }
  return s;
}

// Filled bands behind a panel over the time spans of the segments of one kind.
void add_bands(XYPlot& p, const std::vector<Segment>& segments, const std::string& kind, Color color, double lo,
               double hi, double half_period) {
  for (const Segment& s : segments) {
    if (s.kind != kind) continue;
    const double a = s.start_s - half_period, b = s.end_s + half_period;
    Curve c;
    c.x = {a, b, b, a};
    c.y = {lo, lo, hi, hi};
    c.closed = true;
    c.fill = color;
    c.color = color;
    c.width = 0.5;
    p.curves.push_back(std::move(c));
  }
}

struct YRange {
  double lo = 0.0, hi = 0.0;
};
YRange padded(double lo, double hi) {
  double w = hi - lo;
  if (!(w > 0.0)) w = std::max(std::abs(lo), 1.0) * 0.1;
  return {lo - 0.06 * w, hi + 0.06 * w};
}

XYPlot time_panel(std::string title, std::string y_label, const Series& series, const std::vector<Segment>& segments,
                  YRange y) {
  XYPlot p;
  p.title = std::move(title);
  p.x_label = "time (s)";
  p.y_label = std::move(y_label);
  const double t0 = series.time_s.front(), t1 = series.time_s.back();
  const double half_period =
      series.time_s.size() > 1 ? 0.5 * (t1 - t0) / static_cast<double>(series.time_s.size() - 1) : 0.5;
  p.range = std::array<double, 4>{t0, t1 > t0 ? t1 : t0 + 1.0, y.lo, y.hi};
  add_bands(p, segments, "moving", Color::LightBlue, y.lo, y.hi, half_period);
  add_bands(p, segments, "settling", Color::LightGrey, y.lo, y.hi, half_period);
  add_bands(p, segments, "not-served", Color::Pink, y.lo, y.hi, half_period);
  return p;
}

struct Lift {
  double start_s = 0.0, end_s = 0.0;
};

std::vector<Lift> read_lifts(const Node& root) {
  std::vector<Lift> out;
  const Node each = root.at("scores").at("lifts").at("each");
  for (std::size_t i = 0; i < each.array_size(); ++i)
    out.push_back({each.at(i).at("start_s").number(), each.at(i).at("end_s").number()});
  return out;
}

Section time_section(const Series& series, const std::vector<Segment>& segments, const std::vector<Lift>& lifts,
                     bool truth) {
  Section s;
  s.heading = "Estimate over time";
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& v : series.payload_kg)
    if (v) lo = std::min(lo, *v), hi = std::max(hi, *v);
  for (double v : series.true_kg) lo = std::min(lo, v), hi = std::max(hi, v);
  if (!(hi >= lo)) lo = 0.0, hi = 1.0;
  XYPlot payload = time_panel(truth ? "estimated and true payload" : "estimated payload", "payload (kg)", series,
                              segments, padded(lo, hi));
  // The estimate as curves between the rows it could not serve.
  Curve piece;
  piece.color = Color::Blue;
  piece.width = 1.2;
  std::size_t served = 0;
  std::vector<double> lone_x, lone_y;
  auto flush = [&] {
    if (piece.x.size() == 1) lone_x.push_back(piece.x[0]), lone_y.push_back(piece.y[0]);
    else if (piece.x.size() > 1) payload.curves.push_back(piece);
    piece.x.clear();
    piece.y.clear();
  };
  for (std::size_t i = 0; i < series.time_s.size(); ++i) {
    if (!series.payload_kg[i]) {
      flush();
      continue;
    }
    ++served;
    piece.x.push_back(series.time_s[i]);
    piece.y.push_back(*series.payload_kg[i]);
  }
  flush();
  if (!lone_x.empty()) payload.points.push_back(Points{lone_x, lone_y, "", Color::Blue, 0.6});
  if (truth) {
    Curve t;
    t.x = series.time_s;
    t.y = series.true_kg;
    t.color = Color::Black;
    t.dashed = true;
    t.width = 1.5;
    payload.curves.push_back(std::move(t));
  }
  auto range_of = [](const std::vector<double>& v, double scale) {
    const auto [a, b] = std::minmax_element(v.begin(), v.end());
    return padded(*a * scale, *b * scale);
  };
  const YRange stroke_range = range_of(series.boom_pos_pct, 1.0);
  XYPlot stroke = time_panel("boom stroke (logged)", "boom stroke (%)", series, segments, stroke_range);
  // Each raise of the per-lift table, numbered over its middle.
  for (std::size_t i = 0; i < lifts.size(); ++i)
    stroke.labels.push_back(Label{0.5 * (lifts[i].start_s + lifts[i].end_s),
                                  stroke_range.hi - 0.1 * (stroke_range.hi - stroke_range.lo), std::to_string(i + 1),
                                  Color::Black, 0.5});
  Curve sc;
  sc.x = series.time_s;
  sc.y = series.boom_pos_pct;
  sc.color = Color::Green;
  stroke.curves.push_back(std::move(sc));
  XYPlot pressure = time_panel("boom head pressure (logged)", "boom head pressure (MPa)", series, segments,
                               range_of(series.boom_head_kPa, kMpaPerKpa));
  Curve pc;
  pc.x = series.time_s;
  for (double v : series.boom_head_kPa) pc.y.push_back(v * kMpaPerKpa);
  pc.color = Color::Red;
  pressure.curves.push_back(std::move(pc));

  if (!truth)
    s.blocks.emplace_back(Paragraph{
        "The log has no true_payload_kg column: there is no truth to score against. The page shows the estimate "
        "and the inputs it was computed from."});
  if (served == 0) s.blocks.emplace_back(Paragraph{"The estimator served no row of this log."});
  Plot plot;
  plot.panels.emplace_back(std::move(payload));
  plot.panels.emplace_back(std::move(stroke));
  plot.panels.emplace_back(std::move(pressure));
  plot.columns = 1;
  plot.relative_width = 1.4;
  plot.relative_height = 1.5;
  std::string caption =
      "Top: the estimated payload (blue)" + std::string(truth ? " and the true payload (black, dashed)" : "") +
      " against time; middle: the logged boom stroke (green); bottom: the logged boom head pressure (red).";
  if (truth)
    caption += " Behind all three: moving rows (light blue; parked rows are left white), the rows not scored "
               "in the seconds after the start and after each change of load (grey) and rows the estimator could "
               "not serve (pink); the numbers over the boom stroke name the raises of the table \"Weight per boom "
               "raise\".";
  if (series.stride > 1) caption += " Every " + std::to_string(series.stride) + "th row of the log is drawn.";
  s.blocks.emplace_back(Figure{"estimate_over_time", caption, std::move(plot)});
  return s;
}

void stats_row(Table& t, const std::string& name, const Node& n) {
  if (n.at("rows").number() == 0.0) {
    t.rows.push_back({name, "0", "—", "—", "—", "—", "—", "—", "—"});
    return;
  }
  t.rows.push_back({name, n.at("rows").text(), fixed(n.at("mean_error_kg").number(), 1), fixed(n.at("std_kg").number(), 1),
                    fixed(n.at("p95_abs_error_kg").number(), 1), fixed(n.at("max_abs_error_kg").number(), 1),
                    fixed(n.at("mean_error_pct_fs").number(), 2), fixed(n.at("std_pct_fs").number(), 2),
                    fixed(n.at("p95_abs_error_pct_fs").number(), 2)});
}

Section error_section(const Node& root, const Series& series, const std::vector<std::string>& classes) {
  Section s;
  s.heading = "Errors";
  const Node scores = root.at("scores");
  const double fs = scores.at("full_scale_kg").number();
  if (!(fs > 0.0)) scores.at("full_scale_kg").fail("must be positive");
  std::vector<double> parked, moving;
  for (std::size_t i = 0; i < classes.size(); ++i) {
    if (!series.payload_kg[i]) continue;
    const double e = *series.payload_kg[i] - series.true_kg[i];
    if (classes[i] == "parked") parked.push_back(e);
    if (classes[i] == "moving") moving.push_back(e);
  }
  Plot plot;
  std::string caption;
  for (auto [name, values] : {std::pair<const char*, std::vector<double>*>{"parked", &parked}, {"moving", &moving}}) {
    if (values->empty()) continue;
    Histogram h;
    h.title = std::string(name) + " rows";
    h.x_label = "estimate − truth (kg)";
    h.y_label = "density (1/kg)";
    h.values = *values;
    h.marker = 0.0;
    plot.panels.emplace_back(std::move(h));
    caption += (caption.empty() ? "" : "; ") + std::string(name) + ": " + std::to_string(values->size()) + " rows";
  }
  if (!scores.at("segments_by_true_ground_speed").boolean())
    s.blocks.emplace_back(Paragraph{"The log has no true_ground_speed_mps column: every scored row counts as parked."});
  if (plot.panels.empty()) {
    s.blocks.emplace_back(Paragraph{"No row was scored (the log is shorter than the settle window, or no row was served)."});
  } else {
    plot.columns = static_cast<int>(plot.panels.size());
    plot.relative_width = plot.panels.size() > 1 ? 1.4 : 1.0;
    plot.relative_height = 0.7;
    s.blocks.emplace_back(Figure{
        "error_histograms",
        "Error of the estimate (kg) over the scored rows of each segment, with zero marked (dashed); " + caption +
            (series.stride > 1 ? " (every " + std::to_string(series.stride) + "th row; the table below counts all)."
                               : "."),
        std::move(plot)});
  }
  Table t;
  t.caption = "Errors per segment";
  t.header = {"segment", "rows", "mean (kg)", "std (kg)", "p95 |error| (kg)", "max |error| (kg)", "mean (% FS)",
              "std (% FS)", "p95 |error| (% FS)"};
  stats_row(t, "all scored", scores.at("all"));
  stats_row(t, "parked", scores.at("parked"));
  stats_row(t, "moving", scores.at("moving"));
  stats_row(t, "per lift", scores.at("lifts").at("summary"));
  t.note = "Error = estimate − truth; % FS of the " + fixed(fs, 0) + " kg full scale; p95 is the 95th percentile of " +
           "|error| (nearest rank). Not scored: " + scores.at("rows_settling_after_change").text() +
           " rows after the start and the changes of load, " + scores.at("rows_not_served").text() +
           " scored rows the estimator could not serve. Per lift: one value per boom raise (the table below).";
  s.blocks.emplace_back(std::move(t));
  return s;
}

Section lift_section(const Node& root) {
  Section s;
  s.heading = "Per lift";
  const Node scores = root.at("scores");
  const double fs = scores.at("full_scale_kg").number();
  const Node each = scores.at("lifts").at("each");
  if (each.array_size() == 0) {
    s.blocks.emplace_back(Paragraph{"The scored part of the log holds no boom raise at a constant load."});
    return s;
  }
  Table t;
  t.caption = "Weight per boom raise";
  t.header = {"raise", "from (s)", "to (s)", "estimate (kg)", "true (kg)", "error (kg)", "error (% FS)"};
  for (std::size_t i = 0; i < each.array_size(); ++i) {
    const Node l = each.at(i);
    const double err = l.at("error_kg").number();
    t.rows.push_back({std::to_string(i + 1), fixed(l.at("start_s").number(), 2), fixed(l.at("end_s").number(), 2),
                      fixed(l.at("estimate_kg").number(), 1), fixed(l.at("true_kg").number(), 1), fixed(err, 1),
                      fixed(100.0 * err / fs, 2)});
  }
  t.note = "The weight a scale would show: the estimate averaged over each boom raise (filtered boom velocity above "
           "the threshold of the settings table), raises during which the load changed left out.";
  s.blocks.emplace_back(std::move(t));
  return s;
}

}  // namespace

Page build_estimate_page(const json& summary, const EstimateReportOptions& options) {
  options.validate();
  const Node root(summary, "", options.source_name);
  if (!summary.is_object()) root.fail("expected an object");
  const bool truth = root.at("truth").boolean();
  const Series series = read_series(root, truth);
  std::vector<Segment> segments;
  std::vector<std::string> classes;
  if (truth) {
    segments = read_segments(root);
    classes = classes_of(series, segments, root.at("segments"));
  }
  Page page;
  const std::string log = root.at("log").text();
  page.title = options.title.empty() ? "Payload estimate: " + log : options.title;
  page.subtitle = "Machine " + root.at("machine").text() + ", method " + root.at("method").text() + "; " +
                  root.at("rows_served").text() + " of " + root.at("rows").text() + " rows served" +
                  (truth ? "" : "; no truth to score against");
  page.sections.push_back(run_section(root, truth));
  page.sections.push_back(time_section(series, segments, truth ? read_lifts(root) : std::vector<Lift>{}, truth));
  if (truth) {
    page.sections.push_back(error_section(root, series, classes));
    page.sections.push_back(lift_section(root));
  }
  return page;
}

void write_estimate_report(const json& summary, const std::filesystem::path& dir, const EstimateReportOptions& options) {
  write_page(build_estimate_page(summary, options), dir, options.figures);
}

}  // namespace zbar::reports
