#include "zbar/tolerance/study.hpp"

#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <mutex>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>

#include <Eigen/Dense>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "accumulators.hpp"
#include "batch.hpp"
#include "zbar/kinematics/derivatives.hpp"
#include "zbar/kinematics/enum_names.hpp"
#include "zbar/kinematics/number_text.hpp"
#include "zbar/kinematics/statics.hpp"
#include "zbar/tolerance/sampler.hpp"

namespace zbar::tolerance {

using detail::estimate;
using detail::Histogram;
using detail::kBoomForceOutput;
using detail::kBucketForceOutput;
using detail::kLiftOutput;
using detail::kRegressionOutputCount;
using detail::PoseAccumulator;

const char* ToString(Method m) {
  switch (m) {
    case Method::MonteCarlo: return "mc";
    case Method::Qmc: return "qmc";
    case Method::LatinHypercube: return "lhs";
    case Method::Dlm: return "dlm";
  }
  return "unknown";
}
bool FromString(std::string_view name, Method* m) { return value_named(kMethods, name, m); }

bool StudyOptions::IsValid(std::string* error) const {
  auto bad = [error](const std::string& field, auto value, const std::string& why) {
    if (error) {
      std::ostringstream os;
      os << field << " = " << value << ": " << why;
      *error = os.str();
    }
    return false;
  };
  if (method != Method::Dlm && samples < 1) return bad("samples", samples, "must be at least 1");
  if (samples < 0) return bad("samples", samples, "must not be negative");
  if (samples > 1'000'000'000'000LL) return bad("samples", samples, "must be at most 10^12");
  if (threads < 0) return bad("threads", threads, "must be 0 (all cores) or positive");
  if (threads > kMaxThreads) return bad("threads", threads, "must be at most " + std::to_string(kMaxThreads));
  if (method == Method::Qmc || method == Method::LatinHypercube) {
    if (replicates < 2) return bad("replicates", replicates, "QMC and LHS need at least 2 replicates for standard errors");
    if (samples < replicates) return bad("samples", samples, "QMC and LHS need at least one sample per replicate");
  }
  if (method == Method::LatinHypercube && samples > kMaxLatinHypercubeSamples)
    return bad("samples", samples, "Latin hypercube designs are held in memory; use at most 1000000 (or mc/qmc)");
  if (plot_samples < 0) return bad("plot_samples", plot_samples, "must be zero or positive");
  if (regression_samples < 0) return bad("regression_samples", regression_samples, "must be zero or positive");
  if (histogram_bins < 16) return bad("histogram_bins", histogram_bins, "must be at least 16");
  return true;
}

void StudyOptions::validate() const {
  if (std::string why; !IsValid(&why)) throw std::invalid_argument("study option " + why);
}

namespace {

constexpr double kToDeg = 180.0 / std::numbers::pi;
constexpr std::array<Body, kMovingBodyCount> kMovingBodies{Body::Boom, Body::BellCrank, Body::BucketLink,
                                                           Body::Bucket};
constexpr int kMaxChunks = 64;
constexpr std::int64_t kMinChunkSamples = 2048;
constexpr std::int64_t kProgressStride = 512;
// Poses accumulated together: 64 chunks x 64 poses of accumulators are about 30 MB.
constexpr int kPoseBlock = 64;

struct Nominal {
  PoseStatus status = PoseStatus::Ok;
  std::array<Vec2, kJointCount> joints{};
  std::array<double, kMovingBodyCount> rotation_deg{};
  std::array<Vec2, kMovingBodyCount> rotation_cos_sin{};  // (cos, sin) of each nominal rotation
  double boom_force_N = 0.0, bucket_force_N = 0.0;
  bool lift_defined = false;
  double lift_kg = 0.0;
};

// The outputs of one perturbed machine at one pose; what the accumulators and plots see.
struct SampleOutputs {
  std::array<Vec2, kJointCount> dev{};
  std::array<double, kMovingBodyCount> rotation_dev_deg{};
  double boom_force_N = 0.0, bucket_force_N = 0.0;
  bool lift_ok = false;
  double lift_kg = 0.0;
};

// What the first K samples leave for plots, per pose, before compaction.
struct PlotRow {
  bool assembled = false;
  SampleOutputs out;
  std::array<double, kBorePairCount> link{};
};

struct Chunk {
  int replicate = 0;
  std::int64_t first = 0, last = 0;  // sample indices [first, last)
  std::int64_t design_offset = 0;      // qmc, lhs: the point of sample `first` in its replicate's design
  std::string csv;
};


// One regression sample's cross moments. The bore and joint models' dimension counts are
// compile-time here so that the inner loops vectorise without a runtime alias check and a
// remainder loop; the sums are element-wise, so the result is the same as the plain loop's.
template <int Dims>
void add_cross_moments(const double* __restrict x, const double* __restrict y, PoseAccumulator& a) {
  detail::RegressionMoments& m = a.regression();
  double* __restrict sx = m.reg_x.data();
  double* __restrict sxx = m.reg_xx.data();
  for (int k = 0; k < Dims; ++k) {
    sx[k] += x[k];
    sxx[k] += x[k] * x[k];
  }
  for (int r = 0; r < kRegressionOutputCount; ++r) {
    m.reg_y[r] += y[r];
    const double yr = y[r];
    double* __restrict row = m.reg_xy[r].data();
    for (int k = 0; k < Dims; ++k) row[k] += x[k] * yr;
  }
}

void add_cross_moments_any(int dims, const double* x, const double* y, PoseAccumulator& a) {
  detail::RegressionMoments& m = a.regression();
  for (int k = 0; k < dims; ++k) {
    m.reg_x[k] += x[k];
    m.reg_xx[k] += x[k] * x[k];
  }
  for (int r = 0; r < kRegressionOutputCount; ++r) {
    m.reg_y[r] += y[r];
    const double yr = y[r];
    double* row = m.reg_xy[r].data();
    for (int k = 0; k < dims; ++k) row[k] += x[k] * yr;
  }
}

Nominal pose_nominal(const Model& model, const StudyPose& p) {
  Nominal n;
  const PreparedGeometry<double>& g = model.geometry();
  PoseData<double> d;
  n.status = solve_pose(g, p.boom_cyl_mm, p.bucket_cyl_mm, d);
  if (n.status != PoseStatus::Ok) return n;
  solve_rates(g, p.boom_cyl_mm, p.bucket_cyl_mm, d);
  n.joints = d.joints;
  for (int k = 0; k < kMovingBodyCount; ++k) {
    const double a = body_angle(g, d, kMovingBodies[k]);
    n.rotation_deg[k] = a * kToDeg;
    n.rotation_cos_sin[k] = Vec2(std::cos(a), std::sin(a));
  }
  const CylinderForces<double> f = cylinder_forces(model.machine(), d, model.machine().full_scale_payload_kg);
  n.boom_force_N = f.boom_N;
  n.bucket_force_N = f.bucket_N;
  n.lift_defined = lift_capacity_kg(model, d, n.lift_kg) == StaticsStatus::Ok;
  return n;
}

// Rows of the DLM sensitivity matrix, in random-input dimensions.
struct Sensitivities {
  Eigen::MatrixXd joints;     // 2*kJointCount x dims
  Eigen::MatrixXd rotations;  // kMovingBodyCount x dims, deg/mm
  Eigen::MatrixXd links;      // kBorePairCount x dims
  Eigen::MatrixXd forces;     // lift, boom force, bucket force x dims
};

Sensitivities sensitivities(const Model& model, const Perturbation& pert, const StudyPose& p, bool lift_defined) {
  PoseJacobian jac;
  pose_jacobian(model, model.bores(), p.boom_cyl_mm, p.bucket_cyl_mm, model.machine().full_scale_payload_kg, jac);
  const int dims = pert.dimension_count();
  // Bore coordinate columns to input dimensions (joint model: both bores of a joint add).
  const Eigen::MatrixXd to_dims = pert.layout().selection();
  auto bore_cols = [&](const auto& m) -> Eigen::MatrixXd { return m.leftCols(kBoreParameterCount) * to_dims; };
  Sensitivities s;
  s.joints = bore_cols(jac.joints);
  Eigen::MatrixXd angles = bore_cols(jac.angles);
  s.rotations.resize(kMovingBodyCount, dims);
  for (int k = 0; k < kMovingBodyCount; ++k) s.rotations.row(k) = angles.row(index(kMovingBodies[k])) * kToDeg;
  s.forces.resize(3, dims);
  s.forces.row(0) = lift_defined && jac.statics == StaticsStatus::Ok
                        ? Eigen::RowVectorXd(bore_cols(jac.lift_capacity_kg).row(0))
                        : Eigen::RowVectorXd::Zero(dims);
  s.forces.row(1) = bore_cols(jac.boom_force_N).row(0);
  s.forces.row(2) = bore_cols(jac.bucket_force_N).row(0);
  s.links = bore_cols(link_length_jacobian(model.bores()));
  return s;
}

std::string output_name(int r) {
  if (r < kLiftOutput) return "joint:" + std::string(kJointNames[r / 2]) + (r % 2 == 0 ? ":x" : ":y");
  if (r == kLiftOutput) return "lift_capacity";
  if (r == kBoomForceOutput) return "cylinder_force:boom";
  return "cylinder_force:bucket";
}

Contribution shares_from(std::string output, const Eigen::VectorXd& per_input) {
  Contribution c;
  c.output = std::move(output);
  const double total = per_input.sum();
  c.shares.assign(per_input.size(), 0.0);
  if (total > 0.0 && std::isfinite(total))
    for (int k = 0; k < per_input.size(); ++k) c.shares[k] = per_input[k] / total;
  return c;
}

void fill_dlm(const Perturbation& pert, const Sensitivities& s, const Nominal& nom, PoseResult& r) {
  const int dims = pert.dimension_count();
  Eigen::VectorXd var(dims);
  for (int k = 0; k < pert.input_count(); ++k) var[2 * k] = var[2 * k + 1] = pert.zone(k).variance_per_axis();
  const Eigen::MatrixXd joint_cov = s.joints * var.asDiagonal() * s.joints.transpose();
  for (int j = 0; j < kJointCount; ++j) r.dlm.joint_cov[j] = joint_cov.block<2, 2>(2 * j, 2 * j);
  auto stdev = [&](const Eigen::RowVectorXd& row) { return std::sqrt((row.array().square() * var.transpose().array()).sum()); };
  for (int k = 0; k < kMovingBodyCount; ++k) r.dlm.rotation_std_deg[k] = stdev(s.rotations.row(k));
  for (int k = 0; k < kBorePairCount; ++k) r.dlm.link_length_std_mm[k] = stdev(s.links.row(k));
  r.dlm.lift_capacity_std_kg = nom.lift_defined ? stdev(s.forces.row(0)) : 0.0;
  r.dlm.boom_force_std_N = stdev(s.forces.row(1));
  r.dlm.bucket_force_std_N = stdev(s.forces.row(2));

  auto contribution = [&](std::string out, const Eigen::RowVectorXd& row) {
    Eigen::VectorXd per_input(pert.input_count());
    for (int k = 0; k < pert.input_count(); ++k)
      per_input[k] = row[2 * k] * row[2 * k] * var[2 * k] + row[2 * k + 1] * row[2 * k + 1] * var[2 * k + 1];
    r.contributions.push_back(shares_from(std::move(out), per_input));
  };
  for (int row = 0; row < 2 * kJointCount; ++row) contribution(output_name(row), s.joints.row(row));
  if (nom.lift_defined) contribution(output_name(kLiftOutput), s.forces.row(0));
  contribution(output_name(kBoomForceOutput), s.forces.row(1));
  contribution(output_name(kBucketForceOutput), s.forces.row(2));
}

void append_number(std::string& s, double v) { append_exact_text(s, v); }

std::string csv_header() {
  std::string h = "sample,pose,boom_cyl_mm,bucket_cyl_mm,assembled";
  for (int j = 0; j < kJointCount; ++j) {
    h += ",";
    h += kJointNames[j];
    h += "_dx_mm,";
    h += kJointNames[j];
    h += "_dy_mm";
  }
  h += ",lift_capacity_kg,boom_force_N,bucket_force_N";
  for (const BorePair& p : bore_pairs()) {
    h += ',';
    h += bore_pair_name(p);
    h += "_mm";
  }
  h += "\n";
  return h;
}

void append_csv_row(std::string& s, std::int64_t sample, int pose, const StudyPose& p, bool assembled,
                    const SampleOutputs& o, const std::array<double, kBorePairCount>& links) {
  append_number(s, double(sample));
  s += ',';
  append_number(s, pose + 1);  // poses are numbered from 1 everywhere
  s += ',';
  append_number(s, p.boom_cyl_mm);
  s += ',';
  append_number(s, p.bucket_cyl_mm);
  s += assembled ? ",1" : ",0";
  for (int j = 0; j < kJointCount; ++j)
    for (int a = 0; a < 2; ++a) {
      s += ',';
      if (assembled) append_number(s, o.dev[j][a]);
    }
  s += ',';
  if (assembled && o.lift_ok) append_number(s, o.lift_kg);
  s += ',';
  if (assembled) append_number(s, o.boom_force_N);
  s += ',';
  if (assembled) append_number(s, o.bucket_force_N);
  for (int k = 0; k < kBorePairCount; ++k) {
    s += ',';
    append_number(s, links[k]);
  }
  s += '\n';
}

// Fills the sampled statistics of one pose from its merged accumulator.
void finish_pose(const PoseAccumulator& a, const Nominal& nom, const std::array<double, kBorePairCount>& nominal_links,
                 PoseResult& r) {
  r.assembled = a.assembled;
  const std::int64_t n = a.assembled;
  for (int j = 0; j < kJointCount; ++j) {
    JointStats& js = r.joints[j];
    const detail::PowerSums px = a.scalars.get(detail::kJointScalar + 2 * j);
    const detail::PowerSums py = a.scalars.get(detail::kJointScalar + 2 * j + 1);
    const detail::MomentEstimate ex = estimate(px, n), ey = estimate(py, n);
    js.nominal = nom.joints[j];
    js.mean = nom.joints[j] + Vec2(ex.mean, ey.mean);
    js.std = Vec2(ex.std, ey.std);
    js.se_mean = Vec2(ex.se_mean, ey.se_mean);
    js.se_std = Vec2(ex.se_std, ey.se_std);
    js.cov(0, 0) = ex.std * ex.std;
    js.cov(1, 1) = ey.std * ey.std;
    const double cxy = n > 1 ? (a.joint_xy[j] - double(n) * ex.mean * ey.mean) / double(n - 1) : 0.0;
    js.cov(0, 1) = js.cov(1, 0) = cxy;
    js.max_dev = n > 0 ? Vec2(std::max(-px.lo, px.hi), std::max(-py.lo, py.hi))
                       : Vec2::Zero();
  }
  auto scalar = [&](const detail::PowerSums& p, std::int64_t count, double nominal) {
    ScalarStats s;
    const detail::MomentEstimate e = estimate(p, count);
    s.nominal = nominal;
    s.count = count;
    s.mean = nominal + e.mean;
    s.std = e.std;
    s.se_mean = e.se_mean;
    s.se_std = e.se_std;
    s.min = count > 0 ? nominal + p.lo : nominal;
    s.max = count > 0 ? nominal + p.hi : nominal;
    return s;
  };
  for (int k = 0; k < kMovingBodyCount; ++k)
    r.rotations_deg[k] = scalar(a.scalars.get(detail::kRotationScalar + k), n, nom.rotation_deg[k]);
  for (int k = 0; k < kBorePairCount; ++k)
    r.link_lengths_mm[k] = scalar(a.scalars.get(detail::kLinkScalar + k), n, nominal_links[k]);
  r.boom_force_N = scalar(a.scalars.get(detail::kBoomForceScalar), n, nom.boom_force_N);
  r.bucket_force_N = scalar(a.scalars.get(detail::kBucketForceScalar), n, nom.bucket_force_N);
  r.lift_defined = nom.lift_defined;
  r.lift_capacity_kg = scalar(a.lift, nom.lift_defined ? a.lift_count : 0, nom.lift_kg);
}

void regression_contributions(const PoseAccumulator& a, const Perturbation& pert, bool lift_defined, PoseResult& r) {
  const std::int64_t n = a.regression_count;
  if (n < 3 || !a.moments) return;
  const detail::RegressionMoments& m = *a.moments;
  const double nn = double(n);
  for (int o = 0; o < kRegressionOutputCount; ++o) {
    if (o == kLiftOutput && !lift_defined) continue;
    Eigen::VectorXd per_input = Eigen::VectorXd::Zero(pert.input_count());
    for (int k = 0; k < pert.input_count(); ++k)
      for (int ax = 0; ax < 2; ++ax) {
        const int dim = 2 * k + ax;
        const double mx = m.reg_x[dim] / nn;
        const double vx = (m.reg_xx[dim] - nn * mx * mx) / (nn - 1.0);
        const double cxy = (m.reg_xy[o][dim] - nn * mx * (m.reg_y[o] / nn)) / (nn - 1.0);
        // Independent inputs: the multiple-regression slope is cov/var, and the explained
        // variance of the input is slope^2 var = cov^2 / var.
        if (vx > 0.0) per_input[k] += cxy * cxy / vx;
      }
    r.contributions_regression.push_back(shares_from(output_name(o), per_input));
  }
}

// Replicate spread as the standard error (QMC): sd of the R replicate estimates / sqrt(R).
struct SpreadTracker {
  std::vector<double> values;
  double se() const {
    const double R = double(values.size());
    if (values.size() < 2) return 0.0;
    double m = 0.0;
    for (double v : values) m += v;
    m /= R;
    double ss = 0.0;
    for (double v : values) ss += (v - m) * (v - m);
    return std::sqrt(ss / (R - 1.0) / R);
  }
};

void replicate_standard_errors(const std::vector<PoseAccumulator>& reps, const Nominal& nom,
                               const std::array<double, kBorePairCount>& nominal_links, PoseResult& r) {
  std::vector<PoseResult> per(reps.size());
  for (std::size_t k = 0; k < reps.size(); ++k) {
    per[k].pose = r.pose;
    finish_pose(reps[k], nom, nominal_links, per[k]);
  }
  auto se_of = [&](auto getter) {
    SpreadTracker t;
    for (const PoseResult& p : per) t.values.push_back(getter(p));
    return t.se();
  };
  for (int j = 0; j < kJointCount; ++j)
    for (int ax = 0; ax < 2; ++ax) {
      r.joints[j].se_mean[ax] = se_of([&](const PoseResult& p) { return p.joints[j].mean[ax]; });
      r.joints[j].se_std[ax] = se_of([&](const PoseResult& p) { return p.joints[j].std[ax]; });
    }
  auto scalar_se = [&](ScalarStats& s, auto member) {
    s.se_mean = se_of([&](const PoseResult& p) { return (p.*member).mean; });
    s.se_std = se_of([&](const PoseResult& p) { return (p.*member).std; });
  };
  scalar_se(r.boom_force_N, &PoseResult::boom_force_N);
  scalar_se(r.bucket_force_N, &PoseResult::bucket_force_N);
  scalar_se(r.lift_capacity_kg, &PoseResult::lift_capacity_kg);
  for (int k = 0; k < kMovingBodyCount; ++k) {
    r.rotations_deg[k].se_mean = se_of([&](const PoseResult& p) { return p.rotations_deg[k].mean; });
    r.rotations_deg[k].se_std = se_of([&](const PoseResult& p) { return p.rotations_deg[k].std; });
  }
  for (int k = 0; k < kBorePairCount; ++k) {
    r.link_lengths_mm[k].se_mean = se_of([&](const PoseResult& p) { return p.link_lengths_mm[k].mean; });
    r.link_lengths_mm[k].se_std = se_of([&](const PoseResult& p) { return p.link_lengths_mm[k].std; });
  }
}

Quantile quantile_from(const Histogram& h, std::int64_t count, double probability, double vmin, double vmax) {
  Quantile q;
  q.probability = probability;
  if (count < 1) return q;
  const double n = double(count);
  const double half = 1.959963984540054 * std::sqrt(n * probability * (1.0 - probability));
  q.value = h.value_at(n * probability, vmin, vmax);
  q.ci_low = h.value_at(std::max(0.0, n * probability - half), vmin, vmax);
  q.ci_high = h.value_at(std::min(n, n * probability + half), vmin, vmax);
  return q;
}

std::vector<Chunk> make_chunks(const StudyOptions& o) {
  std::vector<Chunk> chunks;
  const int groups = o.method == Method::Qmc || o.method == Method::LatinHypercube ? o.replicates : 1;
  const int per_group_max = std::max(1, kMaxChunks / groups);
  for (int g = 0; g < groups; ++g) {
    const std::int64_t first = o.samples * g / groups, last = o.samples * (g + 1) / groups;
    const std::int64_t len = last - first;
    const std::int64_t c = std::clamp<std::int64_t>((len + kMinChunkSamples - 1) / kMinChunkSamples, 1, per_group_max);
    for (std::int64_t k = 0; k < c; ++k) {
      Chunk ch;
      ch.replicate = g;
      ch.first = first + len * k / c;
      ch.last = first + len * (k + 1) / c;
      ch.design_offset = ch.first - first;
      chunks.push_back(std::move(ch));
    }
  }
  return chunks;
}

// ---- the sampled study, at its seams: drawing a batch of samples, posing the batch at one
// pose, accumulating its lanes in sample order, merging chunks in index order ----

// Which sample's unit numbers: Philox, the chunk's Sobol replicate or its Latin hypercube.
class UnitSource {
 public:
  UnitSource(const StudyOptions& o, const PhiloxSampler& philox, const std::vector<LatinHypercube>& designs,
             const Chunk& ch, int dims)
      : philox_(philox), designs_(designs), ch_(ch), dims_(dims) {
    if (o.method == Method::Qmc) {
      sobol_.emplace(dims, o.seed, ch.replicate);
      sobol_->start(static_cast<std::uint64_t>(ch.design_offset));
    }
  }
  // Plain Monte Carlo: any sample's numbers straight from Philox, 16 at once.
  bool random_access() const { return !sobol_ && designs_.empty(); }
  void draw16(std::int64_t first, double* unit, int stride) const {
    philox_.fill16(static_cast<std::uint64_t>(first), dims_, unit, stride);
  }
  // The same, number k of lane l at unit[16 k + l].
  void draw16_by_coordinate(std::int64_t first, double* unit) const {
    philox_.fill16_by_coordinate(static_cast<std::uint64_t>(first), dims_, unit);
  }
  // Samples must be drawn in order from ch.first (Sobol is sequential).
  void draw(std::int64_t i, double* unit) {
    if (sobol_) {
      sobol_->next(unit);
    } else if (!designs_.empty()) {
      std::array<double, kMaxDimensionCount> jitter;
      philox_.fill(static_cast<std::uint64_t>(i), dims_, jitter.data());
      designs_[ch_.replicate].fill(ch_.design_offset + (i - ch_.first), jitter.data(), unit);
    } else {
      philox_.fill(static_cast<std::uint64_t>(i), dims_, unit);
    }
  }

