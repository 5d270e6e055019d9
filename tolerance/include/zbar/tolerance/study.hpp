#pragma once
// The tolerance study: perturb every bore within its zone, pose each perturbed machine at
// a sweep of cylinder lengths, and gather per-pose statistics with their standard errors,
// next to the first-order (DLM) result S Sigma S^T.
//
// Units: mm, deg, kg, N. Joint deviations are relative to the nominal pose (the model's
// as-built bores posed at the same cylinder lengths), in the front-frame system.
// Forces are taken at the machine's full-scale payload.
//
// Determinism: samples are split into chunks that depend only on the sample count, each
// chunk accumulates in sample order, and chunks merge in index order; histogram counts
// are integers. So a study is bit-identical whatever the thread count.

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "zbar/kinematics/linearised.hpp"
#include "zbar/kinematics/model.hpp"
#include "zbar/tolerance/perturbation.hpp"

namespace zbar::tolerance {

enum class Method { MonteCarlo, Qmc, LatinHypercube, Dlm };
// Which poses keep plot samples: the first pose that assembles (the one a report details
// by default) or every pose (`zbar report --all-poses`).
enum class PlotPoses { First, All };
inline constexpr std::array kMethods{Method::MonteCarlo, Method::Qmc, Method::LatinHypercube, Method::Dlm};
const char* ToString(Method m);  // "mc", "qmc", "lhs", "dlm"
bool FromString(std::string_view name, Method* m);  // false (and *m unchanged) for an unknown name
inline const char* name(Method m) { return ToString(m); }
// Latin hypercube designs are held in memory (4 bytes per coordinate per sample).
inline constexpr std::int64_t kMaxLatinHypercubeSamples = 1'000'000;
// Results do not depend on the thread count, so more threads than cores are allowed, up to
// this many: each is a real thread with its own stack, and 100000 of them exhaust the
// process's address-space mappings (TBB then crashes instead of failing).
inline constexpr int kMaxThreads = 1024;

struct StudyOptions {
  Method method = Method::MonteCarlo;
  std::int64_t samples = 10000;  // all replicates together for qmc and lhs
  std::uint64_t seed = 1;
  int threads = 0;               // 0: all cores; at most kMaxThreads
  int replicates = 16;           // qmc and lhs: independent designs, for standard errors
  bool truncated = false;        // normal only: condition the normal on its zone
  int plot_samples = 2000;       // per plotted pose: the first K samples' outputs kept for plots
  PlotPoses plot_poses = PlotPoses::First;
  // Regression contributions use the samples with index below this (bounds the hot-path
  // cost of the cross moments on big runs; 0 disables them).
  std::int64_t regression_samples = 20000;
  int histogram_bins = 4096;     // lift-capacity quantiles: bins over nominal +/- 12 DLM sigma
  bool keep_samples = false;     // every sample's outputs as CSV text (memory grows with N)
  // Pose batches of samples in SIMD lanes (Google Highway, the best target the processor
  // has); false: the scalar reference, lane by lane. The results are the same bits.
  bool vectorised = true;

