#include "synthetic_study.hpp"

#include <vector>

#include "zbar/tolerance/study.hpp"
#include "zbar/tolerance/study_json.hpp"

namespace zbar::test {

tolerance::StudyResult synthetic_study_result(const Model& model, const SyntheticStudyOptions& o) {
  std::vector<tolerance::StudyPose> poses{{model.reference_boom_cyl_mm(), model.reference_bucket_cyl_mm()}};
  const CylinderSpec& bc = model.boom_cylinder();
  const CylinderSpec& kc = model.bucket_cylinder();
  if (o.unassembled_pose) poses.push_back({bc.retracted_mm + 0.5 * bc.stroke_mm, 100.0});
  for (int r = 0; r < o.grid; ++r)
    for (int c = 0; c < o.grid; ++c) {
      const double fb = o.grid == 1 ? 0.5 : 0.15 + 0.7 * c / (o.grid - 1);
      const double fk = o.grid == 1 ? 0.5 : 0.15 + 0.7 * r / (o.grid - 1);
      poses.push_back({bc.retracted_mm + fb * bc.stroke_mm, kc.retracted_mm + fk * kc.stroke_mm});
    }
  tolerance::StudyOptions so;
  so.method = o.dlm_only ? tolerance::Method::Dlm : tolerance::Method::MonteCarlo;
  so.samples = o.dlm_only ? 0 : o.samples;
  so.seed = o.seed;
  so.threads = 1;
  so.plot_poses = o.plot_poses;
  return tolerance::run_study(model, model.machine().tolerance, poses, so);
}

nlohmann::ordered_json synthetic_study(const Model& model, const SyntheticStudyOptions& o) {
  return tolerance::to_json(synthetic_study_result(model, o));
}

}  // namespace zbar::test
