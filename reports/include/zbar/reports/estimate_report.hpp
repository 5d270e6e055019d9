#pragma once
// The report of one run of the payload estimator over a log: the estimate against the truth
// over time with the scored segments marked (the reference study's Figures 4 to 6), the boom
// stroke and head pressure beneath, error histograms of the parked and moving rows, and the
// tables of the summary (errors per segment, the weight per boom raise).
//
// Input: the estimate summary of zbar estimate --json (format "zbar.estimate-summary/1",
// documented in estimator/include/zbar/estimator/summary.hpp), read as data only, so a saved
// summary re-plots the same page (zbar report SUMMARY.json --out DIR). Masses in kg, errors
// also in % of the machine's full-scale payload, time in s, pressures drawn in MPa.

#include <filesystem>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "zbar/reports/figures.hpp"
#include "zbar/reports/page.hpp"

namespace zbar::reports {

// The summary lacks a required key or has one of the wrong type or length. what() names
// the source and the JSON pointer, e.g. "est.json: /series/time_s: missing".
class EstimateFormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct EstimateReportOptions {
  std::string source_name = "estimate summary";  // named in error messages
  std::string title;                             // empty: "Payload estimate: <log>"
  FigureOptions figures;

  bool IsValid(std::string* error) const { return figures.IsValid(error); }
  void validate() const { figures.validate(); }
};

// The page without writing any figure. Throws EstimateFormatError.
//
// Sections: "Run" (settings table, skipped lines), "Estimate over time" (figure
// estimate_over_time), and with truth "Errors" (figure error_histograms, table "Errors per
// segment") and "Per lift" (table "Weight per boom raise"); without truth a paragraph says
// there is no truth to score against.
Page build_estimate_page(const nlohmann::ordered_json& summary, const EstimateReportOptions& options = {});

// Writes dir/index.html and dir/figures/ (dir created when absent), each file atomically.
// Throws EstimateFormatError, std::invalid_argument (options) or std::runtime_error.
void write_estimate_report(const nlohmann::ordered_json& summary, const std::filesystem::path& dir,
                           const EstimateReportOptions& options = {});

}  // namespace zbar::reports
