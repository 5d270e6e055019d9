// The estimate report: made from the summary the estimator library writes (the document
// `zbar estimate --json` writes) for a log of a held machine swept over the boom stroke,
// with a change of load, a moving stretch and pressure errors, so every part has data.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "estimator/synthetic_log.hpp"
#include "page_checks.hpp"
#include "support/run_command.hpp"
#include "zbar/estimator/evaluate.hpp"
#include "zbar/estimator/log.hpp"
#include "zbar/estimator/model.hpp"
#include "zbar/estimator/summary.hpp"
#include "zbar/kinematics/machine_file.hpp"
#include "zbar/reports/report_folder.hpp"
#include "zbar/reports/estimate_report.hpp"
#include "zbar/reports/page.hpp"

namespace fs = std::filesystem;
using namespace zbar::reports;
using namespace zbar::test;
using json = nlohmann::ordered_json;
namespace est = zbar::estimator;

namespace {

// 40 s at 15 ms: the boom swept, 2000 kg then 4500 kg from 20 s, driving from 8 to 14 s and
// 28 to 34 s, the head pressure off by a slow wave of 150 kPa (an error to score).
std::string log_csv(bool truth, bool beyond_stroke = false) {
  const zbar::Model model = zbar::default_model();
  std::string csv = "time_s,boom_rod_kPa,boom_head_kPa,boom_pos_pct,bucket_rod_kPa,bucket_head_kPa,bucket_pos_pct,"
                    "accel_x_mps2,accel_y_mps2";
  csv += truth ? ",true_payload_kg,true_ground_speed_mps\n" : "\n";
  char line[256];
  for (int i = 0; i * 0.015 < 40.0; ++i) {
    const double t = i * 0.015, payload = t < 20.0 ? 2000.0 : 4500.0;
    const auto r = held_row(model, 1500.0 + 300.0 * std::sin(0.3 * t), 1500.0, payload);
    const bool moving = (t >= 8.0 && t < 14.0) || (t >= 28.0 && t < 34.0);
    // A stroke sensor reading far beyond its range for 3 s: poses that do not assemble.
    const double boom_pct = beyond_stroke && t >= 35.0 && t < 38.0 ? 400.0 : r.boom_pos_pct;
    int n = std::snprintf(line, sizeof line, "%.3f,%.4f,%.4f,%.5f,%.4f,%.4f,%.5f,0,9.80665", t, r.boom_rod_kPa,
                          r.boom_head_kPa + 150.0 * std::sin(0.7 * t), boom_pct, r.bucket_rod_kPa,
                          r.bucket_head_kPa, r.bucket_pos_pct);
    if (truth) n += std::snprintf(line + n, sizeof line - static_cast<std::size_t>(n), ",%.1f,%.2f", payload, moving ? 2.5 : 0.0);
    std::snprintf(line + n, sizeof line - static_cast<std::size_t>(n), "\n");
    csv += line;
  }
  return csv;
}

// What zbar estimate --json writes for that log, through the libraries.
json summary_of(bool truth, std::size_t max_series_rows = 20000, bool beyond_stroke = false) {
  const zbar::Model machine = zbar::default_model();
  const est::SensorLog log = est::parse_log(log_csv(truth, beyond_stroke), truth ? "run.csv" : "run-no-truth.csv");
  est::EstimatorModel model = est::make_parameter_free_model(est::Method::Static, machine.machine(),
                                                             est::default_input_cutoff_hz(est::Method::Static));
  model.sample_period_s = log.median_period_s();
  const est::Pipeline pipeline(machine, model, log.has_accelerometer);
  const std::vector<est::Estimate> e = est::run_pipeline(pipeline, log);
  const est::ScoringOptions so;
  std::optional<est::Scores> scores;
  if (truth) scores = est::score(log, e, machine.machine().full_scale_payload_kg, so);
  est::EstimateRunInfo info;
  info.machine_name = machine.machine().name;
  info.full_scale_kg = machine.machine().full_scale_payload_kg;
  info.model = &model;
  est::SummaryOptions o;
  o.max_series_rows = max_series_rows;
  return est::estimate_summary(log, e, info, scores ? &*scores : nullptr, so, o);
}

const Table* table_named(const Page& page, const std::string& caption) {
  for (const Table* t : tables_of(page))
    if (t->caption == caption) return t;
  return nullptr;
}

std::string f1(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.1f", std::abs(v) < 0.05 ? 0.0 : v);
  return b;
}
std::string f2(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.2f", std::abs(v) < 0.005 ? 0.0 : v);
  return b;
}

}  // namespace

