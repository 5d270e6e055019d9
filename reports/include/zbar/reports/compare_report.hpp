#pragma once
// Two tolerance studies side by side, as one compares them after changing a tolerance or a
// model: per pose and joint the sigmas and 99.73% ellipse semi-axes of both and their ratios
// (B / A), the lift-capacity spread ratio, and a page with both ellipses on one panel.
//
// Input: two study JSONs (zbar study --json). Poses are matched by their cylinder lengths
// (mm); a pose in only one study is listed, not compared. Units: mm, kg.

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "zbar/reports/figures.hpp"
#include "zbar/reports/page.hpp"

namespace zbar::reports {

// A study JSON lacks a key the comparison needs. what() names the source and JSON pointer.
class CompareFormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct JointComparison {
  std::string joint;                         // "A".."I"
  Eigen::Matrix2d cov_a, cov_b;              // of the deviation, mm^2
  Eigen::Vector2d sigma_a, sigma_b;          // x, y, mm
  double a9973_a = 0, b9973_a = 0, a9973_b = 0, b9973_b = 0;  // 99.73% semi-axes, mm
  // B / A; 1 when both are 0 (a joint that does not move in either), absent when only A is 0.
  std::optional<double> sigma_x_ratio, sigma_y_ratio, a9973_ratio, b9973_ratio;
};

struct PoseComparison {
  int pose_a = 0, pose_b = 0;  // numbered from 1 in each study
  double boom_cyl_mm = 0, bucket_cyl_mm = 0;
  std::vector<JointComparison> joints;
  std::optional<double> lift_std_a_kg, lift_std_b_kg, lift_std_ratio;
};

struct StudyComparison {
  std::string source_a, source_b, machine_a, machine_b;
  // Settings that differ ("model: bore -> joint"), for the reader to know what changed.
  std::vector<std::string> differences;
  std::vector<PoseComparison> poses;
  std::vector<std::string> unmatched;  // poses in only one of the studies, described
};

struct CompareOptions {
  // Poses whose cylinder lengths agree within this (mm) are the same pose.
  double pose_match_mm = 1e-3;
  // Throws std::invalid_argument naming the field and its value.
  void validate() const;
};

// Throws CompareFormatError naming the source and JSON pointer, or std::invalid_argument
// when no pose is in both studies.
StudyComparison compare_studies(const nlohmann::ordered_json& a, const std::string& source_a,
                                const nlohmann::ordered_json& b, const std::string& source_b,
                                const CompareOptions& options = {});

// The comparison as JSON (finite numbers only; an undefined ratio is null).
nlohmann::ordered_json to_json(const StudyComparison& c);
// Tables per pose for a terminal.
std::string to_text(const StudyComparison& c);

// The page: what differs, the lift-spread ratio per pose, per pose a table of joints, and for
// the first compared pose (all of them with all_poses) a figure with one panel per joint
// holding both 99.73% ellipses (A blue, B orange dashed, centred on the nominal).
Page build_compare_page(const StudyComparison& c, bool all_poses = false);
void write_compare_report(const StudyComparison& c, const std::filesystem::path& dir, const FigureOptions& figures,
                          bool all_poses = false);

}  // namespace zbar::reports
