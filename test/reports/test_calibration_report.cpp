// The calibration report: made from a real calibration of synthetic measurements through
// the calibration library (its document is the one `zbar calibrate --json` writes); the
// commands themselves are run only where the test is about them.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "page_checks.hpp"
#include "support/run_command.hpp"
#include "zbar/calibration/calibrate.hpp"
#include "zbar/calibration/calibration_json.hpp"
#include "zbar/calibration/prior.hpp"
#include "zbar/calibration/simulate.hpp"
#include "zbar/kinematics/machine_file.hpp"
#include "zbar/reports/report_folder.hpp"
#include "zbar/reports/calibration_report.hpp"
#include "zbar/reports/io.hpp"
#include "zbar/reports/page.hpp"

namespace fs = std::filesystem;
using namespace zbar::reports;
using namespace zbar::test;
using json = nlohmann::ordered_json;

namespace {

fs::path root_dir() { return fs::temp_directory_path() / ("zbar-test-calibration-report-" + std::to_string(::getpid())); }

class RemoveCalibrationTemporaries : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(root_dir(), ec);
  }
};
[[maybe_unused]] const ::testing::Environment* const remove_calibration_temporaries =
    ::testing::AddGlobalTestEnvironment(new RemoveCalibrationTemporaries);

fs::path fresh(const std::string& name) {
  const fs::path d = root_dir() / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

int zbar_run(const std::string& args, std::string& output) {
  const CommandResult r = run_zbar(args);
  output = r.out + r.err;
  return r.exit_code;
}

// What `zbar simulate-measurements --perturb-seed S --perturb-scale K` then `zbar calibrate
// --json` give, through the libraries: the measurements round-trip through their CSV text.
json calibrate_synthetic(std::uint64_t seed, double scale, zbar::calibration::SimulationOptions so,
                         const std::string& source) {
  namespace cal = zbar::calibration;
  const zbar::Model prior = zbar::default_model();
  const zbar::Model truth = zbar::Model::create(cal::perturb_machine(prior.machine(), seed, scale));
  so.seed = seed;
  const cal::MeasurementSet m = cal::parse_measurements(cal::to_csv(cal::simulate_measurements(truth, prior, so)), source);
  const cal::CalibrationSummary s = cal::calibrate(prior, m, cal::CalibrationOptions{});
  EXPECT_EQ(s.status, cal::CalibrationStatus::Converged) << s.message;
  return cal::to_json(s, m, prior);
}

const Table* table_named(const Page& page, const std::string& caption) {
  for (const Table* t : tables_of(page))
    if (t->caption == caption) return t;
  return nullptr;
}

// The calibration of one synthetic machine (points and angles, 6 poses), run once.
struct Calibrated {
  fs::path dir, report;
  json calibration;
};

const Calibrated& calibrated() {
  static const Calibrated c = [] {
    Calibrated r;
    r.dir = fresh("run");
    r.report = r.dir / "report";
    zbar::calibration::SimulationOptions so;
    so.poses = 6;
    so.angles = true;
    so.boom_offset_mm = 2.0;
    so.bucket_offset_mm = -1.0;
    r.calibration = calibrate_synthetic(3, 3.0, so, (r.dir / "m.csv").string());
    EXPECT_EQ(r.calibration["format"], zbar::calibration::kCalibrationFormat);
    CalibrationReportOptions ro;
    ro.source_name = (r.dir / "cal.json").string();  // as `zbar calibrate --json cal.json --report` names it
    write_calibration_report(r.calibration, r.report, ro);
    return r;
  }();
  return c;
}

}  // namespace

TEST(CalibrationReport, ARealCalibrationWritesEveryFigureValidAndThePageLinksResolve) {
  const Calibrated& c = calibrated();
  ASSERT_TRUE(fs::is_regular_file(c.report / "index.html"));
  const CalibrationReportOptions options;
  const Page page = build_calibration_page(c.calibration, options);
  const auto figures = figures_of(page);
  std::set<std::string> stems;
  for (const Figure* f : figures) stems.insert(f->stem);
  // Points and angles were measured: both kinds get their residual figures.
  for (const char* stem : {"residuals_mm", "residuals_mm_after", "residuals_deg", "residuals_deg_after", "length_shifts",
                           "length_std"})
    EXPECT_TRUE(stems.count(stem)) << stem;
  for (const Figure* f : figures) {
    FigureOptions o = options.figures;
    o.width_px = f->plot.width_px(options.figures);
    o.height_px = f->plot.height_px(options.figures);
    expect_figure_files(c.report / kFigureDirectory / f->stem, o);
  }
  expect_page_links_resolve(c.report);
  // No temporary left behind: the only hidden file is the list of the report's files.
  for (const auto& e : fs::recursive_directory_iterator(c.report))
    if (e.path().filename() != kReportManifest) {
      EXPECT_NE(e.path().filename().string()[0], '.') << e.path();
    }
  EXPECT_TRUE(fs::is_regular_file(c.report / kReportManifest));
}

