// zbar compare's library: ratios B / A per pose and joint, poses matched by their lengths,
// and the page with both ellipses on one panel; then the command end to end.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "page_checks.hpp"
#include "support/run_command.hpp"
#include "zbar/reports/compare_report.hpp"
#include "zbar/reports/envelope.hpp"
#include "zbar/reports/io.hpp"

namespace zbar::reports {
namespace {

using json = nlohmann::ordered_json;

// A minimal study: `poses` as (boom, bucket), every joint with covariance scale * diag(1, 4)
// * 1e-2 mm^2 and a lift-capacity std of lift_std.
json study(const std::string& model, double scale, double lift_std, const std::vector<std::pair<double, double>>& poses) {
  json s;
  s["machine"] = "zbar-15t";
  s["method"] = "mc";
  s["model"] = model;
  s["samples"] = 1000;
  s["seed"] = 1;
  s["tolerance"] = {{"distribution", "normal"}, {"radius_mm", 0.2}, {"containment", 0.95}, {"truncated", false}};
  s["poses"] = json::array();
  for (auto [boom, bucket] : poses) {
    json joints = json::object();
    for (const char* j : {"A", "F", "I"})
      joints[j] = {{"cov", {{0.01 * scale, 0.0}, {0.0, 0.04 * scale}}},
                   {"std", {0.1 * std::sqrt(scale), 0.2 * std::sqrt(scale)}}};
    s["poses"].push_back({{"boom_cyl_mm", boom}, {"bucket_cyl_mm", bucket}, {"joints", joints},
                          {"lift_capacity_kg", {{"std", lift_std}}}});
  }
  return s;
}

TEST(CompareStudies, RatiosPerPoseAndJoint) {
  const json a = study("bore", 1.0, 4.0, {{1670.748, 1449.966}, {1175.0, 1200.0}});
  const json b = study("joint", 4.0, 2.0, {{1175.0, 1200.0}, {1670.748, 1449.966}, {2000.0, 1500.0}});
  const StudyComparison c = compare_studies(a, "a.json", b, "b.json");
  ASSERT_EQ(c.poses.size(), 2u);
  EXPECT_EQ(c.poses[0].pose_a, 1);
  EXPECT_EQ(c.poses[0].pose_b, 2);  // matched by lengths, not by position in the file
  EXPECT_EQ(c.poses[1].pose_b, 1);
  ASSERT_EQ(c.unmatched.size(), 1u);
  EXPECT_NE(c.unmatched[0].find("pose 3 of B"), std::string::npos) << c.unmatched[0];
  ASSERT_EQ(c.differences.size(), 1u);
  EXPECT_EQ(c.differences[0], "model: bore -> joint");
  for (const PoseComparison& p : c.poses) {
    EXPECT_DOUBLE_EQ(*p.lift_std_ratio, 0.5);
    ASSERT_EQ(p.joints.size(), 3u);
    for (const JointComparison& j : p.joints) {
      EXPECT_NEAR(*j.sigma_x_ratio, 2.0, 1e-12) << j.joint;
      EXPECT_NEAR(*j.sigma_y_ratio, 2.0, 1e-12) << j.joint;
      EXPECT_NEAR(*j.a9973_ratio, 2.0, 1e-12) << j.joint;
      EXPECT_NEAR(*j.b9973_ratio, 2.0, 1e-12) << j.joint;
      // 99.73%: sqrt(-2 ln 0.0027) sigma along the major axis (y, sigma 0.2 mm in A).
      EXPECT_NEAR(j.a9973_a, std::sqrt(-2.0 * std::log(1.0 - 0.9973)) * 0.2, 1e-12);
    }
  }
  const json j = to_json(c);
  EXPECT_NO_THROW(require_finite(j));
  EXPECT_DOUBLE_EQ(j["poses"][0]["joints"]["F"]["sigma_ratio"][1].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(j["poses"][0]["lift_capacity_std_ratio"].get<double>(), 0.5);
  const std::string text = to_text(c);
  EXPECT_NE(text.find("ratio 0.500"), std::string::npos) << text;
  EXPECT_NE(text.find("not compared: pose 3 of B"), std::string::npos) << text;
}

TEST(CompareStudies, BadInputIsNamed) {
  json a = study("bore", 1.0, 4.0, {{1670.748, 1449.966}});
  json b = a;
  b["poses"][0].erase("bucket_cyl_mm");
  try {
    compare_studies(a, "a.json", b, "b.json");
    FAIL();
  } catch (const CompareFormatError& e) {
    EXPECT_NE(std::string(e.what()).find("b.json: /poses/0/bucket_cyl_mm: missing"), std::string::npos) << e.what();
  }
  const json far = study("bore", 1.0, 4.0, {{1800.0, 1449.966}});
  EXPECT_THROW(compare_studies(a, "a.json", far, "far.json"), std::invalid_argument);
}

TEST(CompareStudies, PageHasBothEllipsesOnOnePanel) {
  const json a = study("bore", 1.0, 4.0, {{1670.748, 1449.966}, {1175.0, 1200.0}});
  const json b = study("joint", 4.0, 2.0, {{1670.748, 1449.966}, {1175.0, 1200.0}});
  const StudyComparison c = compare_studies(a, "a.json", b, "b.json");
  const Page page = build_compare_page(c);
  const auto figures = figures_of(page);
  ASSERT_EQ(figures.size(), 1u);  // the first pose only
  EXPECT_EQ(figures[0]->stem, "pose1-ellipses");
  ASSERT_EQ(figures[0]->plot.panels.size(), 3u);
  const auto& panel = std::get<XYPlot>(figures[0]->plot.panels[0]);
  ASSERT_EQ(panel.curves.size(), 2u);
  // B's outline is twice A's.
  double ra = 0, rb = 0;
  for (std::size_t k = 0; k < panel.curves[0].x.size(); ++k) {
    ra = std::max(ra, std::hypot(panel.curves[0].x[k], panel.curves[0].y[k]));
    rb = std::max(rb, std::hypot(panel.curves[1].x[k], panel.curves[1].y[k]));
  }
  EXPECT_NEAR(rb / ra, 2.0, 1e-9);
  EXPECT_EQ(figures_of(build_compare_page(c, true)).size(), 2u);
}

TEST(CompareCommand, TwoRealStudiesEndToEnd) {
  test::TempDir dir;
  const std::string zbar = ZBAR_EXE;
  const auto a = dir.path() / "a.json", b = dir.path() / "b.json", cj = dir.path() / "c.json";
  ASSERT_EQ(test::run_command(zbar + " study --samples 300 --grid 1x2 --plot-samples 0 --json " + a.string()).exit_code, 0);
  ASSERT_EQ(test::run_command(zbar + " study --samples 300 --grid 1x2 --plot-samples 0 --radius 0.4 --json " + b.string())
                .exit_code,
            0);
  const test::CommandResult r = test::run_command(zbar + " compare " + a.string() + " " + b.string() + " --json " +
                                                  cj.string() + " --report " + (dir.path() / "r").string() + " --no-pdf");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("tolerance radius_mm: 0.2 -> 0.4"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("wrote " + cj.string()), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("report written: "), std::string::npos) << r.out;
  // Doubling every zone doubles every sigma to first order: the ratios sit near 2.
  const json c = json::parse(test::read_text(cj));
  for (const auto& [name, j] : c["poses"][0]["joints"].items())
    EXPECT_NEAR(j["sigma_ratio"][0].get<double>(), 2.0, 0.05) << name;
  test::expect_page_links_resolve(dir.path() / "r");
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "r" / "figures" / "pose1-ellipses.png"));
  EXPECT_EQ(test::run_command(zbar + " compare " + a.string() + " " + (dir.path() / "missing.json").string()).exit_code, 2);
}

}  // namespace
}  // namespace zbar::reports
