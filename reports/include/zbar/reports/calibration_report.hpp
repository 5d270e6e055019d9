#pragma once
// The report of one calibration: figures (PNG, SVG, PDF) and one offline index.html.
//
// Input: the calibration JSON of zbar calibrate --json, read as data only (no dependency on
// the calibration library), so a saved calibration can be re-plotted. Lengths and point
// residuals in mm, angle residuals in degrees, whitened residuals in sigmas.

#include <filesystem>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "zbar/reports/figures.hpp"
#include "zbar/reports/page.hpp"

namespace zbar::reports {

// The calibration JSON lacks a required key or has one of the wrong type. what() names
// the source (file name) and the JSON pointer, e.g. "cal.json: /link_lengths_mm: missing".
class CalibrationFormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CalibrationReportOptions {
  // Named in error messages; the calibration's file name when it came from one.
  std::string source_name = "calibration";
  // Page title; empty gives "Calibration: <machine>".
  std::string title;
  FigureOptions figures;

  // Throws std::invalid_argument naming the field and its value.
  bool IsValid(std::string* error) const { return figures.IsValid(error); }
  void validate() const { figures.validate(); }
};

// The page of a calibration without writing any figure. Throws CalibrationFormatError.
//
// Sections: "Fit summary" (settings and fit table, sensor offsets table), "Residuals per
// pose" (figure residuals_per_pose, table), "Link lengths" (figure length_shifts, table),
// "Unidentifiable directions" and "Suspected outliers".
Page build_calibration_page(const nlohmann::ordered_json& calibration, const CalibrationReportOptions& options = {});

// Writes dir/index.html and its figures under dir/figures/ (dir is created when absent),
// each file atomically. Throws CalibrationFormatError, std::invalid_argument (options) or
// std::runtime_error (an unwritable directory, a plotting failure).
void write_calibration_report(const nlohmann::ordered_json& calibration, const std::filesystem::path& dir,
                              const CalibrationReportOptions& options = {});

}  // namespace zbar::reports
