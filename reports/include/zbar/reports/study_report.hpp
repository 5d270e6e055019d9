#pragma once
// The report of one tolerance study: figures (PNG, SVG, PDF) and one offline index.html.
//
// Input: the study JSON of the tolerance engine (zbar study --json). Deviations are in mm
// relative to each joint's nominal position at that pose, front-frame system (x forward,
// y up); angles in degrees; forces N; masses kg.

#include <filesystem>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "zbar/kinematics/model.hpp"
#include "zbar/reports/figures.hpp"
#include "zbar/reports/page.hpp"
#include "zbar/tolerance/study.hpp"

namespace zbar::reports {

// The study JSON lacks a required key or has one of the wrong type. what() names the
// source (file name) and the JSON pointer, e.g. "study.json: /poses/0/joints: missing".
class StudyFormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The study's joints do not sit where the machine puts them: the report was given the
// wrong machine. what() names the pose, the joint and both positions.
class StudyMachineMismatch : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class DetailedPoses {
  First,  // per-pose figures only for the first pose (the reference pose of a default study)
  All,    // per-pose figures for every pose of the study
};

struct StudyReportOptions {
  // Named in error messages; the study's file name when it came from one.
  std::string source_name = "study";
  // Page title; empty gives "Tolerance study: <machine>".
  std::string title;
  FigureOptions figures;
  DetailedPoses detailed_poses = DetailedPoses::First;
  // At most this many sample points per scatter (evenly subsampled); the envelope and
  // the histograms always use every sample the study holds.
  int max_scatter_points = 3000;
  // How much the linkage drawing magnifies each joint's 99.73% ellipse; 0 picks a round
  // factor that makes the largest ellipse about 4% of the drawing's extent.
  double linkage_magnification = 0.0;
  // How far (mm) a study joint's nominal may sit from where the machine poses it.
  double machine_match_tolerance_mm = 1e-3;

  // Throws std::invalid_argument naming the field and its value.
  // Ceres-style: true, or false with the reason (naming the field and its value) in *error.
  bool IsValid(std::string* error) const;
  // Throws std::invalid_argument with IsValid's reason.
  void validate() const;
};

// The page of a study without writing any figure (the tables and the figure list with
// the file names the figures get). Throws StudyFormatError or StudyMachineMismatch.
Page build_study_page(const nlohmann::ordered_json& study, const Model& model, const StudyReportOptions& options = {});

// The page of a study result itself, as `zbar study --report` draws it: the page of
// build_study_page(tolerance::to_json(result)) (StudyPageText.TheResultItselfGivesTheDocumentsPage),
// with a document's tree built only for the poses it details; the table of every pose, the
// stroke maps and the machine check read the others' summaries from the result (at 10,000
// poses their tree cost more CPU than the figures). source_name still names the complaints.
Page build_study_page(const tolerance::StudyResult& result, const Model& model, const StudyReportOptions& options = {});
void write_study_report(const tolerance::StudyResult& result, const Model& model, const std::filesystem::path& dir,
                        const StudyReportOptions& options = {});

// Writes dir/index.html and its figures under dir/figures/ (dir is created when absent).
// Every file is written under a temporary name and renamed into place. Throws
// StudyFormatError, StudyMachineMismatch, std::invalid_argument (options) or
// std::runtime_error (an unwritable directory, a plotting failure).
void write_study_report(const nlohmann::ordered_json& study, const Model& model, const std::filesystem::path& dir,
                        const StudyReportOptions& options = {});

}  // namespace zbar::reports