 private:
  const PhiloxSampler& philox_;
  const std::vector<LatinHypercube>& designs_;
  const Chunk& ch_;
  int dims_;
  std::optional<SobolSampler> sobol_;
};

// kBatchLanes consecutive samples, drawn and prepared: what every pose of the batch shares.
struct SampleBatch {
  std::int64_t first = 0;
  int lanes = 0;
  detail::GeometryBatch geometry;
  // Deviations, coordinate by coordinate, zero beyond the dimension count.
  std::array<std::array<double, detail::kRegressionStride>, detail::kBatchLanes> x{};
  std::array<std::array<double, kBorePairCount>, detail::kBatchLanes> links;
  std::array<std::array<Vec2, detail::kFrameJointCount>, detail::kBatchLanes> frame_dev;
  // The same, coordinate by coordinate (A.x, A.y, B.x, ...), for the regression outputs.
  alignas(64) double frame_dev_soa[2 * detail::kFrameJointCount][detail::kBatchLanes];
  // The pose-invariant scalars (links, frame joints) of each lane, in a whole scalar row.
  std::array<std::array<double, detail::kScalarCount>, detail::kBatchLanes> v;
  // draw_batch's unit and normal numbers (kept here, cleared once per chunk, not once per batch).
  alignas(64) double unit_numbers[detail::kBatchLanes * detail::kRegressionStride] = {};
  alignas(64) double normal_numbers[detail::kBatchLanes * detail::kRegressionStride];
};

struct SampledRun {
  const Model& model;
  const Perturbation& pert;
  const std::vector<StudyPose>& poses;
  const std::vector<Nominal>& nominal;
  const std::array<double, kBorePairCount>& nominal_links;
  const StudyOptions& options;
  const Progress& progress;
  int threads;