TEST(CalibrationReport, TablesCarryTheCalibrationsNumbers) {
  const Calibrated& c = calibrated();
  const json& j = c.calibration;
  const Page page = build_calibration_page(j);
  const Table* lengths = table_named(page, "Link lengths (mm)");
  ASSERT_NE(lengths, nullptr);
  ASSERT_EQ(lengths->rows.size(), j["link_lengths_mm"].size());
  ASSERT_EQ(lengths->rows.size(), 14u);
  size_t i = 0;
  for (const auto& [key, L] : j["link_lengths_mm"].items()) {
    const auto& row = lengths->rows[i++];
    EXPECT_EQ(row[0], key);
    const double nominal = L["nominal"].get<double>(), estimate = L["estimate"].get<double>();
    EXPECT_NEAR(std::stod(row[1]), nominal, 5.1e-5) << key;
    EXPECT_NEAR(std::stod(row[2]), L["prior"].get<double>(), 5.1e-5) << key;
    EXPECT_NEAR(std::stod(row[3]), estimate, 5.1e-5) << key;
    EXPECT_NEAR(std::stod(row[4]), estimate - nominal, 5.1e-5) << key;
    EXPECT_NEAR(std::stod(row[5]), L["std"].get<double>(), 5.1e-5) << key;
    EXPECT_NEAR(std::stod(row[6]), L["prior_std"].get<double>(), 5.1e-5) << key;
    EXPECT_NEAR(std::stod(row[7]), L["tolerance_std"].get<double>(), 5.1e-5) << key;
    EXPECT_EQ(row[8], L["identified"].get<bool>() ? "yes" : "no") << key;
  }
  const Table* offsets = table_named(page, "Stroke-sensor offsets (true length = reading + offset)");
  ASSERT_NE(offsets, nullptr);
  ASSERT_EQ(offsets->rows.size(), 2u);
  EXPECT_NEAR(std::stod(offsets->rows[0][1]), j["sensor_offsets_mm"]["boom"]["estimate"].get<double>(), 5.1e-5);
  EXPECT_NEAR(std::stod(offsets->rows[1][2]), j["sensor_offsets_mm"]["bucket"]["std"].get<double>(), 5.1e-5);
  const Table* poses = table_named(page, "Residual RMS per pose");
  ASSERT_NE(poses, nullptr);
  ASSERT_EQ(poses->rows.size(), 6u);
  for (size_t p = 0; p < 6; ++p) {
    const json& P = j["poses"][p];
    EXPECT_EQ(poses->rows[p][0], P["pose"].get<std::string>());
    EXPECT_NEAR(std::stod(poses->rows[p][3]), P["rms_before"].get<double>(), 1e-3 * P["rms_before"].get<double>());
    EXPECT_NEAR(std::stod(poses->rows[p][4]), P["rms_after"].get<double>(), 1e-3 * P["rms_after"].get<double>());
  }
  // The pooled point RMS over all poses is the JSON's residual_rms_mm.
  double sq = 0.0;
  int n = 0;
  for (const json& P : j["poses"])
    for (const json& o : P["observations"])
      if (o["kind"] == "point")
        for (int k = 0; k < 2; ++k) {
          sq += std::pow(o["residual_after"][k].get<double>(), 2);
          ++n;
        }
  EXPECT_NEAR(std::sqrt(sq / n), j["residual_rms_mm"]["after"].get<double>(), 1e-9);
  // The written page shows the same cells as the page built here.
  const XmlDoc html(read_all(c.report / "index.html"));
  ASSERT_NE(html.doc, nullptr);
  const auto cells = html.values("//tr[td[1]='boom:A-F']/td");
  ASSERT_EQ(cells.size(), 9u);
  const std::vector<std::string>* af = nullptr;
  for (const auto& row : lengths->rows)
    if (row[0] == "boom:A-F") af = &row;
  ASSERT_NE(af, nullptr);
  for (size_t k = 0; k < cells.size(); ++k) EXPECT_EQ(cells[k], (*af)[k]) << k;
}

