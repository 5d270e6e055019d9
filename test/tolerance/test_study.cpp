// Fixed-seed statistical tests of the study engine on the reference machine.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>
#include <hwy/targets.h>

#include "zbar/kinematics/machine_file.hpp"
#include "zbar/reports/io.hpp"
#include "zbar/tolerance/study.hpp"
#include "zbar/tolerance/study_json.hpp"
#include "json_text.hpp"

namespace zbar::tolerance {
namespace {

const Model& model() {
  static const Model m = default_model();
  return m;
}
StudyPose reference_pose() { return {model().reference_boom_cyl_mm(), model().reference_bucket_cyl_mm()}; }

ToleranceSpec spec(ToleranceModel m) {
  ToleranceSpec s = model().machine().tolerance;
  s.model = m;
  return s;
}

StudyOptions options(Method method, std::int64_t samples, std::uint64_t seed = 1) {
  StudyOptions o;
  o.method = method;
  o.samples = samples;
  o.seed = seed;
  o.plot_samples = 50;
  return o;
}

TEST(Study, FrameJointSigmaIsTheZoneSigma) {
  const std::int64_t n = 40000;
  const StudyResult r = run_study(model(), spec(ToleranceModel::Joint), {reference_pose()}, options(Method::MonteCarlo, n));
  const double sigma = normal_sigma_mm(0.2, 0.95);
  for (Joint j : {Joint::A, Joint::B, Joint::C}) {
    const JointStats& s = r.poses[0].joints[index(j)];
    for (int ax = 0; ax < 2; ++ax) {
      // se(std) = sigma / sqrt(2n) = 0.35%: 1.5% is more than 4 standard errors.
      EXPECT_NEAR(s.std[ax], sigma, 0.015 * sigma) << name(j) << " axis " << ax;
      EXPECT_NEAR(s.se_std[ax], sigma / std::sqrt(2.0 * n), 0.1 * sigma / std::sqrt(2.0 * n));
    }
    EXPECT_NEAR(r.poses[0].dlm.joint_cov[index(j)](0, 0), sigma * sigma, 1e-12);
  }
}

// Two independent bores, each N(0, s^2 I): the distance between them varies by the
// projection of their difference on the link, variance 2 s^2.
TEST(Study, RigidLinkLengthVarianceIsTwiceTheBoreVariance) {
  const std::int64_t n = 40000;
  const double s2 = std::pow(normal_sigma_mm(0.2, 0.95), 2);
  for (ToleranceModel m : {ToleranceModel::Bore, ToleranceModel::Joint}) {
    const StudyResult r = run_study(model(), spec(m), {reference_pose()}, options(Method::MonteCarlo, n, 3));
    for (int k = 0; k < kBorePairCount; ++k) {
      const ScalarStats& l = r.poses[0].link_lengths_mm[k];
      const double var = l.std * l.std;
      // se(var) / var = sqrt(2 / n) = 0.7%: allow 3%.
      EXPECT_NEAR(var, 2.0 * s2, 0.03 * 2.0 * s2) << bore_pair_name(bore_pairs()[k]);
      EXPECT_NEAR(r.poses[0].dlm.link_length_std_mm[k], std::sqrt(2.0 * s2), 1e-9);
      EXPECT_NEAR(l.mean, l.nominal, 5.0 * l.se_mean + 1e-4);
    }
  }
}

// The linkage is nearly linear over 0.2 mm zones, so MC and the first-order method agree.
TEST(Study, MonteCarloAndDlmAgreeWithinTwoPercentOnEveryJointSigma) {
  const std::int64_t n = 40000;  // se(std) = 0.35%
  for (ToleranceModel m : {ToleranceModel::Bore, ToleranceModel::Joint}) {
    const StudyResult r = run_study(model(), spec(m), {reference_pose()}, options(Method::MonteCarlo, n, 11));
    const PoseResult& p = r.poses[0];
    ASSERT_EQ(p.assembled, n);
    for (int j = 0; j < kJointCount; ++j)
      for (int ax = 0; ax < 2; ++ax) {
        const double dlm = std::sqrt(p.dlm.joint_cov[j](ax, ax));
        EXPECT_NEAR(p.joints[j].std[ax], dlm, 0.02 * dlm) << kJointNames[j] << " axis " << ax;
      }
    const double lift_dlm = p.dlm.lift_capacity_std_kg;
    EXPECT_NEAR(p.lift_capacity_kg.std, lift_dlm, 0.03 * lift_dlm);
    EXPECT_NEAR(p.boom_force_N.std, p.dlm.boom_force_std_N, 0.03 * p.dlm.boom_force_std_N);
    // Quantiles bracket the mean at about +/-3 sigma, inside the observed range.
    EXPECT_LT(p.lift_capacity_kg.min, p.q00135.value);
    EXPECT_LT(p.q00135.ci_low, p.q00135.ci_high);
    EXPECT_NEAR(p.q99865.value - p.q00135.value, 6.0 * lift_dlm, 0.15 * 6.0 * lift_dlm);
    EXPECT_GT(p.lift_capacity_kg.max, p.q99865.value);
    // Variance shares from S Sigma S^T and from regression on the samples sum to 1 and agree.
    ASSERT_EQ(p.contributions.size(), p.contributions_regression.size());
    for (std::size_t k = 0; k < p.contributions.size(); ++k) {
      double sum = 0.0, sum_reg = 0.0;
      for (std::size_t i = 0; i < p.contributions[k].shares.size(); ++i) {
        sum += p.contributions[k].shares[i];
        sum_reg += p.contributions_regression[k].shares[i];
        EXPECT_NEAR(p.contributions[k].shares[i], p.contributions_regression[k].shares[i], 0.03)
            << p.contributions[k].output << " input " << r.perturbation.input_name(static_cast<int>(i));
      }
      EXPECT_NEAR(sum, 1.0, 1e-9);
      EXPECT_NEAR(sum_reg, 1.0, 1e-9);
    }
  }
}

// At equal sample counts, scrambled Sobol estimates the mean far better than plain MC:
// compare the spread of the estimated means over independent seeds.
TEST(Study, QmcErrorOnTheMeanIsBelowMonteCarlos) {
  const std::int64_t n = 2048;
  const int seeds = 8;
  auto spread = [&](Method method, int joint, int axis, bool lift) {
    double s = 0.0, ss = 0.0, se = 0.0;
    for (int k = 0; k < seeds; ++k) {
      StudyOptions o = options(method, n, 100 + k);
      o.replicates = 8;
      o.plot_samples = 0;
      const StudyResult r = run_study(model(), spec(ToleranceModel::Joint), {reference_pose()}, o);
      const PoseResult& p = r.poses[0];
      const double v = lift ? p.lift_capacity_kg.mean : p.joints[joint].mean[axis];
      s += v;
      ss += v * v;
      se += lift ? p.lift_capacity_kg.se_mean : p.joints[joint].se_mean[axis];
    }
    const double m = s / seeds;
    return std::pair{std::sqrt((ss / seeds - m * m) * seeds / (seeds - 1)), se / seeds};
  };
  const auto [mc_f, mc_f_se] = spread(Method::MonteCarlo, index(Joint::F), 1, false);
  const auto [qmc_f, qmc_f_se] = spread(Method::Qmc, index(Joint::F), 1, false);
  EXPECT_LT(qmc_f, 0.5 * mc_f);
  EXPECT_LT(qmc_f_se, 0.5 * mc_f_se);  // the replicate standard error sees it too
  // Latin hypercube stratifies each coordinate, which removes the additive (nearly all)
  // part of the variance of a nearly linear output.
  const auto [lhs_f, lhs_f_se] = spread(Method::LatinHypercube, index(Joint::F), 1, false);
  EXPECT_LT(lhs_f, 0.5 * mc_f);
  EXPECT_LT(lhs_f_se, 0.5 * mc_f_se);
  const auto [mc_l, mc_l_se] = spread(Method::MonteCarlo, 0, 0, true);
  const auto [qmc_l, qmc_l_se] = spread(Method::Qmc, 0, 0, true);
  EXPECT_LT(qmc_l, 0.5 * mc_l);
  EXPECT_LT(qmc_l_se, 0.5 * mc_l_se);
  // MC's formula standard error is honest: within a factor of 2 of the observed spread.
  EXPECT_GT(mc_f_se, 0.5 * mc_f);
  EXPECT_LT(mc_f_se, 2.0 * mc_f);
}

TEST(Study, JsonIsByteIdenticalWhateverTheThreadCount) {
  const std::vector<StudyPose> poses = {reference_pose(), {1300.0, 1500.0}, {2100.0, 1900.0}};
  for (Method method : {Method::MonteCarlo, Method::Qmc, Method::LatinHypercube}) {
    std::string first;
    for (int threads : {1, 2, 3, 5}) {
      StudyOptions o = options(method, 3000, 5);
      o.threads = threads;
      o.keep_samples = true;
      const StudyResult r = run_study(model(), spec(ToleranceModel::Bore), poses, o);
      const std::string text = reports::to_json_text(to_json(r)) + r.samples_csv;
      if (first.empty()) first = text;
      else EXPECT_EQ(text, first) << "threads " << threads << " method " << name(method);
    }
  }
}

// Few samples over many poses: one chunk of samples, so the pose blocks run side by side on
// the threads instead (study.cpp, blocks_side_by_side). The bytes must not see it: three
// blocks of poses, one of them not assembling, plot samples at every pose.
TEST(Study, FewSamplesOverManyPosesGiveTheSameBytesOnAnyThreads) {
  std::vector<StudyPose> poses;
  for (int k = 0; k < 150; ++k) poses.push_back({1250.0 + 6.0 * k, 1300.0 + 3.0 * (k % 50)});
  poses[70] = {9000.0, 1500.0};  // beyond reach: does not assemble
  for (Method method : {Method::MonteCarlo, Method::Qmc}) {
    std::string first;
    for (int threads : {1, 2, 3}) {
      StudyOptions o = options(method, 700, 11);
      if (method == Method::Qmc) o.replicates = 2;  // two chunks: side by side on 3 threads only
      o.threads = threads;
      o.plot_poses = PlotPoses::All;
      const StudyResult r = run_study(model(), spec(ToleranceModel::Bore), poses, o);
      ASSERT_EQ(r.poses.size(), poses.size());
      EXPECT_NE(r.poses[70].nominal_status, PoseStatus::Ok);
      EXPECT_GT(r.summary.min_assembled_fraction, 0.0);
      const std::string text = reports::to_json_text(to_json(r));
      if (first.empty()) first = text;
      else EXPECT_EQ(text, first) << "threads " << threads << " method " << name(method);
    }
  }
}

// The SIMD batches (every Highway target compiled in and supported here, forced one at a
// time) give the scalar reference's bytes: JSON, plot samples and the per-sample dump, with
// poses where some samples do not assemble, for each sampler and tolerance model.
TEST(Study, JsonIsByteIdenticalOnEverySimdTargetAndTheScalarPath) {
  const auto& b = model().bores();
  const double reach = (b[index(Bore::FrameB)] - b[index(Bore::FrameA)]).norm() +
                       (b[index(Bore::BoomD)] - b[index(Bore::BoomA)]).norm();
  const std::vector<StudyPose> poses = {{reach - 0.05, model().reference_bucket_cyl_mm()}, reference_pose(),
                                        {1300.0, 1500.0}, {reach - 0.2, 1300.0}};
  const std::vector<std::int64_t> targets = hwy::SupportedAndGeneratedTargets();
  ASSERT_FALSE(targets.empty());
  for (std::int64_t target : targets) std::printf("Highway target %s\n", hwy::TargetName(target));
  for (Method method : {Method::MonteCarlo, Method::Qmc, Method::LatinHypercube})
    for (ToleranceModel tm : {ToleranceModel::Bore, ToleranceModel::Joint}) {
      if (method != Method::MonteCarlo && tm == ToleranceModel::Joint) continue;
      StudyOptions o = options(method, method == Method::MonteCarlo ? 1001 : 600, 7);
      o.replicates = 4;
      o.keep_samples = true;
      o.threads = 2;
      o.vectorised = false;
      const StudyResult scalar = run_study(model(), spec(tm), poses, o);
      ASSERT_GT(scalar.poses[0].assembled, 0);
      ASSERT_LT(scalar.poses[0].assembled, scalar.poses[0].samples);  // the edge pose really diverges
      const std::string expected = reports::to_json_text(to_json(scalar)) + scalar.samples_csv;
      o.vectorised = true;
      for (std::int64_t target : targets) {
        hwy::SetSupportedTargetsForTest(target);
        ASSERT_EQ(hwy::SupportedTargets(), target);
        const StudyResult r = run_study(model(), spec(tm), poses, o);
        EXPECT_EQ(reports::to_json_text(to_json(r)) + r.samples_csv, expected)
            << hwy::TargetName(target) << " method " << name(method);
      }
      hwy::SetSupportedTargetsForTest(0);
    }
  // Zones whose deviations do not come from the SIMD quantiles (a truncated normal, a uniform
  // disk): the bores and the prepared geometries of the SIMD path are still the scalar one's.
  for (int zone = 0; zone < 2; ++zone) {
    StudyOptions o = options(Method::MonteCarlo, 501, 9);
    o.keep_samples = true;
    o.threads = 2;
    o.truncated = zone == 0;
    ToleranceSpec t = spec(ToleranceModel::Bore);
    if (zone == 1) t.distribution = ToleranceDistribution::UniformDisk;
    o.vectorised = false;
    const StudyResult scalar = run_study(model(), t, poses, o);
    const std::string expected = reports::to_json_text(to_json(scalar)) + scalar.samples_csv;
    o.vectorised = true;
    for (std::int64_t target : targets) {
      hwy::SetSupportedTargetsForTest(target);
      const StudyResult r = run_study(model(), t, poses, o);
      EXPECT_EQ(reports::to_json_text(to_json(r)) + r.samples_csv, expected) << hwy::TargetName(target) << " zone " << zone;
    }
    hwy::SetSupportedTargetsForTest(0);
  }
}

// The plot samples' numbers written without nlohmann's conversion give its bytes: random values
// over 21 decades, both signs, and the edges (zero, -0, powers of ten, 15 and 16 digits, halves).
TEST(Study, RoundedNumbersAreNlohmannsText) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> decade(-9.0, 12.0), unit(0.0, 1.0);
  std::vector<double> values = {0.0, -0.0, 1e-7, -1e-7, 0.5e-6, 1e-6, 1e-5, 1e-4, 1e-3, 0.1, 1.0, 10.0, 1e14, 1e15,
                                999999999999999.0, 1e16, 123456.789, -0.0000015, 2.5e-6, 1.2345e-5};
  for (int i = 0; i < 400000; ++i) {
    const double x = std::pow(10.0, decade(rng)) * (unit(rng) < 0.5 ? -1.0 : 1.0);
    values.push_back(x);
  }
  int fast = 0, total = 0;
  for (int decimals : {2, 4, 6}) {
    const double scale = std::pow(10.0, decimals);
    for (double x : values) {
      std::string ours, theirs;
      zbar::tolerance::detail::JsonText(ours, -1).rounded_number(x, scale);
      zbar::tolerance::detail::JsonText(theirs, -1).number(std::round(x * scale) / scale);
      ASSERT_EQ(ours, theirs) << "x = " << x << ", decimals " << decimals;
      const double n = std::round(x * scale);
      char buf[64];
      ++total;
      if (zbar::tolerance::detail::rounded_number_text(buf, n / scale, n, scale) != nullptr) ++fast;
    }
  }
  // The shortcut is taken for most numbers (it is what makes it worth having).
  EXPECT_GT(fast, total / 2) << fast << " of " << total;
}

// The study written as text pose by pose (write_json_text, what zbar study --json writes) is
// the whole document's dump, byte for byte: on one line and indented, for every method and
// model, with plot samples, poses that do not assemble, per-joint overrides and truncation.
TEST(Study, StreamedJsonEqualsTheWholeDocument) {
  const auto& b = model().bores();
  const double reach = (b[index(Bore::FrameB)] - b[index(Bore::FrameA)]).norm() +
                       (b[index(Bore::BoomD)] - b[index(Bore::BoomA)]).norm();
  const std::vector<StudyPose> poses = {{reach + 5.0, 1500.0}, {reach - 0.05, model().reference_bucket_cyl_mm()},
                                        reference_pose(), {1300.0, 1500.0}};
  for (Method method : {Method::MonteCarlo, Method::Qmc, Method::LatinHypercube, Method::Dlm})
    for (ToleranceModel tm : {ToleranceModel::Bore, ToleranceModel::Joint}) {
      StudyOptions o = options(method, method == Method::Dlm ? 0 : 300, 3);
      o.replicates = 3;
      o.truncated = tm == ToleranceModel::Joint;
      ToleranceSpec t = spec(tm);
      t.joint_radius_mm[index(Joint::F)] = 0.35;
      const StudyResult r = run_study(model(), t, poses, o);
      for (int indent : {-1, 2}) {
        const std::string whole = reports::to_json_text(to_json(r), indent);
        std::string text;
        write_json_text(r, indent, [&](std::string_view piece) { text += piece; });
        EXPECT_EQ(text, whole) << name(method) << " indent " << indent;
        // Blocks of poses on several threads: the same bytes.
        for (const int threads : {2, 3})
          for (const std::size_t block : {1u, 3u}) {
            text.clear();
            write_json_text(r, indent, [&](std::string_view piece) { text += piece; }, threads, block);
            EXPECT_EQ(text, whole) << name(method) << " indent " << indent << " threads " << threads << " block " << block;
          }
      }
    }
  // A grid of many blocks, formatted on more threads than blocks in flight.
  {
    std::vector<StudyPose> grid;
    for (int i = 0; i < 40; ++i) grid.push_back({1250.0 + 20.0 * i, 1300.0 + 15.0 * (i % 7)});
    const StudyResult r = run_study(model(), spec(ToleranceModel::Bore), grid, options(Method::MonteCarlo, 60, 2));
    for (int indent : {-1, 2}) {
      const std::string whole = reports::to_json_text(to_json(r), indent);
      for (const int threads : {1, 2, 4, 0}) {
        std::string text;
        std::size_t pieces = 0;
        write_json_text(r, indent, [&](std::string_view piece) { text += piece, ++pieces; }, threads, 3);
        EXPECT_EQ(text, whole) << "grid, indent " << indent << " threads " << threads;
        EXPECT_EQ(pieces, 2u + 14u);  // the head, 14 blocks of 3 poses (the last of 1), the tail
      }
    }
    // A block larger than the grid is one block, up to the largest size_t.
    for (const std::size_t block : {std::size_t{40}, std::size_t{1000}, std::numeric_limits<std::size_t>::max()}) {
      std::string text;
      std::size_t pieces = 0;
      write_json_text(r, 2, [&](std::string_view piece) { text += piece, ++pieces; }, 2, block);
      EXPECT_EQ(text, reports::to_json_text(to_json(r), 2)) << "block " << block;
      EXPECT_EQ(pieces, 3u) << "block " << block;
    }
    EXPECT_THROW(write_json_text(r, -1, [](std::string_view) {}, -1), std::invalid_argument);
    EXPECT_THROW(write_json_text(r, -1, [](std::string_view) {}, 1, 0), std::invalid_argument);

    // An error mid-way, on a worker (a pose that cannot be written) or in the sink, reaches the
    // caller as itself on any threads (not std::terminate from a TBB thread); written through
    // write_file_atomically (as zbar study --json is), no file is left, not even a temporary.
    StudyResult bad = r;
    bad.poses[25].joints[2].cov(0, 1) = std::nan("");
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("zbar-study-midway-" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    for (const int threads : {1, 2, 4}) {
      std::string text;
      EXPECT_THROW(write_json_text(bad, -1, [&](std::string_view piece) { text += piece; }, threads, 3), std::logic_error) << threads;
      // Nothing from the failed block (poses 25 to 27) or after it: the sink takes blocks in order.
      // On one thread every block before it has gone to the sink; on more, those in flight may not.
      EXPECT_EQ(text.find("\"pose\":25"), std::string::npos) << threads;
      if (threads == 1) EXPECT_NE(text.find("\"pose\":24"), std::string::npos);
      std::size_t pieces = 0;
      EXPECT_THROW(write_json_text(r, -1,
                                   [&](std::string_view) {
                                     if (++pieces == 6) throw std::runtime_error("disk full");
                                   },
                                   threads, 3),
                   std::runtime_error)
          << threads;
      EXPECT_GE(pieces, 6u) << threads;
      const std::filesystem::path file = dir / "study.json";
      EXPECT_THROW(reports::write_file_atomically(file,
                                                  [&](const std::filesystem::path& tmp) {
                                                    std::ofstream out(tmp, std::ios::binary);
                                                    write_json_text(bad, -1, [&](std::string_view piece) { out << piece; }, threads, 3);
                                                  }),
                   std::logic_error);
      EXPECT_TRUE(std::filesystem::is_empty(dir)) << threads;
    }
    std::filesystem::remove_all(dir);
  }
  StudyResult none = run_study(model(), spec(ToleranceModel::Bore), {reference_pose()}, options(Method::Dlm, 0));
  none.poses.clear();
  for (int indent : {-1, 2}) {
    std::string text;
    write_json_text(none, indent, [&](std::string_view piece) { text += piece; });
    EXPECT_EQ(text, reports::to_json_text(to_json(none), indent)) << "no pose, indent " << indent;
  }
}

// The document for a report (to_json with `detailed`) holds whole the poses asked for and of
// the others exactly what keep_pose_summary leaves of the whole document.
TEST(Study, SummaryPosesAreTheReducedWholeOnes) {
  const auto& b = model().bores();
  const double reach = (b[index(Bore::FrameB)] - b[index(Bore::FrameA)]).norm() +
                       (b[index(Bore::BoomD)] - b[index(Bore::BoomA)]).norm();
  const std::vector<StudyPose> poses = {{reach + 5.0, 1500.0}, reference_pose(), {1300.0, 1500.0}};
  for (Method method : {Method::MonteCarlo, Method::Dlm}) {
    const StudyResult r = run_study(model(), spec(ToleranceModel::Bore), poses, options(method, method == Method::Dlm ? 0 : 200));
    nlohmann::ordered_json whole = to_json(r);
    const nlohmann::ordered_json reduced = to_json(r, [](std::size_t p) { return p == 1; });
    for (std::size_t p : {0u, 2u}) keep_pose_summary(whole["poses"][p]);
    EXPECT_EQ(reduced.dump(), whole.dump()) << name(method);
    EXPECT_TRUE(reduced["poses"][1].contains("contributions"));
    EXPECT_FALSE(reduced["poses"][2].contains("contributions"));
    EXPECT_TRUE(reduced["poses"][2]["joints"]["I"].contains("ellipse9973"));
    EXPECT_FALSE(reduced["poses"][2]["joints"]["I"].contains("se"));
    EXPECT_LT(reduced["poses"][2].dump().size() * 3, reduced["poses"][1].dump().size());
  }
}

// Plot samples are kept only for the pose a report details (the first that assembles),
// unless every pose is asked for.
TEST(Study, PlotSamplesOnlyForTheFirstAssemblingPoseUnlessAll) {
  const auto& b = model().bores();
  const double reach = (b[index(Bore::FrameB)] - b[index(Bore::FrameA)]).norm() +
                       (b[index(Bore::BoomD)] - b[index(Bore::BoomA)]).norm();
  const std::vector<StudyPose> poses = {{reach + 5.0, 1500.0}, reference_pose(), {1300.0, 1500.0}};
  StudyOptions o = options(Method::MonteCarlo, 400);
  const StudyResult first = run_study(model(), spec(ToleranceModel::Bore), poses, o);
  EXPECT_FALSE(first.poses[0].plot.kept);
  EXPECT_TRUE(first.poses[1].plot.kept);
  EXPECT_EQ(first.poses[1].plot.count, 50);
  EXPECT_FALSE(first.poses[2].plot.kept);
  EXPECT_TRUE(first.poses[2].plot.dx[0].empty());
  const auto j = to_json(first);
  EXPECT_TRUE(j["poses"][1].contains("plot_samples"));
  EXPECT_FALSE(j["poses"][2].contains("plot_samples"));
  o.plot_poses = PlotPoses::All;
  const StudyResult all = run_study(model(), spec(ToleranceModel::Bore), poses, o);
  EXPECT_TRUE(all.poses[2].plot.kept);
  EXPECT_EQ(all.poses[2].plot.count, 50);
  // The pose that keeps them in both runs has the same samples.
  EXPECT_EQ(all.poses[1].plot.dy[8], first.poses[1].plot.dy[8]);
}

// A pose at the edge of assembly: the boom cylinder 0.05 mm short of the longest length
// at which D still reaches both A and B. Samples that do not assemble are counted and left
// out; the statistics of the rest stay finite.
TEST(Study, NonAssemblingSamplesAreCountedNotPropagated) {
  const auto& b = model().bores();
  const double reach = (b[index(Bore::FrameB)] - b[index(Bore::FrameA)]).norm() +
                       (b[index(Bore::BoomD)] - b[index(Bore::BoomA)]).norm();
  const StudyPose edge{reach - 0.05, model().reference_bucket_cyl_mm()};
  StudyOptions o = options(Method::MonteCarlo, 4000, 2);
  o.keep_samples = true;
  const StudyResult r = run_study(model(), spec(ToleranceModel::Bore), {edge, reference_pose()}, o);
  const PoseResult& p = r.poses[0];
  ASSERT_EQ(p.nominal_status, PoseStatus::Ok);
  EXPECT_GT(p.assembled, 0);
  EXPECT_LT(p.assembled, p.samples);
  // The statistics of the samples that assembled are finite, and every joint still varies.
  for (int j = 0; j < kJointCount; ++j) {
    EXPECT_TRUE(p.joints[j].cov.allFinite()) << kJointNames[j];
    EXPECT_TRUE(p.joints[j].mean.allFinite()) << kJointNames[j];
    EXPECT_GT(p.joints[j].std.minCoeff(), 0.0) << kJointNames[j];
  }
  EXPECT_LE(p.plot.count, 50);
  EXPECT_EQ(r.poses[1].assembled, 4000);  // the same samples assemble at the reference pose
  EXPECT_LE(p.lift_capacity_kg.count, p.assembled);
  EXPECT_NO_THROW(reports::to_json_text(to_json(r)));  // would throw on any NaN or infinity
  // The dump marks each sample at each pose as assembled or not, and leaves the outputs of one
  // that did not assemble empty (columns: sample, pose, boom, bucket, assembled, A_dx_mm, ...).
  std::istringstream dump(r.samples_csv);
  std::string line;
  std::getline(dump, line);  // header
  std::int64_t failed_rows = 0, assembled_rows = 0;
  while (std::getline(dump, line)) {
    std::vector<std::string> cells;
    std::string cell;
    for (std::istringstream row(line); std::getline(row, cell, ',');) cells.push_back(cell);
    ASSERT_GE(cells.size(), 6u) << line;
    if (cells[1] != "1") continue;  // the edge pose only (poses are numbered from 1)
    if (cells[4] == "0") {
      ++failed_rows;
      EXPECT_TRUE(cells[5].empty()) << line;
    } else {
      ASSERT_EQ(cells[4], "1") << line;
      ++assembled_rows;
      EXPECT_FALSE(cells[5].empty()) << line;
    }
  }
  EXPECT_EQ(failed_rows, p.samples - p.assembled);
  EXPECT_EQ(assembled_rows, p.assembled);
}

// A pose the nominal machine cannot reach is reported as such, with no statistics, and
// does not disturb the other poses.
TEST(Study, PoseTheNominalMachineCannotReachIsReportedNotSampled) {
  const auto& b = model().bores();
  const double reach = (b[index(Bore::FrameB)] - b[index(Bore::FrameA)]).norm() +
                       (b[index(Bore::BoomD)] - b[index(Bore::BoomA)]).norm();
  const StudyResult r = run_study(model(), spec(ToleranceModel::Joint),
                                  {{reach + 5.0, model().reference_bucket_cyl_mm()}, reference_pose()},
                                  options(Method::MonteCarlo, 500));
  EXPECT_EQ(r.poses[0].nominal_status, PoseStatus::BoomDoesNotAssemble);
  EXPECT_EQ(r.poses[0].assembled, 0);
  EXPECT_EQ(r.poses[1].assembled, 500);
  const auto j = to_json(r);
  EXPECT_TRUE(j["poses"][0].contains("nominal_status"));
  EXPECT_FALSE(j["poses"][0].contains("joints"));
  EXPECT_TRUE(j["poses"][1].contains("joints"));
}

TEST(Study, DlmMethodReportsTheNominalAsTheMean) {
  const StudyResult r = run_study(model(), spec(ToleranceModel::Bore), {reference_pose()}, options(Method::Dlm, 0));
  const PoseResult& p = r.poses[0];
  for (int j = 0; j < kJointCount; ++j) {
    EXPECT_EQ(p.joints[j].mean, p.joints[j].nominal);
    EXPECT_EQ(p.joints[j].cov, p.dlm.joint_cov[j]);
  }
  EXPECT_NEAR(p.q99865.value - p.lift_capacity_kg.nominal, 3.0 * p.dlm.lift_capacity_std_kg, 1e-9);
  const auto j = to_json(r);
  EXPECT_EQ(j["method"], "dlm");
  EXPECT_FALSE(j["poses"][0].contains("plot_samples"));
}

TEST(Study, PerJointOverrideWidensThatJointOnly) {
  ToleranceSpec s = spec(ToleranceModel::Joint);
  s.joint_radius_mm[index(Joint::A)] = 0.4;
  const StudyResult r = run_study(model(), s, {reference_pose()}, options(Method::Dlm, 0));
  EXPECT_NEAR(std::sqrt(r.poses[0].dlm.joint_cov[index(Joint::A)](0, 0)), normal_sigma_mm(0.4, 0.95), 1e-12);
  EXPECT_NEAR(std::sqrt(r.poses[0].dlm.joint_cov[index(Joint::B)](0, 0)), normal_sigma_mm(0.2, 0.95), 1e-12);
}

TEST(Study, ErrorEllipseOfAnIsotropicNormal) {
  const double s = 0.1;
  const Ellipse e = error_ellipse(Eigen::Matrix2d::Identity() * s * s, 0.95);
  EXPECT_NEAR(e.a, 2.4477 * s, 1e-4);
  EXPECT_NEAR(e.b, 2.4477 * s, 1e-4);
  Eigen::Matrix2d c;
  c << 1.0, 0.9, 0.9, 1.0;
  const Ellipse t = error_ellipse(c, 0.9973);
  EXPECT_NEAR(t.angle_deg, 45.0, 1e-9);
  EXPECT_NEAR(t.a, std::sqrt(-2.0 * std::log(0.0027) * 1.9), 1e-9);
  EXPECT_NEAR(t.b, std::sqrt(-2.0 * std::log(0.0027) * 0.1), 1e-9);
}

TEST(Study, RejectsBadOptionsNamingTheValue) {
  StudyOptions o = options(Method::MonteCarlo, 0);
  try {
    run_study(model(), spec(ToleranceModel::Bore), {reference_pose()}, o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("samples = 0"), std::string::npos) << e.what();
  }
  o = options(Method::Qmc, 10);
  o.replicates = 16;
  EXPECT_THROW(run_study(model(), spec(ToleranceModel::Bore), {reference_pose()}, o), std::invalid_argument);
}

}  // namespace
}  // namespace zbar::tolerance