  // Ceres-style: true, or false with "field = value: why" in *error.
  bool IsValid(std::string* error) const;
  // Throws std::invalid_argument "study option " + IsValid's reason.
  void validate() const;
};

struct StudyPose {
  double boom_cyl_mm = 0.0;
  double bucket_cyl_mm = 0.0;
};

// Sampled scalar, as a deviation-free absolute value.
struct ScalarStats {
  double nominal = 0.0;
  double mean = 0.0;
  double std = 0.0;
  double min = 0.0;
  double max = 0.0;
  double se_mean = 0.0;  // Monte Carlo standard error of mean / std
  double se_std = 0.0;
  std::int64_t count = 0;
};

struct JointStats {
  Vec2 nominal = Vec2::Zero();   // absolute position at the nominal pose, mm
  Vec2 mean = Vec2::Zero();      // absolute
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();  // of the deviation, mm^2
  Vec2 std = Vec2::Zero();
  Vec2 max_dev = Vec2::Zero();   // largest |deviation| in x and y
  Vec2 se_mean = Vec2::Zero();
  Vec2 se_std = Vec2::Zero();
};

// Error ellipses (Ellipse, error_ellipse) are the shared definition in kinematics/linearised.hpp.

struct Quantile {
  double probability = 0.0;
  double value = 0.0;
  double ci_low = 0.0;   // 95% distribution-free (order-statistic) confidence interval
  double ci_high = 0.0;
};

// One output's variance shares per random input (input order of the Perturbation),
// summing to 1 (all zero when the output does not vary).
struct Contribution {
  std::string output;  // "joint:F:x", "lift_capacity", "cylinder_force:boom"
  std::vector<double> shares;
};

inline constexpr int kMovingBodyCount = kBodyCount - 1;  // boom, bell_crank, bucket_link, bucket

struct DlmResult {
  std::array<Eigen::Matrix2d, kJointCount> joint_cov{};
  std::array<double, kMovingBodyCount> rotation_std_deg{};
  std::array<double, kBorePairCount> link_length_std_mm{};
  double boom_force_std_N = 0.0;
  double bucket_force_std_N = 0.0;
  double lift_capacity_std_kg = 0.0;  // 0 when the nominal lift capacity is undefined
};

// Outputs of the first K samples at one pose, for plots (absolute values).
struct PlotSamples {
  bool kept = false;  // this pose keeps plot samples (StudyOptions::plot_poses)
  int count = 0;  // assembled samples among the first K
  std::array<std::vector<double>, kJointCount> dx, dy;  // deviations, mm
  std::vector<double> lift_capacity_kg;                 // NaN-free: samples without one are left out
  std::vector<double> boom_force_N, bucket_force_N;
  std::array<std::vector<double>, kBorePairCount> link_length_mm;
};

struct PoseResult {
  StudyPose pose;
  PoseStatus nominal_status = PoseStatus::Ok;  // nothing below is filled unless Ok
  std::int64_t samples = 0;
  std::int64_t assembled = 0;
  double assembled_fraction() const { return samples > 0 ? double(assembled) / double(samples) : 0.0; }

  std::array<JointStats, kJointCount> joints{};
  std::array<ScalarStats, kMovingBodyCount> rotations_deg{};  // body rotation from its reference orientation
  std::array<ScalarStats, kBorePairCount> link_lengths_mm{};  // bore_pairs() order
  ScalarStats boom_force_N, bucket_force_N;
  bool lift_defined = false;  // the nominal pose has a lift capacity
  ScalarStats lift_capacity_kg;
  Quantile q00135, q99865;

  DlmResult dlm;
  std::vector<Contribution> contributions;             // from S Sigma S^T
  std::vector<Contribution> contributions_regression;  // sampled runs: from cov(input, output)
  PlotSamples plot;
};

struct StudySummary {
  Method method = Method::MonteCarlo;
  ToleranceModel model = ToleranceModel::Bore;
  std::int64_t samples = 0;
  int poses = 0;
  int threads = 0;
  double wall_seconds = 0.0;
  double min_assembled_fraction = 1.0;

  std::string BriefReport() const;
  std::string FullReport() const;
  // Not in any output file: timings differ between runs.
  double sample_poses_per_second() const;
};

struct StudyResult {
  std::string machine;
  StudyOptions options;
  ToleranceSpec tolerance;
  Perturbation perturbation;
  std::vector<PoseResult> poses;
  StudySummary summary;
  // options.keep_samples: one CSV row per sample and pose, header first.
  std::string samples_csv;
  // What the cylinder forces are taken at, so outputs can say so: the machine's full-scale
  // payload, and the head-side area of all cylinders of each kind (pressure = force / area).
  double force_payload_kg = 0.0;
  double boom_head_area_mm2 = 0.0, bucket_head_area_mm2 = 0.0;
};

// progress(done, total) is called now and then from worker threads (serialised).
using Progress = std::function<void(std::int64_t done, std::int64_t total)>;

// Runs the study. Bad options throw std::invalid_argument; poses whose nominal machine
// does not assemble are returned with that status and no statistics.
StudyResult run_study(const Model& model, const ToleranceSpec& tolerance, const std::vector<StudyPose>& poses,
                      const StudyOptions& options, const Progress& progress = {});

}  // namespace zbar::tolerance
