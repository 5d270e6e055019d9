#include <cmath>
#include <numbers>
#include <set>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "zbar/calibration/calibrate.hpp"
#include "zbar/calibration/prior.hpp"
#include "zbar/calibration/simulate.hpp"
#include "zbar/kinematics/machine_file.hpp"

namespace zbar::calibration {
namespace {

double true_length(const Machine& m, const BorePair& p) { return (m.bores[index(p.first)] - m.bores[index(p.second)]).norm(); }

struct Case {
  Model prior = default_model();
  Machine truth_machine;
  MeasurementSet data;
};

// The acceptance setting: 12 poses of the pins D..I, 0.02 mm, offsets of a few mm,
// a machine 3x beyond its tolerance.
Case acceptance_case(std::uint64_t seed, bool points = true, bool angles = false) {
  Case c;
  c.truth_machine = perturb_machine(c.prior.machine(), seed, 3.0);
  const Model truth = Model::create(c.truth_machine);
  SimulationOptions o;
  o.poses = 12;
  o.points = points;
  o.angles = angles;
  o.boom_offset_mm = 2.5;
  o.bucket_offset_mm = -1.5;
  o.seed = seed;
  c.data = simulate_measurements(truth, c.prior, o);
  return c;
}

TEST(Prior, SigmaPerAxisOfEachZone) {
  ToleranceSpec t;
  t.radius_mm = 0.2;
  t.containment = 0.95;
  EXPECT_NEAR(zone_sigma_mm(t, Joint::A), 0.2 / std::sqrt(-2.0 * std::log(0.05)), 1e-15);
  t.joint_radius_mm[index(Joint::F)] = 0.4;
  EXPECT_NEAR(zone_sigma_mm(t, Joint::F), 0.4 / std::sqrt(-2.0 * std::log(0.05)), 1e-15);
  t.distribution = ToleranceDistribution::UniformDisk;
  EXPECT_DOUBLE_EQ(zone_sigma_mm(t, Joint::A), 0.1);
  t.distribution = ToleranceDistribution::UniformSquare;
  EXPECT_DOUBLE_EQ(zone_sigma_mm(t, Joint::A), 0.2 / std::sqrt(3.0));
}

// Draws are reproducible, scale with K, and have the zone's spread and containment.
TEST(Prior, PerturbedMachinesFollowTheTolerance) {
  const Machine nominal = default_model().machine();
  const Machine a = perturb_machine(nominal, 5, 1.0), b = perturb_machine(nominal, 5, 3.0);
  for (int i = 0; i < kBoreCount; ++i) {
    EXPECT_EQ(a.bores[i], perturb_machine(nominal, 5, 1.0).bores[i]);
    EXPECT_NEAR(((b.bores[i] - nominal.bores[i]) - 3.0 * (a.bores[i] - nominal.bores[i])).norm(), 0.0, 1e-12);
  }
  const int draws = 400;
  double sum_sq = 0.0;
  int inside = 0;
  for (int s = 0; s < draws; ++s) {
    const Machine m = perturb_machine(nominal, static_cast<std::uint64_t>(s + 100), 1.0);
    for (int i = 0; i < kBoreCount; ++i) {
      const Vec2 d = m.bores[i] - nominal.bores[i];
      sum_sq += d.squaredNorm();
      inside += d.norm() <= nominal.tolerance.radius_mm;
    }
  }
  const double n = draws * kBoreCount;
  EXPECT_NEAR(std::sqrt(sum_sq / (2.0 * n)), zone_sigma_mm(nominal.tolerance, Joint::A), 0.003);
  EXPECT_NEAR(inside / n, 0.95, 0.01);
  Machine joint = nominal;
  joint.tolerance.model = ToleranceModel::Joint;
  const Machine j = perturb_machine(joint, 5, 1.0);
  EXPECT_EQ(j.bores[index(Bore::BoomF)], j.bores[index(Bore::BucketF)]);
}

TEST(Calibrate, RejectsBadOptions) {
  const Case c = acceptance_case(1);
  CalibrationOptions o;
  o.loss_scale = -1.0;
  EXPECT_THROW(calibrate(c.prior, c.data, o), std::invalid_argument);
  o = CalibrationOptions{};
  o.unidentifiable_std_ratio = 1.5;
  EXPECT_THROW(calibrate(c.prior, c.data, o), std::invalid_argument);
  o = CalibrationOptions{};
  o.misfit_probability = 1.0;
  EXPECT_THROW(calibrate(c.prior, c.data, o), std::invalid_argument);
  o = CalibrationOptions{};
  o.prior_scale = -2.0;
  try {
    calibrate(c.prior, c.data, o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("prior_scale: value -2"), std::string::npos) << e.what();
  }
  // IsValid gives the same reason without throwing.
  o = CalibrationOptions{};
  EXPECT_TRUE(o.IsValid(nullptr));
  o.prior_scale_rounds = 0;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_EQ(why, "prior_scale_rounds: value 0 must be at least 1");
}

// Acceptance on three seeds: every length and offset within 3 sigma of the truth, residual
// RMS at the noise level, a consistent chi-square, and the gauge understood.
TEST(Calibrate, PointsRecoverLengthsAndOffsets) {
  for (std::uint64_t seed : {1, 2, 3}) {
    const Case c = acceptance_case(seed);
    const CalibrationSummary s = calibrate(c.prior, c.data, CalibrationOptions{});
    ASSERT_EQ(s.status, CalibrationStatus::Converged) << s.message;
    for (int i = 0; i < kBorePairCount; ++i) {
      const LengthEstimate& L = s.lengths[static_cast<std::size_t>(i)];
      const double err = L.estimate_mm - true_length(c.truth_machine, bore_pairs()[static_cast<std::size_t>(i)]);
      EXPECT_LT(std::abs(err), 3.0 * L.std_mm) << "seed " << seed << " " << L.key;
      // The frame's B is seen only through the boom cylinder, whose offset is fitted too.
      EXPECT_LT(L.std_mm, (L.key.rfind("frame:", 0) == 0 ? 0.8 : 0.3) * L.prior_std_mm) << L.key;
      EXPECT_TRUE(L.identified) << L.key;
    }
    EXPECT_LT(std::abs(s.boom_offset.estimate_mm - 2.5), 3.0 * s.boom_offset.std_mm);
    EXPECT_LT(std::abs(s.bucket_offset.estimate_mm + 1.5), 3.0 * s.bucket_offset.std_mm);
    ASSERT_TRUE(s.point_rms_mm_after);
    EXPECT_GT(*s.point_rms_mm_after, 0.015);
    EXPECT_LT(*s.point_rms_mm_after, 0.025);
    EXPECT_GT(*s.point_rms_mm_before, 0.5);
    EXPECT_GT(s.chi_square_per_dof, 0.6);
    EXPECT_LT(s.chi_square_per_dof, 1.5);
    EXPECT_EQ(s.degrees_of_freedom, c.data.value_count() - 2);
    // The machine is 3x outside: the data widen the prior to about that.
    EXPECT_GT(s.prior_scale, 1.8);
    EXPECT_LT(s.prior_scale, 4.5);
    // Points in frame coordinates see no rigid motion of a moving body's bores in its own
    // frame: 3 per moving body.
    EXPECT_EQ(s.data_null_directions, 12);
    EXPECT_TRUE(s.unidentifiable_lengths.empty());
    EXPECT_GT(s.condition_number, 1.0);
    EXPECT_TRUE(std::isfinite(s.condition_number));
    for (int i = 0; i < s.correlation.rows(); ++i) EXPECT_NEAR(s.correlation(i, i), 1.0, 1e-12);
  }
}

// Reported sigmas against the errors actually seen, over seeds (the full 50-seed run is
// examples/calibration/coverage.py): the pooled RMS of error/sigma is near 1.
TEST(Calibrate, SigmasMatchTheErrorsSeen) {
  double sum_z2 = 0.0;
  int n = 0;
  for (std::uint64_t seed = 11; seed < 19; ++seed) {
    const Case c = acceptance_case(seed);
    const CalibrationSummary s = calibrate(c.prior, c.data, CalibrationOptions{});
    ASSERT_EQ(s.status, CalibrationStatus::Converged);
    for (int i = 0; i < kBorePairCount; ++i) {
      const LengthEstimate& L = s.lengths[static_cast<std::size_t>(i)];
      const double z = (L.estimate_mm - true_length(c.truth_machine, bore_pairs()[static_cast<std::size_t>(i)])) / L.std_mm;
      sum_z2 += z * z;
      ++n;
    }
    for (double z : {(s.boom_offset.estimate_mm - 2.5) / s.boom_offset.std_mm,
                     (s.bucket_offset.estimate_mm + 1.5) / s.bucket_offset.std_mm}) {
      sum_z2 += z * z;
      ++n;
    }
  }
  const double rms_z = std::sqrt(sum_z2 / n);
  EXPECT_GT(rms_z, 0.7);
  EXPECT_LT(rms_z, 1.4);
}

// The posterior of the link lengths, computed independently: central differences of the
// double-precision pose (no jets), dense inverse of the MAP information, same prior.
struct Independent {
  std::array<double, kBorePairCount> std_mm{}, prior_std_mm{};
};

Independent independent_posterior(const Model& prior, const MeasurementSet& m, const CalibrationSummary& s) {
  const Machine& machine = prior.machine();
  auto predict = [&](const std::array<Vec2, kBoreCount>& bores, double ob, double ok) {
    BoreArray<double> b;
    for (int i = 0; i < kBoreCount; ++i) b[i] = bores[i];
    const PreparedGeometry<double> g = prepare<double>(b, machine, prior.branches());
    std::vector<double> out;
    PoseData<double> d;
    for (const Observation& o : m.observations) {
      const MeasuredPose& p = m.poses[o.pose];
      EXPECT_EQ(solve_pose(g, p.boom_cyl_mm + ob, p.bucket_cyl_mm + ok, d), PoseStatus::Ok);
      if (o.kind == ObservationKind::Point) {
        out.push_back(d.joints[index(o.joint)].x() / o.sigma);
        out.push_back(d.joints[index(o.joint)].y() / o.sigma);
      } else {
        out.push_back(body_angle(g, d, o.body) * 180.0 / std::numbers::pi / o.sigma);
      }
    }
    return out;
  };
  const int P = kBoreParameterCount + 2;
  const double h = 1e-4;
  const auto base = s.as_built.bores;
  const double ob = s.boom_offset.estimate_mm, ok = s.bucket_offset.estimate_mm;
  const int rows = m.value_count();
  Eigen::MatrixXd J(rows, P);
  for (int c = 0; c < P; ++c) {
    auto bp = base, bm = base;
    double obp = ob, obm = ob, okp = ok, okm = ok;
    if (c < kBoreParameterCount) {
      bp[c / 2][c % 2] += h;
      bm[c / 2][c % 2] -= h;
    } else if (c == kBoreParameterCount) {
      obp += h;
      obm -= h;
    } else {
      okp += h;
      okm -= h;
    }
    const auto fp = predict(bp, obp, okp), fm = predict(bm, obm, okm);
    for (int r = 0; r < rows; ++r) J(r, c) = (fp[r] - fm[r]) / (2 * h);
  }
  Eigen::MatrixXd H = J.transpose() * J;
  Eigen::MatrixXd prior_cov = Eigen::MatrixXd::Zero(kBoreParameterCount, kBoreParameterCount);
  for (int b = 0; b < kBoreCount; ++b) {
    const double sig = zone_sigma_mm(machine.tolerance, kBoreInfo[b].joint) * s.prior_scale;
    H(2 * b, 2 * b) += 1.0 / (sig * sig);
    H(2 * b + 1, 2 * b + 1) += 1.0 / (sig * sig);
    prior_cov(2 * b, 2 * b) = prior_cov(2 * b + 1, 2 * b + 1) = sig * sig;
  }
  const Eigen::MatrixXd C = H.inverse();
  Independent out;
  for (int i = 0; i < kBorePairCount; ++i) {
    const BorePair& p = bore_pairs()[static_cast<std::size_t>(i)];
    const Vec2 u = (base[index(p.first)] - base[index(p.second)]).normalized();
    Eigen::VectorXd g = Eigen::VectorXd::Zero(P);
    g.segment<2>(2 * index(p.first)) = u;
    g.segment<2>(2 * index(p.second)) = -u;
    out.std_mm[static_cast<std::size_t>(i)] = std::sqrt(g.dot(C * g));
    const Eigen::VectorXd gb = g.head(kBoreParameterCount);
    out.prior_std_mm[static_cast<std::size_t>(i)] = std::sqrt(gb.dot(prior_cov * gb));
  }
  return out;
}

TEST(Calibrate, CovarianceMatchesAnIndependentComputation) {
  const Case c = acceptance_case(4);
  const CalibrationSummary s = calibrate(c.prior, c.data, CalibrationOptions{});
  ASSERT_EQ(s.status, CalibrationStatus::Converged);
  const Independent ind = independent_posterior(c.prior, c.data, s);
  for (int i = 0; i < kBorePairCount; ++i) {
    const LengthEstimate& L = s.lengths[static_cast<std::size_t>(i)];
    EXPECT_NEAR(L.std_mm / ind.std_mm[static_cast<std::size_t>(i)], 1.0, 0.01) << L.key;
    EXPECT_NEAR(L.prior_std_mm / ind.prior_std_mm[static_cast<std::size_t>(i)], 1.0, 1e-9) << L.key;
  }
}

// When the prior-scale rounds run out before the scale settles, the scale reported is the one
// the posterior covariance was computed with (the last solve's), not a re-estimate that no
// solve used: an independent posterior at the reported scale, and a fit given that scale,
// agree with the reported sigmas. One round always runs out on a 3x machine (the scale moves
// from 1 to about 3); two rounds may or may not.
TEST(Calibrate, RunningOutOfPriorScaleRoundsReportsTheScaleTheCovarianceUsed) {
  const Case c = acceptance_case(4);
  const CalibrationSummary settled = calibrate(c.prior, c.data, CalibrationOptions{});
  ASSERT_EQ(settled.status, CalibrationStatus::Converged);
  for (int rounds : {1, 2}) {
    CalibrationOptions o;
    o.prior_scale_rounds = rounds;
    const CalibrationSummary s = calibrate(c.prior, c.data, o);
    ASSERT_EQ(s.status, CalibrationStatus::Converged) << rounds;
    EXPECT_TRUE(s.prior_scale_estimated);
    if (rounds == 1) {
      EXPECT_EQ(s.prior_scale, 1.0);  // the first solve's, and the only one
      EXPECT_GT(settled.prior_scale, 1.5);  // so the re-estimate after it was far from 1: the rounds ran out
    }
    const Independent ind = independent_posterior(c.prior, c.data, s);
    CalibrationOptions given;
    given.prior_scale = s.prior_scale;
    const CalibrationSummary g = calibrate(c.prior, c.data, given);
    ASSERT_EQ(g.status, CalibrationStatus::Converged);
    for (int i = 0; i < kBorePairCount; ++i) {
      const LengthEstimate& L = s.lengths[static_cast<std::size_t>(i)];
      EXPECT_NEAR(L.std_mm / ind.std_mm[static_cast<std::size_t>(i)], 1.0, 0.01) << rounds << " " << L.key;
      EXPECT_NEAR(L.prior_std_mm / ind.prior_std_mm[static_cast<std::size_t>(i)], 1.0, 1e-9) << rounds << " " << L.key;
      EXPECT_NEAR(L.std_mm, g.lengths[static_cast<std::size_t>(i)].std_mm, 1e-6 * L.std_mm) << rounds << " " << L.key;
    }
  }
}

// Inclinometers only: the report names the lengths the angles cannot see, and the names are
// right by an independent posterior; the frame's translation (invisible to any angle) is
// among the unseen directions, and the offsets are still recovered.
TEST(Calibrate, AnglesOnlyNameWhatStaysUnidentified) {
  const Case c = acceptance_case(7, /*points=*/false, /*angles=*/true);
  const CalibrationSummary s = calibrate(c.prior, c.data, CalibrationOptions{});
  ASSERT_EQ(s.status, CalibrationStatus::Converged);
  const Independent ind = independent_posterior(c.prior, c.data, s);
  std::set<std::string> reported(s.unidentifiable_lengths.begin(), s.unidentifiable_lengths.end());
  EXPECT_GE(reported.size(), 10u);
  for (int i = 0; i < kBorePairCount; ++i) {
    const LengthEstimate& L = s.lengths[static_cast<std::size_t>(i)];
    const double ratio = ind.std_mm[static_cast<std::size_t>(i)] / ind.prior_std_mm[static_cast<std::size_t>(i)];
    if (std::abs(ratio - 0.9) < 0.005) continue;  // too close to call
    EXPECT_EQ(reported.count(L.key) == 1, ratio >= 0.9) << L.key << " ratio " << ratio;
  }
  bool frame_vertical_translation = false;
  for (const UnseenDirection& u : s.unidentifiable) {
    double ay = 0, by = 0, cy = 0;
    for (const auto& [k, v] : u.components) {
      if (k == "frame:A y") ay = v;
      if (k == "frame:B y") by = v;
      if (k == "frame:C y") cy = v;
    }
    frame_vertical_translation |= ay > 0 && std::abs(ay - by) < 1e-3 * ay && std::abs(ay - cy) < 1e-3 * ay;
  }
  EXPECT_TRUE(frame_vertical_translation);
  EXPECT_LT(std::abs(s.boom_offset.estimate_mm - 2.5), 3.0 * s.boom_offset.std_mm);
  EXPECT_LT(std::abs(s.bucket_offset.estimate_mm + 1.5), 3.0 * s.bucket_offset.std_mm);
  EXPECT_LT(s.boom_offset.std_mm, 0.5);
  ASSERT_TRUE(s.angle_rms_deg_after);
  EXPECT_LT(*s.angle_rms_deg_after, 0.07);
}

TEST(Calibrate, RobustLossListsTheOutlier) {
  Case c = acceptance_case(5);
  Observation& bad = c.data.observations[20];
  bad.point_mm.x() += 1.0;  // 50 sigma
  CalibrationOptions o;
  o.loss = RobustLoss::Huber;
  const CalibrationSummary s = calibrate(c.prior, c.data, o);
  ASSERT_EQ(s.status, CalibrationStatus::Converged);
  ASSERT_EQ(s.suspected_outliers.size(), 1u);
  EXPECT_EQ(s.residuals[s.suspected_outliers[0]].line, bad.line);
  EXPECT_LT(s.residuals[s.suspected_outliers[0]].weight, 0.2);
  for (int i = 0; i < kBorePairCount; ++i) {
    const LengthEstimate& L = s.lengths[static_cast<std::size_t>(i)];
    EXPECT_LT(std::abs(L.estimate_mm - true_length(c.truth_machine, bore_pairs()[static_cast<std::size_t>(i)])),
              3.0 * L.std_mm)
        << L.key;
  }
  // The robust fit leaves the outlier out instead of bending towards it, as the plain fit
  // does; the plain fit is then a misfit that names the row.
  const CalibrationSummary plain = calibrate(c.prior, c.data, CalibrationOptions{});
  EXPECT_EQ(plain.status, CalibrationStatus::Misfit);
  ASSERT_EQ(plain.suspected_outliers.size(), 1u);
  EXPECT_EQ(plain.residuals[plain.suspected_outliers[0]].line, bad.line);
  const std::size_t k = s.suspected_outliers[0];
  EXPECT_GT(s.residuals[k].whitened_after, 45.0);
  EXPECT_LT(plain.residuals[k].whitened_after, s.residuals[k].whitened_after - 1.0);
}

// A tracker operator's slip: one row's target typed A where D was measured. The plain fit
// must not pass it as a result; it names the row and suggests the robust loss, which then
// fits the rest correctly.
TEST(Calibrate, PlantedWrongTargetIsAMisfitNamingItsLine) {
  Case c = acceptance_case(3, true, false);
  Observation* planted = nullptr;
  for (Observation& o : c.data.observations)
    if (o.kind == ObservationKind::Point && o.joint == Joint::D) {
      planted = &o;
      break;
    }
  ASSERT_NE(planted, nullptr);
  planted->joint = Joint::A;
  const CalibrationSummary plain = calibrate(c.prior, c.data, CalibrationOptions{});
  EXPECT_EQ(plain.status, CalibrationStatus::Misfit);
  EXPECT_GT(plain.kept_chi_square, plain.misfit_chi_square_limit);
  ASSERT_EQ(plain.suspected_outliers.size(), 1u);
  EXPECT_EQ(plain.residuals[plain.suspected_outliers[0]].line, planted->line);
  EXPECT_NE(plain.message.find("line " + std::to_string(planted->line)), std::string::npos) << plain.message;
  EXPECT_NE(plain.message.find("robust loss"), std::string::npos) << plain.message;
  EXPECT_NE(plain.BriefReport().find("misfit"), std::string::npos);

  CalibrationOptions huber;
  huber.loss = RobustLoss::Huber;
  const CalibrationSummary robust = calibrate(c.prior, c.data, huber);
  EXPECT_EQ(robust.status, CalibrationStatus::Converged) << robust.message;
  ASSERT_EQ(robust.suspected_outliers.size(), 1u);
  EXPECT_EQ(robust.residuals[robust.suspected_outliers[0]].line, planted->line);
  EXPECT_LT(robust.kept_chi_square, robust.misfit_chi_square_limit);
  for (int i = 0; i < kBorePairCount; ++i) {
    const LengthEstimate& L = robust.lengths[static_cast<std::size_t>(i)];
    EXPECT_LT(std::abs(L.estimate_mm - true_length(c.truth_machine, bore_pairs()[static_cast<std::size_t>(i)])),
              4.0 * L.std_mm)
        << L.key;
  }

  // Turned off, the same fit passes (what an expert may ask for on purpose).
  CalibrationOptions lenient;
  lenient.misfit_probability = 0.0;
  EXPECT_EQ(calibrate(c.prior, c.data, lenient).status, CalibrationStatus::Converged);
}

// Correct data with correct sigmas pass the test, and the iteration count is Ceres's own.
TEST(Calibrate, CleanDataIsNoMisfit) {
  const Case c = acceptance_case(3, true, false);
  const CalibrationSummary s = calibrate(c.prior, c.data, CalibrationOptions{});
  EXPECT_EQ(s.status, CalibrationStatus::Converged) << s.message;
  EXPECT_TRUE(s.suspected_outliers.empty());
  EXPECT_LT(s.kept_chi_square, s.misfit_chi_square_limit);
  const std::size_t at = s.ceres_full_report.find("Minimizer iterations");
  ASSERT_NE(at, std::string::npos) << s.ceres_full_report;
  EXPECT_EQ(std::stoi(s.ceres_full_report.substr(at + 20)), s.iterations) << s.ceres_full_report;
  EXPECT_EQ(s.BriefReport().find('\n'), std::string::npos);
  EXPECT_GE(s.total_iterations, s.iterations);
}

TEST(Calibrate, RefusesTooFewObservations) {
  const Case c = acceptance_case(1, false, true);
  MeasurementSet few = c.data;
  few.observations.resize(2);  // two angles, two offsets, no degree of freedom left
  EXPECT_THROW(calibrate(c.prior, few, CalibrationOptions{}), CalibrationRefused);
  CalibrationOptions fixed;
  fixed.fit_sensor_offsets = false;
  fixed.misfit_probability = 0.0;  // the true offsets are not zero: fixing them may well misfit
  EXPECT_EQ(calibrate(c.prior, few, fixed).status, CalibrationStatus::Converged);
  MeasurementSet boom_only = c.data;
  std::erase_if(boom_only.observations, [](const Observation& o) { return o.body != Body::Boom; });
  try {
    calibrate(c.prior, boom_only, CalibrationOptions{});
    FAIL() << "expected a refusal";
  } catch (const CalibrationRefused& e) {
    EXPECT_NE(std::string(e.what()).find("bucket stroke-sensor offset cannot be fitted"), std::string::npos) << e.what();
  }
  MeasurementSet none = c.data;
  none.observations.clear();
  EXPECT_THROW(calibrate(c.prior, none, CalibrationOptions{}), CalibrationRefused);
}

TEST(Calibrate, JointToleranceModelMovesBothBoresOfAJoint) {
  Machine nominal = default_model().machine();
  nominal.tolerance.model = ToleranceModel::Joint;
  const Model prior = Model::create(nominal);
  const Machine truth = perturb_machine(nominal, 9, 2.0);
  SimulationOptions o;
  o.boom_offset_mm = 1.0;
  o.seed = 9;
  const MeasurementSet m = simulate_measurements(Model::create(truth), prior, o);
  const CalibrationSummary s = calibrate(prior, m, CalibrationOptions{});
  ASSERT_EQ(s.status, CalibrationStatus::Converged);
  EXPECT_EQ(s.parameters.size(), 2 * kJointCount + 2);
  EXPECT_EQ(s.as_built.bores[index(Bore::BoomF)], s.as_built.bores[index(Bore::BucketF)]);
  for (int i = 0; i < kBorePairCount; ++i) {
    const LengthEstimate& L = s.lengths[static_cast<std::size_t>(i)];
    EXPECT_LT(std::abs(L.estimate_mm - true_length(truth, bore_pairs()[static_cast<std::size_t>(i)])), 3.0 * L.std_mm)
        << L.key;
  }
}

// The as-built machine reads back through the machine-file parser with the fitted bores.
TEST(Calibrate, AsBuiltFileReadsBack) {
  const Case c = acceptance_case(2);
  const CalibrationSummary s = calibrate(c.prior, c.data, CalibrationOptions{});
  const Model back = parse_model(to_toml(s.as_built), "as-built.toml");
  for (int b = 0; b < kBoreCount; ++b) EXPECT_NEAR((back.bores()[b] - s.as_built.bores[b]).norm(), 0.0, 1e-9);
  EXPECT_EQ(back.machine().bodies[index(Body::Boom)].mass_kg, c.prior.machine().bodies[index(Body::Boom)].mass_kg);
  PoseData<double> d;
  EXPECT_EQ(solve_pose(back.geometry(), back.reference_boom_cyl_mm(), back.reference_bucket_cyl_mm(), d), PoseStatus::Ok);
}

}  // namespace
}  // namespace zbar::calibration