TEST(EstimateSummary, SaysWhatItIsAndCoversEveryRow) {
  const json j = summary_of(true);
  EXPECT_EQ(j["format"], est::kEstimateSummaryFormat);
  EXPECT_TRUE(j["truth"].get<bool>());
  const std::size_t rows = j["rows"].get<std::size_t>();
  // The segments run-length encode every row, in order, and all five kinds that occur appear.
  std::size_t next = 0;
  std::set<std::string> kinds;
  for (const auto& s : j["segments"]) {
    EXPECT_EQ(s["first_row"].get<std::size_t>(), next);
    next = s["last_row"].get<std::size_t>() + 1;
    kinds.insert(s["kind"].get<std::string>());
  }
  EXPECT_EQ(next, rows);
  EXPECT_EQ(kinds, (std::set<std::string>{"settling", "parked", "moving"}));
  EXPECT_EQ(j["series"]["stride"], 1);
  EXPECT_EQ(j["series"]["time_s"].size(), rows);
  EXPECT_GT(j["scores"]["moving"]["rows"].get<int>(), 500);
  EXPECT_GT(j["scores"]["lifts"]["each"].size(), 0u);
  // Thinned series keep a constant stride and their row indices.
  const json thin = summary_of(true, 1000);
  const std::size_t stride = thin["series"]["stride"].get<std::size_t>();
  EXPECT_EQ(stride, (rows + 999) / 1000);
  EXPECT_LE(thin["series"]["rows"].get<std::size_t>(), 1000u);
  EXPECT_EQ(thin["series"]["row"][1].get<std::size_t>(), stride);
  // Without truth: nothing to score against, the series still there.
  const json bare = summary_of(false);
  EXPECT_FALSE(bare["truth"].get<bool>());
  EXPECT_FALSE(bare.contains("scores"));
  EXPECT_FALSE(bare.contains("segments"));
  EXPECT_FALSE(bare["series"].contains("true_payload_kg"));
}

TEST(EstimateReport, WritesEveryFigureValidAndThePageLinksResolve) {
  TempDir dir;
  const json j = summary_of(true);
  EstimateReportOptions options;
  options.source_name = "s.json";
  write_estimate_report(j, dir.path() / "report", options);
  const Page page = build_estimate_page(j, options);
  std::set<std::string> stems;
  for (const Figure* f : figures_of(page)) {
    stems.insert(f->stem);
    FigureOptions o = options.figures;
    o.width_px = f->plot.width_px(options.figures);
    o.height_px = f->plot.height_px(options.figures);
    expect_figure_files(dir.path() / "report" / kFigureDirectory / f->stem, o);
  }
  EXPECT_EQ(stems, (std::set<std::string>{"estimate_over_time", "error_histograms"}));
  expect_page_links_resolve(dir.path() / "report");
  // No temporary left behind: the only hidden file is the list of the report's files.
  for (const auto& e : fs::recursive_directory_iterator(dir.path() / "report"))
    if (e.path().filename() != kReportManifest) {
      EXPECT_NE(e.path().filename().string()[0], '.') << e.path();
    }
  EXPECT_TRUE(fs::is_regular_file(dir.path() / "report" / kReportManifest));
}

