#pragma once
// A small study document for the report tests, made the way `zbar study --json` makes it:
// tolerance::run_study, then the study schema's own writer (tolerance::to_json), so the
// report tests read exactly what the engine writes and the schema is defined once.

#include <nlohmann/json.hpp>

#include "zbar/kinematics/model.hpp"
#include "zbar/tolerance/study.hpp"

namespace zbar::test {

struct SyntheticStudyOptions {
  int samples = 2000;
  int grid = 3;  // grid x grid poses over both strokes after the reference pose
  bool dlm_only = false;  // method "dlm": linearised joints, no plot_samples
  unsigned seed = 7;
  bool unassembled_pose = false;  // a second pose whose nominal linkage does not assemble
  tolerance::PlotPoses plot_poses = tolerance::PlotPoses::First;
};

// The study itself, and its document (tolerance::to_json of it).
tolerance::StudyResult synthetic_study_result(const Model& model, const SyntheticStudyOptions& options = {});

nlohmann::ordered_json synthetic_study(const Model& model, const SyntheticStudyOptions& options = {});

}  // namespace zbar::test
