#pragma once
// A study JSON in the tolerance engine's schema, made here from the exact Jacobians
// (first-order propagation of normal bore deviations), so the report tests need neither
// the tolerance module nor a stored file. The numbers are consistent with each other
// (samples, covariances, ellipses, quantiles), which is what the report has to show.

#include <nlohmann/json.hpp>

#include "zbar/kinematics/model.hpp"

namespace zbar::test {

struct SyntheticStudyOptions {
  int samples = 2000;
  int grid = 3;  // grid x grid poses over both strokes after the reference pose
  bool dlm_only = false;  // method "dlm": linearised joints, no plot_samples
  unsigned seed = 7;
};

nlohmann::ordered_json synthetic_study(const Model& model, const SyntheticStudyOptions& options = {});

}  // namespace zbar::test