TEST(EstimateReport, TablesCarryTheSummarysNumbers) {
  const json j = summary_of(true);
  const Page page = build_estimate_page(j);
  const Table* errors = table_named(page, "Errors per segment");
  ASSERT_NE(errors, nullptr);
  ASSERT_EQ(errors->rows.size(), 4u);
  const json& s = j["scores"];
  int r = 0;
  for (const json* seg : {&s["all"], &s["parked"], &s["moving"], &s["lifts"]["summary"]}) {
    const auto& row = errors->rows[r++];
    ASSERT_GT((*seg)["rows"].get<int>(), 0) << row[0];
    EXPECT_EQ(row[1], std::to_string((*seg)["rows"].get<int>()));
    EXPECT_EQ(row[2], f1((*seg)["mean_error_kg"].get<double>())) << row[0];
    EXPECT_EQ(row[3], f1((*seg)["std_kg"].get<double>())) << row[0];
    EXPECT_EQ(row[4], f1((*seg)["p95_abs_error_kg"].get<double>())) << row[0];
    EXPECT_EQ(row[5], f1((*seg)["max_abs_error_kg"].get<double>())) << row[0];
    EXPECT_EQ(row[6], f2((*seg)["mean_error_pct_fs"].get<double>())) << row[0];
    EXPECT_EQ(row[7], f2((*seg)["std_pct_fs"].get<double>())) << row[0];
    EXPECT_EQ(row[8], f2((*seg)["p95_abs_error_pct_fs"].get<double>())) << row[0];
  }
  // The pressure wave makes a real error: the table is not all zeros.
  EXPECT_GT(s["moving"]["p95_abs_error_kg"].get<double>(), 20.0);
  const Table* lifts = table_named(page, "Weight per boom raise");
  ASSERT_NE(lifts, nullptr);
  ASSERT_EQ(lifts->rows.size(), s["lifts"]["each"].size());
  for (std::size_t i = 0; i < lifts->rows.size(); ++i) {
    const json& l = s["lifts"]["each"][i];
    EXPECT_EQ(lifts->rows[i][3], f1(l["estimate_kg"].get<double>()));
    EXPECT_EQ(lifts->rows[i][4], f1(l["true_kg"].get<double>()));
    EXPECT_EQ(lifts->rows[i][5], f1(l["error_kg"].get<double>()));
    EXPECT_EQ(lifts->rows[i][6], f2(100.0 * l["error_kg"].get<double>() / 6750.0));
  }
}

TEST(EstimateReport, WithoutTruthShowsTheEstimateAndSaysThereIsNothingToScore) {
  TempDir dir;
  const json j = summary_of(false);
  write_estimate_report(j, dir.path() / "report");
  const Page page = build_estimate_page(j);
  EXPECT_EQ(table_named(page, "Errors per segment"), nullptr);
  EXPECT_EQ(figures_of(page).size(), 1u);
  const std::string html = read_all(dir.path() / "report" / "index.html");
  EXPECT_NE(html.find("there is no truth to score against"), std::string::npos);
  expect_page_links_resolve(dir.path() / "report");
}

TEST(EstimateReport, RowsTheEstimatorCouldNotServeAreGapsNotNumbers) {
  TempDir dir;
  const json j = summary_of(true, 20000, true);
  const std::size_t served = j["rows_served"].get<std::size_t>(), rows = j["rows"].get<std::size_t>();
  ASSERT_LT(served, rows);
  std::size_t nulls = 0;
  for (const auto& v : j["series"]["payload_kg"]) nulls += v.is_null();
  EXPECT_EQ(nulls, rows - served);
  bool marked = false;
  for (const auto& s : j["segments"]) marked = marked || s["kind"] == "not-served";
  EXPECT_TRUE(marked);
  EXPECT_GT(j["scores"]["rows_not_served"].get<int>(), 0);
  write_estimate_report(j, dir.path() / "report");
  expect_page_links_resolve(dir.path() / "report");
  const EstimateReportOptions options;
  const Page page = build_estimate_page(j, options);
  for (const Figure* f : figures_of(page)) {
    FigureOptions o = options.figures;
    o.width_px = f->plot.width_px(options.figures);
    o.height_px = f->plot.height_px(options.figures);
    expect_figure_files(dir.path() / "report" / kFigureDirectory / f->stem, o);
  }
}

TEST(EstimateReport, ADamagedSummaryIsRefusedNamingThePointer) {
  json j = summary_of(true);
  j["series"]["boom_head_kPa"].erase(3);
  try {
    build_estimate_page(j, EstimateReportOptions{"s.json", "", {}});
    FAIL() << "accepted";
  } catch (const EstimateFormatError& e) {
    EXPECT_NE(std::string(e.what()).find("s.json: /series/boom_head_kPa: has "), std::string::npos) << e.what();
  }
  json k = summary_of(true);
  k["series"]["payload_kg"][5] = "x";
  EXPECT_THROW(build_estimate_page(k), EstimateFormatError);
  json m = summary_of(true);
  m.erase("scores");
  try {
    build_estimate_page(m, EstimateReportOptions{"s.json", "", {}});
    FAIL() << "accepted";
  } catch (const EstimateFormatError& e) {
    EXPECT_NE(std::string(e.what()).find("s.json: /scores: missing"), std::string::npos) << e.what();
  }
}