  std::vector<std::pair<double, double>> ranges;      // per pose: the lift histogram's range
  std::vector<detail::PoseConstants> constants;       // per pose
  detail::PrepareConstants prepare_constants;
  std::vector<std::vector<PlotRow>> plot_rows;        // per pose; empty unless the pose keeps plot samples
  std::vector<LatinHypercube> designs;
  // Every zone an untruncated normal (the default): a deviation is sigma times the normal
  // quantile, so draw_batch can stay coordinate by coordinate (its fast path).
  bool plain_normal = false;

  void execute(StudyResult& result);

 private:
  void draw_batch(UnitSource& source, std::int64_t first, int lanes, SampleBatch& b) const;
  void draw_batch_by_coordinate(UnitSource& source, std::int64_t first, int lanes, SampleBatch& b) const;
  // Both vectorised draws' last step, from the bores of lanes [0, lanes) on: prepare<double> and
  // link_lengths in SIMD lanes, and each lane's links, frame deviations and invariant scalars.
  void prepare_bores_simd(detail::BoreBatch& bb, int lanes, SampleBatch& b) const;
  void run_chunk(Chunk& ch, int p0, int p1, std::vector<PoseAccumulator>& acc, std::vector<Histogram>& hist,
                 std::atomic<std::int64_t>& done, std::mutex& progress_mutex, std::int64_t total);
};

void SampledRun::draw_batch(UnitSource& source, std::int64_t first, int lanes, SampleBatch& b) const {
  const PreparedGeometry<double>& nominal_g = model.geometry();
  // Every lane's unit numbers first, lane after lane with no gap (lane l's at l * dims), so that
  // the vectorised path maps them all through the normal quantile in SIMD lanes (the scalar
  // function's bits) without evaluating any padding.
  const int dims = pert.dimension_count();
  double* const unit_numbers = b.unit_numbers;
  double* const normal_numbers = b.normal_numbers;
  auto unit_of = [&](int l) { return unit_numbers + l * dims; };
  auto normal_of = [&](int l) { return normal_numbers + l * dims; };
  if (options.vectorised && plain_normal && source.random_access()) {
    draw_batch_by_coordinate(source, first, lanes, b);
    return;
  }
  if (options.vectorised && source.random_access())
    source.draw16(first, unit_numbers, dims);  // lanes from `lanes` on are not read
  else
    for (int l = 0; l < lanes; ++l) source.draw(first + l, unit_of(l));
  if (options.vectorised)
    standard_normal_quantiles(unit_numbers, static_cast<std::size_t>(lanes) * static_cast<std::size_t>(dims),
                              normal_numbers);
  std::array<Vec2, kMaxInputCount> dev_in{};
  BoreArray<double> bores;
  b.first = first;
  b.lanes = lanes;
  if (options.vectorised) {
    // The bores lane by lane, then prepare<double> and link_lengths in SIMD lanes (their bits).
    alignas(64) detail::BoreBatch bb;
    for (int l = 0; l < lanes; ++l) {
      pert.deviations(unit_of(l), normal_of(l), dev_in.data());
      std::array<double, detail::kRegressionStride>& x = b.x[l];
      for (int k = 0; k < pert.input_count(); ++k) {
        x[2 * k] = dev_in[k].x();
        x[2 * k + 1] = dev_in[k].y();
      }
      for (int bo = 0; bo < kBoreCount; ++bo) {
        const Vec2& nominal_bore = model.bores()[bo];
        const Vec2& dv = dev_in[pert.input_of_bore(bo)];
        bb.x[bo][l] = nominal_bore.x() + dv.x();
        bb.y[bo][l] = nominal_bore.y() + dv.y();
      }
    }
    prepare_bores_simd(bb, lanes, b);
    return;
  }
  for (int l = 0; l < lanes; ++l) {
    if (options.vectorised)
      pert.deviations(unit_of(l), normal_of(l), dev_in.data());
    else
      pert.deviations(unit_of(l), dev_in.data());
    std::array<double, detail::kRegressionStride>& x = b.x[l];
    for (int k = 0; k < pert.input_count(); ++k) {
      x[2 * k] = dev_in[k].x();
      x[2 * k + 1] = dev_in[k].y();
    }
    for (int bo = 0; bo < kBoreCount; ++bo) bores[bo] = model.bores()[bo] + dev_in[pert.input_of_bore(bo)];
    PreparedGeometry<double>& g = b.geometry.lane[l];
    g = prepare<double>(bores, model.machine(), model.branches());
    b.links[l] = link_lengths(bores);
    std::array<double, detail::kScalarCount>& v = b.v[l];
    for (int k = 0; k < kBorePairCount; ++k) v[detail::kLinkScalar + k] = b.links[l][k] - nominal_links[k];
    // A, B, C are frame bores: posing copies them, so their deviation is the same at every pose.
    b.frame_dev[l][0] = g.frame_A - nominal_g.frame_A;
    b.frame_dev[l][1] = g.frame_B - nominal_g.frame_B;
    b.frame_dev[l][2] = g.frame_C - nominal_g.frame_C;
    for (int j = 0; j < detail::kFrameJointCount; ++j) {
      v[detail::kJointScalar + 2 * j] = b.frame_dev_soa[2 * j][l] = b.frame_dev[l][j].x();
      v[detail::kJointScalar + 2 * j + 1] = b.frame_dev_soa[2 * j + 1][l] = b.frame_dev[l][j].y();
    }
    b.geometry.store(l);
  }
  // Unused lanes pose a copy of the last sample, so that every lane computes finite values.
  for (int l = lanes; l < detail::kBatchLanes; ++l) {
    for (int r = 0; r < 2 * detail::kFrameJointCount; ++r) b.frame_dev_soa[r][l] = 0.0;
    b.geometry.lane[l] = b.geometry.lane[lanes - 1];
    b.geometry.store(l);
  }
}

void SampledRun::draw_batch_by_coordinate(UnitSource& source, std::int64_t first, int lanes, SampleBatch& b) const {
  // draw_batch's vectorised path for untruncated normal zones, without the two transpositions
  // (Philox's lanes into samples, samples back into coordinates): unit and normal numbers stay
  // coordinate by coordinate (number k of lane l at 16 k + l), the deviations are sigma times
  // the quantile, the bores nominal plus the deviation: the same operations on the same numbers,
  // so the same bits. The regression's rows (b.x, sample by sample) are filled only for a batch
  // that has samples below --regression-samples, the only ones that read them.
  constexpr int L = detail::kBatchLanes;
  const int dims = pert.dimension_count();
  double* const unit_numbers = b.unit_numbers;
  double* const normal_numbers = b.normal_numbers;
  source.draw16_by_coordinate(first, unit_numbers);
  // All 16 lanes (beyond `lanes`, Philox's numbers of the samples after the chunk: valid, unread).
  standard_normal_quantiles(unit_numbers, static_cast<std::size_t>(dims) * L, normal_numbers);
  b.first = first;
  b.lanes = lanes;
  alignas(64) double dev[kMaxDimensionCount][L];
  for (int k = 0; k < pert.input_count(); ++k) {
    const double sigma = pert.zone(k).sigma_mm;
    for (int c = 2 * k; c < 2 * k + 2; ++c)
      for (int l = 0; l < L; ++l) dev[c][l] = sigma * normal_numbers[c * L + l];
  }
  if (first < options.regression_samples)
    for (int l = 0; l < lanes; ++l)
      for (int c = 0; c < dims; ++c) b.x[l][c] = dev[c][l];
  alignas(64) detail::BoreBatch bb;
  for (int bo = 0; bo < kBoreCount; ++bo) {
    const Vec2& nominal_bore = model.bores()[bo];
    const int in = pert.input_of_bore(bo);
    const double nx = nominal_bore.x(), ny = nominal_bore.y();
    for (int l = 0; l < L; ++l) {
      bb.x[bo][l] = nx + dev[2 * in][l];
      bb.y[bo][l] = ny + dev[2 * in + 1][l];
    }
  }
  prepare_bores_simd(bb, lanes, b);
}

void SampledRun::prepare_bores_simd(detail::BoreBatch& bb, int lanes, SampleBatch& b) const {
  constexpr int L = detail::kBatchLanes;
  const PreparedGeometry<double>& nominal_g = model.geometry();
  // Unused lanes pose a copy of the last sample, so that every lane computes finite values.
  for (int l = lanes; l < L; ++l)
    for (int bo = 0; bo < kBoreCount; ++bo) {
      bb.x[bo][l] = bb.x[bo][lanes - 1];
      bb.y[bo][l] = bb.y[bo][lanes - 1];
    }
  alignas(64) double links[kBorePairCount][L];
  detail::prepare_batch_simd(bb, prepare_constants, b.geometry, links);
  const Bore frame[detail::kFrameJointCount] = {Bore::FrameA, Bore::FrameB, Bore::FrameC};
  const Vec2 nominal_frame[detail::kFrameJointCount] = {nominal_g.frame_A, nominal_g.frame_B, nominal_g.frame_C};
  for (int l = 0; l < L; ++l) {
    const bool used = l < lanes;
    for (int j = 0; j < detail::kFrameJointCount; ++j) {
      const Vec2 d(bb.x[index(frame[j])][l] - nominal_frame[j].x(), bb.y[index(frame[j])][l] - nominal_frame[j].y());
      b.frame_dev_soa[2 * j][l] = used ? d.x() : 0.0;
      b.frame_dev_soa[2 * j + 1][l] = used ? d.y() : 0.0;
      if (!used) continue;
      b.frame_dev[l][j] = d;
      b.v[l][detail::kJointScalar + 2 * j] = d.x();
      b.v[l][detail::kJointScalar + 2 * j + 1] = d.y();
    }
    if (!used) continue;
    for (int k = 0; k < kBorePairCount; ++k) {
      b.links[l][k] = links[k][l];
      b.v[l][detail::kLinkScalar + k] = links[k][l] - nominal_links[k];
    }
  }
}

void SampledRun::run_chunk(Chunk& ch, int p0, int p1, std::vector<PoseAccumulator>& acc, std::vector<Histogram>& hist,
                           std::atomic<std::int64_t>& done, std::mutex& progress_mutex, std::int64_t total) {
  const int dims = pert.dimension_count();
  const std::int64_t K = std::min<std::int64_t>(options.plot_samples, options.samples);
  PhiloxSampler philox(options.seed);
  UnitSource units(options, philox, designs, ch, dims);
  SampleBatch b;
  detail::BatchOutputs out;
  detail::LaneOutputs lout;
  detail::BatchRegression reg;
  reg.x = &b.x;
  reg.frame_dev = b.frame_dev_soa;
  reg.out = &out;
  reg.y = &lout;
  // The pose-dependent statistics of each pose of the block, lane-wise (detail::LaneBank).
  std::vector<detail::LaneBank> banks(static_cast<std::size_t>(p1 - p0));
  // The pose-invariant scalars of every earlier batch, and which poses have had a sample
  // that did not assemble (from then on such a pose sums those scalars itself).
  detail::ScalarBank shared;
  std::array<double, detail::kFrameJointCount> shared_xy{};
  std::vector<std::uint8_t> diverged(static_cast<std::size_t>(p1 - p0), 0);
  // The regression's pose-invariant sums (detail::copy_shared_regression) of the chunk's regressed
  // samples, summed once for every pose that has regressed all of them so far; a pose that skips
  // one (a sample that does not assemble or has no lift capacity there) takes a copy of these
  // sums at that batch and from then on sums every row itself (vectorised path only).
  std::unique_ptr<detail::RegressionMoments> shared_reg;
  std::vector<std::uint8_t> reg_diverged(static_cast<std::size_t>(p1 - p0), 0);
  detail::BatchRegression shared_in = reg;
  for (int l = 0; l < detail::kBatchLanes; ++l) shared_in.lane[l] = static_cast<std::uint8_t>(l);
  std::array<std::string, detail::kBatchLanes> csv_rows;
  std::int64_t since_progress = 0;
  // One lane's outputs whole, for the plot rows and the sample dump.
  auto lane_outputs = [&](int l) {
    SampleOutputs o;
    for (int j = 0; j < detail::kFrameJointCount; ++j) o.dev[j] = b.frame_dev[l][j];
    if (out.assembled[l] == 0) return o;
    for (int j = detail::kFrameJointCount; j < kJointCount; ++j) o.dev[j] = Vec2(out.dev[2 * j][l], out.dev[2 * j + 1][l]);
    for (int k = 0; k < kMovingBodyCount; ++k) o.rotation_dev_deg[k] = out.rotation_deg[k][l];
    o.boom_force_N = out.boom_force_N[l];
    o.bucket_force_N = out.bucket_force_N[l];
    o.lift_ok = out.lift_ok[l] != 0;
    if (o.lift_ok) o.lift_kg = out.lift_kg[l];
    return o;
  };
  // The scalar reference's cross moments of lane l.
  auto add_regression_scalar = [&](int l, PoseAccumulator& a) {
    std::array<double, kRegressionOutputCount> y;
    for (int r = 0; r < kRegressionOutputCount; ++r) y[r] = reg.output(r, l);
    if (dims == kMaxDimensionCount)
      add_cross_moments<kMaxDimensionCount>(b.x[l].data(), y.data(), a);
    else if (dims == 2 * kJointCount)
      add_cross_moments<2 * kJointCount>(b.x[l].data(), y.data(), a);
    else
      add_cross_moments_any(dims, b.x[l].data(), y.data(), a);
  };
  auto out_all = [](const std::uint8_t (&flags)[detail::kBatchLanes]) {
    std::uint8_t all = 1;
    for (int l = 0; l < detail::kBatchLanes; ++l) all &= flags[l];
    return all != 0;
  };
  for (std::int64_t first = ch.first; first < ch.last; first += detail::kBatchLanes) {
    const int lanes = static_cast<int>(std::min<std::int64_t>(detail::kBatchLanes, ch.last - first));
    const bool all_lanes = lanes == detail::kBatchLanes;
    draw_batch(units, first, lanes, b);
    const bool plotted = first < K;
    // The lanes the regression may take (i < --regression-samples): lanes [0, eligible).
    const int eligible = static_cast<int>(std::clamp<std::int64_t>(options.regression_samples - first, 0, lanes));
    bool any_shared = false;
    for (int p = p0; p < p1; ++p) {
      const Nominal& nom = nominal[p];
      if (nom.status != PoseStatus::Ok) continue;
      const detail::PoseConstants& pc = constants[p];
      PoseAccumulator& a = acc[p - p0];
      detail::LaneBank& bank = banks[static_cast<std::size_t>(p - p0)];
      if (options.vectorised) {
        detail::evaluate_batch_simd(b.geometry, pc, out);
        detail::accumulate_lanes_simd(out, pc, lanes, bank, lout);
      } else {
        detail::evaluate_batch_scalar(b.geometry, pc, lanes, out);
        detail::accumulate_lanes_scalar(out, pc, lanes, bank, lout);
      }
      // What stays lane by lane: counts, histogram bins, the regression's lanes, poses where a
      // sample does not assemble.
      reg.lanes = 0;
      Histogram& h = hist[p - p0];
      std::uint64_t* const counts = h.counts.data();
      if (all_lanes && !diverged[p - p0] && out_all(out.assembled) && (!pc.lift_defined || out_all(out.lift_ok))) {
        // The usual batch: every lane assembled (and has a lift capacity where the pose has one).
        a.assembled += lanes;
        if (pc.lift_defined) {
          a.lift_count += lanes;
          // Through int: a bin in [0, bins + 1] converts exactly, in one instruction (double to an
          // unsigned 64-bit integer takes a comparison and a branch on x86).
          for (int l = 0; l < lanes; ++l) ++counts[static_cast<std::size_t>(static_cast<int>(lout.histogram_bin[l]))];
        }
        const int regressed =
            static_cast<int>(std::clamp<std::int64_t>(options.regression_samples - first, 0, lanes));
        a.regression_count += regressed;
        if (options.vectorised) {
          for (int l = 0; l < regressed; ++l) reg.lane[l] = static_cast<std::uint8_t>(l);
          reg.lanes = regressed;
        } else {
          for (int l = 0; l < regressed; ++l) add_regression_scalar(l, a);
        }
      } else
      for (int l = 0; l < lanes; ++l) {
        const std::int64_t i = first + l;
        const bool assembled = out.assembled[l] != 0;
        if (assembled) {
          ++a.assembled;
          const bool lift_ok = out.lift_ok[l] != 0;
          if (diverged[p - p0]) {
            a.scalars.add_range<0, detail::kPoseInvariantScalarCount>(b.v[l]);
            for (int j = 0; j < detail::kFrameJointCount; ++j) a.joint_xy[j] += b.frame_dev[l][j].x() * b.frame_dev[l][j].y();
          }
          if (lift_ok) {
            ++a.lift_count;
            ++counts[static_cast<std::size_t>(static_cast<int>(lout.histogram_bin[l]))];
          }
          if (i < options.regression_samples && (lift_ok || !nom.lift_defined)) {
            ++a.regression_count;
            if (options.vectorised)
              reg.lane[reg.lanes++] = static_cast<std::uint8_t>(l);
            else
              add_regression_scalar(l, a);
          }
        } else if (!diverged[p - p0]) {
          // Every earlier sample of the chunk assembled here: the shared sums and the
          // earlier lanes of this batch are this pose's, added in sample order.
          diverged[p - p0] = 1;
          a.scalars.copy_range<0, detail::kPoseInvariantScalarCount>(shared);
          for (int j = 0; j < detail::kFrameJointCount; ++j) a.joint_xy[j] = shared_xy[j];
          for (int e = 0; e < l; ++e) {
            a.scalars.add_range<0, detail::kPoseInvariantScalarCount>(b.v[e]);
            for (int j = 0; j < detail::kFrameJointCount; ++j) a.joint_xy[j] += b.frame_dev[e][j].x() * b.frame_dev[e][j].y();
          }
        }
      }
      // The regression cross moments, element by element in lane (sample) order, as the scalar
      // path adds them.
      if (options.vectorised && eligible > 0) {
        std::uint8_t& own = reg_diverged[static_cast<std::size_t>(p - p0)];
        if (!own && reg.lanes != eligible) {
          own = 1;
          if (shared_reg) detail::copy_shared_regression(*shared_reg, a.regression());
        }
        if (own) {
          if (reg.lanes > 0) detail::accumulate_regression_simd(reg, dims, a.regression(), 0, kRegressionOutputCount, true);
        } else {
          any_shared = true;
          detail::accumulate_regression_simd(reg, dims, a.regression(), detail::kSharedRegressionRows,
                                             kRegressionOutputCount, false);
        }
      }
      if ((plotted && !plot_rows[p].empty()) || options.keep_samples)
        for (int l = 0; l < lanes; ++l) {
          const std::int64_t i = first + l;
          const SampleOutputs o = lane_outputs(l);
          if (i < K && !plot_rows[p].empty()) {
            PlotRow& row = plot_rows[p][static_cast<std::size_t>(i)];
            row.assembled = out.assembled[l] != 0;
            row.out = o;
            row.link = b.links[l];
          }
          if (options.keep_samples) append_csv_row(csv_rows[l], i, p, poses[p], out.assembled[l] != 0, o, b.links[l]);
        }
    }
    if (any_shared) {
      if (!shared_reg) shared_reg = std::make_unique<detail::RegressionMoments>();
      shared_in.lanes = eligible;
      detail::accumulate_regression_simd(shared_in, dims, *shared_reg, 0, detail::kSharedRegressionRows, true);
    }
    if (options.vectorised)
      detail::add_invariant_scalars_simd(b.v, lanes, shared);
    else
      for (int l = 0; l < lanes; ++l) shared.add_range<0, detail::kPoseInvariantScalarCount>(b.v[l]);
    for (int l = 0; l < lanes; ++l)
      for (int j = 0; j < detail::kFrameJointCount; ++j) shared_xy[j] += b.frame_dev[l][j].x() * b.frame_dev[l][j].y();
    if (options.keep_samples)
      for (int l = 0; l < lanes; ++l) {
        ch.csv += csv_rows[l];
        csv_rows[l].clear();
      }
    since_progress += lanes;
    if (since_progress >= kProgressStride) {
      const std::int64_t now = done.fetch_add(since_progress) + since_progress;
      since_progress = 0;
      if (progress && progress_mutex.try_lock()) {
        progress(now / (total / options.samples), options.samples);  // total = samples x pose blocks
        progress_mutex.unlock();
      }
    }
  }
  done.fetch_add(since_progress);
  for (int p = p0; p < p1; ++p) {
    if (nominal[p].status != PoseStatus::Ok) continue;
    banks[static_cast<std::size_t>(p - p0)].reduce_into(acc[p - p0]);
    if (options.vectorised && !reg_diverged[static_cast<std::size_t>(p - p0)] && acc[p - p0].moments)
      detail::copy_shared_regression(*shared_reg, *acc[p - p0].moments);
    if (diverged[p - p0]) continue;
    acc[p - p0].scalars.copy_range<0, detail::kPoseInvariantScalarCount>(shared);
    for (int j = 0; j < detail::kFrameJointCount; ++j) acc[p - p0].joint_xy[j] = shared_xy[j];
  }
}

void SampledRun::execute(StudyResult& result) {
  const int P = static_cast<int>(poses.size());
  const std::int64_t N = options.samples;
  const int dims = pert.dimension_count();
  const Machine& machine = model.machine();
  // Histogram ranges come from the linearised spread: +/-12 sigma holds every quantile we
  // report; anything beyond is still counted (overflow bins) and bounded by min/max.
  ranges.assign(poses.size(), {0.0, 1.0});
  plain_normal = dims <= 32;
  for (int k = 0; k < pert.input_count(); ++k)
    plain_normal = plain_normal && pert.zone(k).distribution == ToleranceDistribution::Normal && !pert.zone(k).truncated;
  for (int k = 0; k < kMovingBodyCount; ++k) prepare_constants.cg[k] = machine.bodies[index(kMovingBodies[k])].cg;
  prepare_constants.payload_cg = machine.payload_cg;
  constants.resize(poses.size());
  for (int p = 0; p < P; ++p) {
    const double c = nominal[p].lift_kg;
    double half = 12.0 * result.poses[p].dlm.lift_capacity_std_kg;
    if (!(half > 0.0) || !std::isfinite(half)) half = std::max(1e-6 * std::abs(c), 1e-6);
    ranges[p] = {c - half, c + half};
    detail::PoseConstants& pc = constants[p];
    pc.boom_cyl_mm = poses[p].boom_cyl_mm;
    pc.bucket_cyl_mm = poses[p].bucket_cyl_mm;
    pc.boom_cyl_mm2 = pc.boom_cyl_mm * pc.boom_cyl_mm;
    pc.bucket_cyl_mm2 = pc.bucket_cyl_mm * pc.bucket_cyl_mm;
    pc.branches = model.branches();
    pc.nominal_joints = nominal[p].joints;
    pc.nominal_cos_sin = nominal[p].rotation_cos_sin;
    for (int k = 0; k < kMovingBodyCount; ++k) pc.mass_kg[k] = machine.bodies[index(kMovingBodies[k])].mass_kg;
    pc.payload_kg = machine.full_scale_payload_kg;
    pc.boom_max_force_N = model.boom_max_force_N();
    pc.lift_defined = nominal[p].lift_defined;
    pc.nominal_boom_force_N = nominal[p].boom_force_N;
    pc.nominal_bucket_force_N = nominal[p].bucket_force_N;
    pc.nominal_lift_kg = nominal[p].lift_kg;
    pc.histogram_lo = ranges[p].first;
    pc.histogram_hi = ranges[p].second;
    pc.histogram_bins = options.histogram_bins;
  }
  // Plot samples only where a report draws them: the first pose that assembles (the
  // report's detailed pose), or every pose when asked.
  const std::int64_t K = std::min<std::int64_t>(options.plot_samples, N);
  plot_rows.assign(poses.size(), {});
  if (K > 0)
    for (int p = 0; p < P; ++p) {
      if (nominal[p].status != PoseStatus::Ok) continue;
      plot_rows[p].resize(static_cast<std::size_t>(K));
      if (options.plot_poses == PlotPoses::First) break;
    }
  if (options.method == Method::LatinHypercube)
    for (int g = 0; g < options.replicates; ++g)
      designs.emplace_back(dims, N * (g + 1) / options.replicates - N * g / options.replicates, options.seed, g);

  std::vector<Chunk> chunks = make_chunks(options);
  const bool replicated = options.method == Method::Qmc || options.method == Method::LatinHypercube;
  const int R = replicated ? options.replicates : 0;
  // Poses in blocks, so that the accumulators (chunks x block) and histograms (threads x
  // block) stay bounded whatever the grid; every block draws the same samples again. The
  // dump writes each sample's poses together, so it takes all poses at once.
  const int block = options.keep_samples ? std::max(P, 1) : std::min(P, kPoseBlock);
  const int blocks = (P + block - 1) / block;
  const std::int64_t total = N * blocks;
  std::atomic<std::int64_t> done{0};
  std::mutex progress_mutex;

  // More threads than cores is allowed (and gives the same result); TBB caps workers
  // at the core count unless told otherwise.
  tbb::global_control allow(tbb::global_control::max_allowed_parallelism,
                            std::max<std::size_t>(static_cast<std::size_t>(threads),
                                                  tbb::global_control::active_value(
                                                      tbb::global_control::max_allowed_parallelism)));
  tbb::task_arena arena(threads);
  // The threads share a block's samples in chunks of at least kMinChunkSamples; with fewer
  // chunks than threads (a study of few samples over many poses) the blocks run side by side
  // instead, each on one thread, so that both cores work. Every pose's sums are the same
  // either way: its chunks are merged in chunk order below, whichever thread ran them.
  const bool blocks_side_by_side = blocks > 1 && chunks.size() < static_cast<std::size_t>(threads);
  auto run_block = [&](const int p0, const bool chunks_on_threads) {
    const int p1 = std::min(P, p0 + block);
    const int B = p1 - p0;
    std::vector<std::vector<PoseAccumulator>> acc(chunks.size());
    for (std::vector<PoseAccumulator>& a : acc) a.resize(static_cast<std::size_t>(B));
    struct ThreadHistograms {
      std::vector<Histogram> h;
    };
    tbb::enumerable_thread_specific<ThreadHistograms> histograms([&] {
      ThreadHistograms t;
      t.h.resize(static_cast<std::size_t>(B));
      for (int p = p0; p < p1; ++p) t.h[p - p0].reset(ranges[p].first, ranges[p].second, options.histogram_bins);
      return t;
    });
    if (chunks_on_threads)
      arena.execute([&] {
        tbb::parallel_for(
            tbb::blocked_range<std::size_t>(0, chunks.size(), 1),
            [&](const tbb::blocked_range<std::size_t>& range) {
              for (std::size_t c = range.begin(); c != range.end(); ++c)
                run_chunk(chunks[c], p0, p1, acc[c], histograms.local().h, done, progress_mutex, total);
            },
            tbb::simple_partitioner());
      });
    else
      for (std::size_t c = 0; c < chunks.size(); ++c)
        run_chunk(chunks[c], p0, p1, acc[c], histograms.local().h, done, progress_mutex, total);

    // Fixed-order merge: chunk order depends only on the sample count.
    for (int p = p0; p < p1; ++p) {
      PoseResult& r = result.poses[p];
      if (r.nominal_status != PoseStatus::Ok) continue;
      PoseAccumulator sum;
      std::vector<PoseAccumulator> reps(static_cast<std::size_t>(R));
      for (std::size_t c = 0; c < chunks.size(); ++c) {
        sum.merge(acc[c][p - p0]);
        if (R > 0) reps[chunks[c].replicate].merge(acc[c][p - p0]);
      }
      Histogram hist;
      hist.reset(ranges[p].first, ranges[p].second, options.histogram_bins);
      for (const ThreadHistograms& t : histograms) hist.merge(t.h[p - p0]);
      finish_pose(sum, nominal[p], nominal_links, r);
      if (R > 0) replicate_standard_errors(reps, nominal[p], nominal_links, r);
      regression_contributions(sum, pert, nominal[p].lift_defined, r);
      if (r.lift_defined) {
        r.q00135 = quantile_from(hist, r.lift_capacity_kg.count, 0.00135, r.lift_capacity_kg.min, r.lift_capacity_kg.max);
        r.q99865 = quantile_from(hist, r.lift_capacity_kg.count, 0.99865, r.lift_capacity_kg.min, r.lift_capacity_kg.max);
      }
      PlotSamples& ps = r.plot;
      ps.kept = !plot_rows[p].empty();
      for (const PlotRow& row : plot_rows[p]) {
        if (!row.assembled) continue;
        ++ps.count;
        for (int j = 0; j < kJointCount; ++j) {
          ps.dx[j].push_back(row.out.dev[j].x());
          ps.dy[j].push_back(row.out.dev[j].y());
        }
        if (row.out.lift_ok) ps.lift_capacity_kg.push_back(row.out.lift_kg);
        ps.boom_force_N.push_back(row.out.boom_force_N);
        ps.bucket_force_N.push_back(row.out.bucket_force_N);
        for (int k = 0; k < kBorePairCount; ++k) ps.link_length_mm[k].push_back(row.link[k]);
      }
      std::vector<PlotRow>().swap(plot_rows[p]);
    }
  };
  if (blocks_side_by_side)
    arena.execute([&] {
      tbb::parallel_for(
          tbb::blocked_range<int>(0, blocks, 1),
          [&](const tbb::blocked_range<int>& range) {
            for (int b = range.begin(); b != range.end(); ++b) run_block(b * block, false);
          },
          tbb::simple_partitioner());
    });
  else
    for (int p0 = 0; p0 < P; p0 += block) run_block(p0, true);
  for (int p = 0; p < P; ++p)
    if (result.poses[p].nominal_status == PoseStatus::Ok)
      result.summary.min_assembled_fraction =
          std::min(result.summary.min_assembled_fraction, result.poses[p].assembled_fraction());
  if (progress) progress(N, N);
  if (options.keep_samples) {
    result.samples_csv = csv_header();
    for (const Chunk& ch : chunks) result.samples_csv += ch.csv;
  }
}

}  // namespace

StudyResult run_study(const Model& model, const ToleranceSpec& tolerance, const std::vector<StudyPose>& poses,
                      const StudyOptions& options, const Progress& progress) {
  options.validate();
  const auto t0 = std::chrono::steady_clock::now();
  const Perturbation pert = Perturbation::create(tolerance, options.truncated);
  StudyResult result{model.machine().name, options, tolerance, pert, {}, {}, {},
                     model.machine().full_scale_payload_kg,
                     model.boom_cylinder().count * model.boom_cylinder().head_area_mm2(),
                     model.bucket_cylinder().count * model.bucket_cylinder().head_area_mm2()};
  const int P = static_cast<int>(poses.size());
  const bool sampled = options.method != Method::Dlm;
  const std::int64_t N = sampled ? options.samples : 0;
  const std::array<double, kBorePairCount> nominal_links = link_lengths(model.bores());

  std::vector<Nominal> nominal(poses.size());
  result.poses.resize(poses.size());
  for (int p = 0; p < P; ++p) {
    PoseResult& r = result.poses[p];
    r.pose = poses[p];
    nominal[p] = pose_nominal(model, poses[p]);
    r.nominal_status = nominal[p].status;
    if (r.nominal_status != PoseStatus::Ok) continue;
    r.samples = N;
    fill_dlm(pert, sensitivities(model, pert, poses[p], nominal[p].lift_defined), nominal[p], r);
    if (!sampled) {
      // The linearised result in the sampled layout: mean = nominal, spread from S Sigma S^T.
      for (int j = 0; j < kJointCount; ++j) {
        r.joints[j].nominal = r.joints[j].mean = nominal[p].joints[j];
        r.joints[j].cov = r.dlm.joint_cov[j];
        r.joints[j].std = r.dlm.joint_cov[j].diagonal().cwiseMax(0.0).cwiseSqrt();
      }
      auto lin = [](double nominal_value, double sd) {
        ScalarStats s;
        s.nominal = s.mean = s.min = s.max = nominal_value;
        s.std = sd;
        return s;
      };
      for (int k = 0; k < kMovingBodyCount; ++k)
        r.rotations_deg[k] = lin(nominal[p].rotation_deg[k], r.dlm.rotation_std_deg[k]);
      for (int k = 0; k < kBorePairCount; ++k) r.link_lengths_mm[k] = lin(nominal_links[k], r.dlm.link_length_std_mm[k]);
      r.boom_force_N = lin(nominal[p].boom_force_N, r.dlm.boom_force_std_N);
      r.bucket_force_N = lin(nominal[p].bucket_force_N, r.dlm.bucket_force_std_N);
      r.lift_defined = nominal[p].lift_defined;
      r.lift_capacity_kg = lin(nominal[p].lift_kg, r.dlm.lift_capacity_std_kg);
      // 0.135% and 99.865% of a normal are -3 and +3 sigma.
      const double sd = r.dlm.lift_capacity_std_kg;
      r.q00135 = {0.00135, nominal[p].lift_kg - 3.0 * sd, nominal[p].lift_kg - 3.0 * sd, nominal[p].lift_kg - 3.0 * sd};
      r.q99865 = {0.99865, nominal[p].lift_kg + 3.0 * sd, nominal[p].lift_kg + 3.0 * sd, nominal[p].lift_kg + 3.0 * sd};
    }
  }

  const int threads = options.threads > 0 ? options.threads : tbb::info::default_concurrency();
  result.summary.method = options.method;
  result.summary.model = tolerance.model;
  result.summary.samples = N;
  result.summary.poses = P;
  result.summary.threads = threads;

  if (sampled && P > 0) {
    SampledRun run{model, pert, poses, nominal, nominal_links, options, progress, threads, {}, {}, {}, {}, {}};
    run.execute(result);
  }
  result.summary.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

double StudySummary::sample_poses_per_second() const {
  return wall_seconds > 0.0 ? double(samples) * double(poses) / wall_seconds : 0.0;
}

std::string StudySummary::BriefReport() const {
  std::ostringstream os;
  os << "zbar study: method " << name(method) << ", model " << ToString(model)
     << ", " << samples << " samples x " << poses << " poses in " << wall_seconds << " s on " << threads
     << " threads, least assembled fraction " << min_assembled_fraction;
  return os.str();
}

std::string StudySummary::FullReport() const {
  std::ostringstream os;
  os << BriefReport() << "\n";
  os << "  method                 " << name(method) << "\n";
  os << "  tolerance model        " << (model == ToleranceModel::Bore ? "bore (14 independent bores)" : "joint (9 shared joints)")
     << "\n";
  os << "  samples                " << samples << "\n";
  os << "  poses                  " << poses << "\n";
  os << "  threads                " << threads << "\n";
  os << "  wall time              " << wall_seconds << " s\n";
  os << "  sample-poses / s       " << sample_poses_per_second() << "\n";
  os << "  least assembled share  " << min_assembled_fraction << "\n";
  return os.str();
}

}  // namespace zbar::tolerance