TEST(CalibrationReport, AnglesOnlyNameTheLengthsTheyCannotSee) {
  const fs::path dir = fresh("angles");
  zbar::calibration::SimulationOptions so;
  so.poses = 8;
  so.points = false;
  so.angles = true;
  const json j = calibrate_synthetic(5, 1.0, so, (dir / "m.csv").string());
  CalibrationReportOptions ro;
  ro.figures.pdf = false;
  write_calibration_report(j, dir / "report", ro);
  ASSERT_FALSE(j["unidentifiable"].empty());
  const Page page = build_calibration_page(j);
  const Table* unseen = table_named(page, "Directions the data cannot see");
  ASSERT_NE(unseen, nullptr);
  EXPECT_EQ(unseen->rows.size(), j["unidentifiable"].size());
  EXPECT_EQ(unseen->rows[0][2], j["unidentifiable"][0]["description"].get<std::string>());
  std::set<std::string> stems;
  for (const Figure* f : figures_of(page)) {
    stems.insert(f->stem);
    EXPECT_TRUE(fs::is_regular_file(dir / "report" / kFigureDirectory / (f->stem + ".png"))) << f->stem;
    EXPECT_FALSE(fs::exists(dir / "report" / kFigureDirectory / (f->stem + ".pdf"))) << f->stem;  // --no-pdf
  }
  EXPECT_TRUE(stems.count("residuals_deg"));
  EXPECT_FALSE(stems.count("residuals_mm"));  // no point rows: no mm figure
  expect_page_links_resolve(dir / "report");
}

TEST(CalibrationReport, AReportPathThatIsAFileIsRefusedBeforeAnyWork) {
  const fs::path dir = fresh("refused");
  std::ofstream(dir / "taken") << "x";
  std::string out;
  // The measurements do not even exist: the report path is checked first.
  EXPECT_EQ(zbar_run("calibrate " + (dir / "missing.csv").string() + " --out " + (dir / "a.toml").string() + " --report " +
                         (dir / "taken").string(),
                     out),
            2);
  EXPECT_NE(out.find("option --report"), std::string::npos) << out;
  EXPECT_NE(out.find("is not a directory"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir / "a.toml"));
}

TEST(CalibrationReport, AMissingKeyIsNamedWithTheSourceAndPointer) {
  json j = calibrated().calibration;
  CalibrationReportOptions o;
  o.source_name = "cal.json";
  j["link_lengths_mm"]["boom:A-F"].erase("std");
  try {
    build_calibration_page(j, o);
    ADD_FAILURE() << "no error";
  } catch (const CalibrationFormatError& e) {
    EXPECT_STREQ(e.what(), "cal.json: /link_lengths_mm/boom:A-F/std: missing");
  }
  j = calibrated().calibration;
  j["poses"][1]["observations"][0].erase("residual_after");
  EXPECT_THROW(build_calibration_page(j, o), CalibrationFormatError);
  j = calibrated().calibration;
  j.erase("sensor_offsets_mm");
  try {
    build_calibration_page(j, o);
    ADD_FAILURE() << "no error";
  } catch (const CalibrationFormatError& e) {
    EXPECT_STREQ(e.what(), "cal.json: /sensor_offsets_mm: missing");
  }
}

TEST(CalibrationReport, ZbarReportReplotsASavedCalibration) {
  const Calibrated& c = calibrated();
  write_file_atomically(c.dir / "cal.json", to_json_text(c.calibration));
  const fs::path out = fresh("replot") / "page";
  std::string log;
  ASSERT_EQ(zbar_run("report " + (c.dir / "cal.json").string() + " --out " + out.string(), log), 0) << log;
  EXPECT_EQ(read_all(out / "index.html"), read_all(c.report / "index.html"));
  expect_page_links_resolve(out);
}

TEST(CalibrationReport, ZbarCalibrateWritesTheDocumentAndThePageItself) {
  const fs::path dir = fresh("cli");
  std::string out;
  ASSERT_EQ(zbar_run("simulate-measurements --perturb-seed 3 --poses 4 --out " + (dir / "m.csv").string(), out), 0) << out;
  ASSERT_EQ(zbar_run("calibrate " + (dir / "m.csv").string() + " --out " + (dir / "a.toml").string() + " --json " +
                         (dir / "cal.json").string() + " --report " + (dir / "report").string() + " --no-pdf",
                     out),
            0)
      << out;
  EXPECT_NE(out.find("report written: " + (dir / "report" / "index.html").string()), std::string::npos) << out;
  const json j = json::parse(read_all(dir / "cal.json"));
  EXPECT_EQ(j["format"], zbar::calibration::kCalibrationFormat);
  EXPECT_EQ(j["measurements"], (dir / "m.csv").string());
  expect_page_links_resolve(dir / "report");
}
