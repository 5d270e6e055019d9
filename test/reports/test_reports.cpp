#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <set>
#include <sstream>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <gtest/gtest.h>

#include "support/run_command.hpp"
#include <libxml/parser.h>
#include <libxml/tree.h>
#include <libxml/xpath.h>
#include <png.h>
#include <sys/wait.h>
#include <unistd.h>

#include "page_checks.hpp"
#include "zbar/tolerance/study_json.hpp"
#include "synthetic_study.hpp"
#include "zbar/kinematics/machine_file.hpp"
#include "zbar/reports/envelope.hpp"
#include "zbar/reports/figures.hpp"
#include "zbar/reports/io.hpp"
#include "zbar/reports/page.hpp"
#include "zbar/reports/study_report.hpp"

namespace fs = std::filesystem;
using namespace zbar;
using namespace zbar::reports;
using json = nlohmann::ordered_json;
using namespace zbar::test;

namespace {

fs::path temp_root() { return fs::temp_directory_path() / ("zbar-test-reports-" + std::to_string(::getpid())); }

// Removes every directory the tests made once they have all run.
class RemoveTemporaries : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(temp_root(), ec);
  }
};
[[maybe_unused]] const ::testing::Environment* const remove_temporaries =
    ::testing::AddGlobalTestEnvironment(new RemoveTemporaries);

fs::path fresh_dir(const std::string& name) {
  const fs::path d = temp_root() / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

const Model& reference_model() {
  static const Model m = default_model();
  return m;
}

const json& reference_study() {
  static const json s = test::synthetic_study(reference_model());
  return s;
}

}  // namespace

// ---- envelope ----

TEST(Envelope, EllipseOfADiagonalCovarianceHasTheChiSquareRadius) {
  Eigen::Matrix2d cov;
  cov << 4.0, 0.0, 0.0, 1.0;
  const Ellipse e = ellipse_from_covariance(cov, 0.95);
  const double k = std::sqrt(-2.0 * std::log(0.05));  // 2.4477
  EXPECT_NEAR(e.a, 2.0 * k, 1e-12);
  EXPECT_NEAR(e.b, k, 1e-12);
  EXPECT_NEAR(e.angle_deg, 0.0, 1e-9);
}

TEST(Envelope, EllipseFollowsARotatedCovariance) {
  const double t = 30.0 * std::numbers::pi / 180.0;
  Eigen::Matrix2d R;
  R << std::cos(t), -std::sin(t), std::sin(t), std::cos(t);
  const Eigen::Matrix2d cov = R * Eigen::Vector2d(9.0, 0.25).asDiagonal() * R.transpose();
  const Ellipse e = ellipse_from_covariance(cov, 0.9973);
  const double k = std::sqrt(-2.0 * std::log(1.0 - 0.9973));
  EXPECT_NEAR(e.a, 3.0 * k, 1e-9);
  EXPECT_NEAR(e.b, 0.5 * k, 1e-9);
  EXPECT_NEAR(e.angle_deg, 30.0, 1e-9);
  // The outline satisfies x^T cov^-1 x = k^2.
  for (const Eigen::Vector2d& q : ellipse_outline(Eigen::Vector2d::Zero(), e, 36))
    EXPECT_NEAR(q.dot(cov.inverse() * q), k * k, 1e-9);
}

TEST(Envelope, EllipseRejectsBadInput) {
  Eigen::Matrix2d cov = Eigen::Matrix2d::Identity();
  EXPECT_THROW(ellipse_from_covariance(cov, 1.0), std::invalid_argument);
  cov(0, 1) = 0.5;
  EXPECT_THROW(ellipse_from_covariance(cov, 0.95), std::invalid_argument);  // not symmetric
  cov << 1.0, 2.0, 2.0, 1.0;
  EXPECT_THROW(ellipse_from_covariance(cov, 0.95), std::invalid_argument);  // indefinite
}

TEST(Envelope, ConvexHullKeepsOnlyTheCorners) {
  std::vector<double> x{0, 1, 1, 0, 0.5, 0.2, 0.5}, y{0, 0, 1, 1, 0.5, 0.7, 0.0};
  const auto hull = convex_hull(x, y);
  ASSERT_EQ(hull.size(), 4u);
  double area = 0.0;  // shoelace: counter-clockwise gives +1
  for (size_t i = 0; i < hull.size(); ++i) {
    const auto& a = hull[i];
    const auto& b = hull[(i + 1) % hull.size()];
    area += 0.5 * (a.x() * b.y() - b.x() * a.y());
  }
  EXPECT_NEAR(area, 1.0, 1e-12);
}

TEST(Envelope, RadialDensityIsRayleighWhenIsotropicAndIntegratesToOne) {
  const double s = 0.3;
  const Eigen::Matrix2d cov = s * s * Eigen::Matrix2d::Identity();
  for (double r : {0.1, 0.3, 0.7})
    EXPECT_NEAR(radial_density(Eigen::Vector2d::Zero(), cov, r), r / (s * s) * std::exp(-r * r / (2 * s * s)), 1e-12);
  Eigen::Matrix2d c2;
  c2 << 0.5, 0.2, 0.2, 0.1;
  double integral = 0.0;
  const double h = 1e-3;
  for (double r = 0.5 * h; r < 6.0; r += h) integral += radial_density(Eigen::Vector2d(0.3, -0.2), c2, r) * h;
  EXPECT_NEAR(integral, 1.0, 1e-6);
}

// ---- figures ----

TEST(Figures, EveryPanelKindRendersToValidPngSvgAndPdf) {
  const fs::path dir = fresh_dir("panels");
  FigureOptions o;
  o.width_px = 640;
  o.height_px = 480;
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  XYPlot xy;
  xy.title = "scatter";
  xy.x_label = "x (mm)";
  xy.y_label = "y (mm)";
  xy.equal_aspect = true;
  Points pts;
  for (int i = 0; i < 500; ++i) {
    pts.x.push_back(n(rng));
    pts.y.push_back(0.3 * n(rng));
  }
  pts.label = "samples";
  xy.points.push_back(pts);
  Histogram h;
  h.title = "histogram";
  h.x_label = "x (mm)";
  h.y_label = "density (1/mm)";
  h.values = pts.x;
  h.overlays.push_back(normal_density_curve(0.0, 1.0, -4.0, 4.0, "N(0,1)"));
  h.marker = 0.0;
  h.marker_label = "nominal";
  const BarChart bars = pareto_chart("pareto", {{"boom:F", 0.5}, {"frame:A", 0.3}, {"bucket:I", 0.15}, {"bell_crank:G", 0.05}}, 3);
  ASSERT_EQ(bars.categories.size(), 4u);  // three and "other"
  EXPECT_EQ(bars.categories.back(), "other");
  ErrorBarChart eb{"shifts", "shift (mm)", {"boom:A-F", "boom:A-D"}, {0.5, -0.2}, {0.1, 0.3}, "calibrated ± 2σ", 0.0, {0.4, 0.4}, "tolerance ± 1σ"};
  HeatMap hm{"map", "boom (mm)", "bucket (mm)", "σ (kg)", {1.0, 2.0, 3.0}, {10.0, 20.0},
             {{1.0, 2.0, std::numeric_limits<double>::quiet_NaN()}, {3.0, 4.0, 5.0}}, true, 3, std::nullopt, std::nullopt};
  int k = 0;
  for (const Panel& p : std::vector<Panel>{xy, h, bars, eb, hm}) {
    Plot plot;
    plot.panels.push_back(p);
    const fs::path stem = dir / ("panel" + std::to_string(k++));
    const auto files = render_plot(plot, stem, o);
    EXPECT_EQ(files.size(), 3u);
    expect_figure_files(stem, o);
  }
  Plot grid;
  grid.columns = 2;
  grid.panels = {xy, h, bars};
  render_plot(grid, dir / "grid", o);
  expect_figure_files(dir / "grid", o);
  // Nothing but the figures: no temporary left behind.
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_NE(e.path().filename().string()[0], '.') << e.path();
}

TEST(Figures, BadDataIsRefusedAndLeavesNoFile) {
  const fs::path dir = fresh_dir("bad");
  XYPlot xy;
  xy.points.push_back(Points{{0.0, std::nan("")}, {1.0, 2.0}, "", Color::Grey, 0.5});
  Plot plot;
  plot.panels.push_back(xy);
  EXPECT_THROW(render_plot(plot, dir / "nan", FigureOptions{}), std::invalid_argument);
  EXPECT_TRUE(fs::is_empty(dir));
  EXPECT_THROW(render_plot(Plot{}, dir / "empty", FigureOptions{}), std::invalid_argument);
  EXPECT_THROW(render_plot(plot, dir / "missing" / "x", FigureOptions{}), std::runtime_error);
  FigureOptions none;
  none.png = none.svg = none.pdf = false;
  EXPECT_THROW(none.validate(), std::invalid_argument);
}

// The pixels of a PNG file as 8-bit RGB (libpng's simplified reader); empty when unreadable.
std::vector<unsigned char> png_rgb(const fs::path& file, unsigned* width = nullptr) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, file.c_str())) return {};
  image.format = PNG_FORMAT_RGB;
  std::vector<unsigned char> rgb(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, rgb.data(), 0, nullptr)) return {};
  if (width) *width = image.width;
  return rgb;
}

std::string file_bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(Figures, PngCompressionChangesTheBytesNotThePixels) {
  const fs::path dir = fresh_dir("png-compression");
  Plot plot;
  plot.columns = 2;
  XYPlot xy;
  xy.title = "scatter";
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  Points pts;
  for (int i = 0; i < 300; ++i) {
    pts.x.push_back(n(rng));
    pts.y.push_back(n(rng));
  }
  xy.points.push_back(pts);
  plot.panels.push_back(xy);
  plot.panels.push_back(HeatMap{"map", "boom (mm)", "bucket (mm)", "σ (kg)", {1.0, 2.0, 3.0}, {10.0, 20.0},
                                {{1.0, 2.0, 2.5}, {3.0, 4.0, 5.0}}, true, 3, std::nullopt, std::nullopt});
  FigureOptions cairo_bytes;
  cairo_bytes.svg = cairo_bytes.pdf = false;
  cairo_bytes.png_compression = -1;
  FigureOptions fast = cairo_bytes;
  fast.png_compression = 2;
  render_plot(plot, dir / "cairo", cairo_bytes);
  render_plot(plot, dir / "fast", fast);
  unsigned width = 0;
  const std::vector<unsigned char> a = png_rgb(dir / "cairo.png", &width), b = png_rgb(dir / "fast.png");
  EXPECT_EQ(width, static_cast<unsigned>(plot.width_px(fast)));
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a.size(), static_cast<size_t>(plot.width_px(fast)) * static_cast<size_t>(plot.height_px(fast)) * 3);
  EXPECT_TRUE(a == b) << "the zlib level must not change a pixel";
  EXPECT_NE(file_bytes(dir / "cairo.png"), file_bytes(dir / "fast.png"));
  // Something is drawn on the white background.
  EXPECT_NE(std::count(a.begin(), a.end(), static_cast<unsigned char>(255)), static_cast<std::ptrdiff_t>(a.size()));

  for (int level : {-2, 10}) {
    FigureOptions bad;
    bad.png_compression = level;
    std::string why;
    EXPECT_FALSE(bad.IsValid(&why));
    EXPECT_NE(why.find("png_compression " + std::to_string(level)), std::string::npos) << why;
  }
}

TEST(Figures, RenderPlotsWritesWhatRenderPlotWritesAndStopsAtABadPlot) {
  const fs::path one = fresh_dir("render-one"), many = fresh_dir("render-many");
  std::vector<Plot> plots(3);
  for (int k = 0; k < 3; ++k) {
    Histogram h;
    h.title = "histogram " + std::to_string(k);
    for (int i = 0; i < 200; ++i) h.values.push_back(std::sin(0.37 * i * (k + 1)));
    plots[static_cast<size_t>(k)].panels.push_back(h);
  }
  FigureOptions o;
  o.pdf = false;
  std::vector<std::pair<const Plot*, fs::path>> jobs;
  for (size_t k = 0; k < plots.size(); ++k) {
    render_plot(plots[k], one / ("p" + std::to_string(k)), o);
    jobs.emplace_back(&plots[k], many / ("p" + std::to_string(k)));
  }
  render_plots(jobs, o);
  // The PNGs byte for byte; cairo numbers the SVG's surfaces over the process, so those are checked as figures.
  for (size_t k = 0; k < plots.size(); ++k) {
    const std::string name = "p" + std::to_string(k);
    EXPECT_EQ(file_bytes(one / (name + ".png")), file_bytes(many / (name + ".png"))) << name;
    expect_figure_files(many / name, o);
  }
  // A bad plot in the middle: its error, after the PNG before it is whole; nothing of it or after.
  const fs::path bad = fresh_dir("render-bad");
  XYPlot nan_plot;
  nan_plot.points.push_back(Points{{0.0, std::nan("")}, {1.0, 2.0}, "", Color::Grey, 0.5});
  Plot broken;
  broken.panels.push_back(nan_plot);
  EXPECT_THROW(render_plots({{&plots[0], bad / "a"}, {&broken, bad / "b"}, {&plots[1], bad / "c"}}, o), std::invalid_argument);
  EXPECT_EQ(file_bytes(bad / "a.png"), file_bytes(one / "p0.png"));
  EXPECT_FALSE(fs::exists(bad / "b.png"));
  EXPECT_FALSE(fs::exists(bad / "c.png"));
  for (const auto& e : fs::directory_iterator(bad)) EXPECT_NE(e.path().filename().string()[0], '.') << e.path();
}

// ---- page ----

TEST(Page, EscapesTextAndRendersWellFormedXml) {
  EXPECT_EQ(html_escape("a<b & \"c\" 'd'>"), "a&lt;b &amp; &quot;c&quot; &#39;d&#39;&gt;");
  Page page;
  page.title = "<script>alert(1)</script>";
  Section s;
  s.heading = "A & B";
  s.blocks.emplace_back(Paragraph{"x < y"});
  s.blocks.emplace_back(Table{"t", {"k", "v"}, {{"<", ">"}}, "note &"});
  page.sections.push_back(s);
  page.sections.push_back(s);
  const std::string html = render_html(page, FigureOptions{});
  EXPECT_EQ(html.find("<script>"), std::string::npos);
  const XmlDoc d(html);
  ASSERT_NE(d.doc, nullptr);
  EXPECT_EQ(d.values("//td")[0], "<");
  EXPECT_EQ(d.values("//h1")[0], page.title);
}

TEST(Page, RefusesBadStemsAndRaggedTables) {
  Page page;
  Section s;
  s.blocks.emplace_back(Table{"t", {"k", "v"}, {{"only one"}}, ""});
  page.sections.push_back(s);
  EXPECT_THROW(render_html(page, FigureOptions{}), std::invalid_argument);
  Plot plot;
  plot.panels.emplace_back(XYPlot{});
  page.sections[0].blocks = {Figure{"../escape", "", plot}};
  EXPECT_THROW(render_html(page, FigureOptions{}), std::invalid_argument);
  page.sections[0].blocks = {Figure{"same", "", plot}, Figure{"same", "", plot}};
  EXPECT_THROW(render_html(page, FigureOptions{}), std::invalid_argument);
}

// ---- the study report ----

TEST(StudyReport, WritesEveryFigureValidAndThePageLinksResolve) {
  const fs::path dir = fresh_dir("study");
  write_study_report(reference_study(), reference_model(), dir);
  const Page page = build_study_page(reference_study(), reference_model());
  const auto figures = figures_of(page);
  // Linkage, 9 joint panels, 9 probability plots, lift, forces, links, 3 Pareto, 2 grid maps.
  EXPECT_EQ(figures.size(), 1u + 9u + 9u + 3u + 3u + 2u);
  for (const Figure* f : figures) {
    FigureOptions o;
    o.width_px = f->plot.width_px(o);
    o.height_px = f->plot.height_px(o);
    expect_figure_files(dir / "figures" / f->stem, o);
  }
  expect_page_links_resolve(dir);
  // The written page is the rendered page, so comparing rendered pages compares files.
  EXPECT_EQ(read_all(dir / "index.html"), render_html(page, FigureOptions{}));
}

TEST(StudyReport, TablesCarryTheStudysNumbers) {
  const Page page = build_study_page(reference_study(), reference_model());
  const auto tables = tables_of(page);
  const Table* spread = nullptr;
  for (const Table* t : tables)
    if (t->caption.rfind("Joint positions and spread", 0) == 0) spread = t;
  ASSERT_NE(spread, nullptr);
  ASSERT_EQ(spread->rows.size(), 9u);
  const json& F = reference_study()["poses"][0]["joints"]["F"];
  const auto& row = spread->rows[5];
  EXPECT_EQ(row[0], "F");
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", std::sqrt(F["cov"][0][0].get<double>()));
  EXPECT_EQ(row[5], buf);
  std::snprintf(buf, sizeof buf, "%.4g", std::sqrt(F["cov"][1][1].get<double>()));
  EXPECT_EQ(row[6], buf);
  // MC and DLM agree to first order here (the samples are linear), within sampling error.
  EXPECT_NEAR(std::stod(row[10]), 1.0, 0.05);
  // Frame joints: sigma = r / 2.4477 per axis (bore model: two bores, but frame joints are
  // the frame's bores only, so the same sigma).
  const auto& rowA = spread->rows[0];
  EXPECT_NEAR(std::stod(rowA[8]), 0.2 / std::sqrt(-2.0 * std::log(0.05)), 1e-3);
}

TEST(StudyReport, ReplottingASavedStudyReproducesTheTablesAndThePage) {
  const fs::path saved = fresh_dir("replot") / "study.json";
  write_file_atomically(saved, to_json_text(reference_study()));
  const json loaded = json::parse(read_all(saved));
  const Page a = build_study_page(reference_study(), reference_model());
  const Page b = build_study_page(loaded, reference_model());
  const auto ta = tables_of(a), tb = tables_of(b);
  ASSERT_EQ(ta.size(), tb.size());
  for (size_t i = 0; i < ta.size(); ++i) EXPECT_EQ(*ta[i], *tb[i]) << ta[i]->caption;
  EXPECT_EQ(render_html(b, FigureOptions{}), render_html(a, FigureOptions{}));
}

TEST(StudyReportInput, MissingKeysAreNamedWithTheFileAndPointer) {
  json s = reference_study();
  s["poses"][0].erase("joints");
  StudyReportOptions o;
  o.source_name = "broken.json";
  try {
    build_study_page(s, reference_model(), o);
    FAIL() << "no error";
  } catch (const StudyFormatError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.json: /poses/0/joints: missing"), std::string::npos) << e.what();
  }
  s = reference_study();
  s["poses"][1]["joints"]["F"]["cov"] = "oops";
  EXPECT_THROW(build_study_page(s, reference_model(), o), StudyFormatError);
  s = reference_study();
  s.erase("machine");
  EXPECT_THROW(build_study_page(s, reference_model(), o), StudyFormatError);
}

TEST(StudyReportInput, APoseThatDoesNotAssembleIsListedNotDetailed) {
  json s = reference_study();
  // As the engine writes a pose whose nominal linkage does not assemble.
  json broken = {{"boom_cyl_mm", s["poses"][0]["boom_cyl_mm"]}, {"bucket_cyl_mm", 9999.0}, {"assembled_fraction", 0.0},
                 {"nominal_status", "the bell crank does not assemble"}};
  s["poses"].insert(s["poses"].begin(), broken);
  const Page page = build_study_page(s, reference_model());
  const Table* grid = tables_of(page)[1];
  ASSERT_EQ(grid->rows.size(), s["poses"].size());
  EXPECT_EQ(grid->rows[0][3], "does not assemble: the bell crank does not assemble");
  // The detailed section is the first pose that assembles.
  EXPECT_EQ(page.sections.back().heading.rfind("Pose 2:", 0), 0u) << page.sections.back().heading;
  EXPECT_NO_THROW(render_html(page, FigureOptions{}));
}

TEST(StudyReportInput, APoseWithoutLiftCapacityKeepsItsOtherTables) {
  json s = reference_study();
  // As the engine writes a pose where the payload cannot be lifted.
  s["poses"][0]["lift_capacity_kg"] = nullptr;
  s["poses"][0]["dlm"]["lift_capacity_kg"] = nullptr;
  const Page page = build_study_page(s, reference_model());
  for (const Table* t : tables_of(page)) EXPECT_NE(t->caption.rfind("Lift capacity", 0), 0u);
  EXPECT_EQ(tables_of(page)[1]->rows[0][6], "—");
  for (const Figure* f : figures_of(page)) EXPECT_NE(f->stem, "pose1-lift-capacity");
}

TEST(StudyReportInput, EveryPoseCanBeDetailedWithUniqueFigureNames) {
  StudyReportOptions o;
  o.detailed_poses = DetailedPoses::All;
  const Page page = build_study_page(reference_study(), reference_model(), o);
  EXPECT_EQ(page.sections.size(), 2u + reference_study()["poses"].size());
  EXPECT_NO_THROW(render_html(page, FigureOptions{}));  // throws on a repeated stem
}

TEST(StudyReportInput, AnotherMachineIsDetected) {
  Machine m = reference_model().machine();
  m.joints[index(Joint::F)].x() += 5.0;
  m.bores = m.nominal_bores();
  const Model other = Model::create(m);
  EXPECT_THROW(build_study_page(reference_study(), other), StudyMachineMismatch);
}

TEST(StudyReportInput, ALinearisedStudyWithoutSamplesStillGetsAPage) {
  test::SyntheticStudyOptions so;
  so.dlm_only = true;
  so.samples = 10;
  so.grid = 2;
  const json s = test::synthetic_study(reference_model(), so);
  const Page page = build_study_page(s, reference_model());
  // No probability plots, histograms or hulls; the ellipses and tables remain.
  for (const Figure* f : figures_of(page)) EXPECT_EQ(f->stem.find("probability"), std::string::npos);
  const std::string html = render_html(page, FigureOptions{});
  EXPECT_NE(html.find("no plot_samples"), std::string::npos);
  const fs::path dir = fresh_dir("dlm");
  FigureOptions fo;
  fo.pdf = false;
  fo.svg = false;
  StudyReportOptions ro;
  ro.figures = fo;
  write_study_report(s, reference_model(), dir, ro);
  expect_page_links_resolve(dir);
}

// ---- the command ----

namespace {
int run_zbar(const std::string& args, std::string& output) {
  const zbar::test::CommandResult r = zbar::test::run_zbar(args);
  output = r.out + r.err;
  return r.exit_code;
}
}  // namespace

TEST(ReportCommand, BadStudyFilesExitTwoNamingTheFile) {
  const fs::path dir = fresh_dir("cli");
  std::string out;
  EXPECT_EQ(run_zbar("report " + (dir / "absent.json").string() + " --out " + (dir / "r").string(), out), 2);
  EXPECT_NE(out.find("absent.json"), std::string::npos) << out;
  write_file_atomically(dir / "bad.json", "{\"machine\": \"zbar-15t\",\n \"poses\": [1, }\n");
  EXPECT_EQ(run_zbar("report " + (dir / "bad.json").string() + " --out " + (dir / "r").string(), out), 2);
  EXPECT_NE(out.find("bad.json:2"), std::string::npos) << out;
  // A document that does not say what it is, or says something else, is refused by name.
  write_file_atomically(dir / "noformat.json", "{\"machine\": \"zbar-15t\", \"poses\": []}\n");
  EXPECT_EQ(run_zbar("report " + (dir / "noformat.json").string() + " --out " + (dir / "r").string(), out), 2);
  EXPECT_NE(out.find("noformat.json: /format: missing"), std::string::npos) << out;
  write_file_atomically(dir / "other.json", "{\"format\": \"zbar.calibration-plan/1\"}\n");
  EXPECT_EQ(run_zbar("report " + (dir / "other.json").string() + " --out " + (dir / "r").string(), out), 2);
  EXPECT_NE(out.find("other.json: /format: 'zbar.calibration-plan/1'"), std::string::npos) << out;
  write_file_atomically(dir / "nojoints.json", "{\"format\": \"zbar.study/1\", \"machine\": \"zbar-15t\", \"method\": \"mc\", \"poses\": [{\"boom_cyl_mm\": 1600, \"bucket_cyl_mm\": 1500}]}\n");
  EXPECT_EQ(run_zbar("report " + (dir / "nojoints.json").string() + " --out " + (dir / "r").string(), out), 2);
  EXPECT_NE(out.find("nojoints.json: /poses/0/joints: missing"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir / "r" / "index.html"));
  write_file_atomically(dir / "file", "x");
  EXPECT_EQ(run_zbar("report " + (dir / "nojoints.json").string() + " --out " + (dir / "file").string(), out), 2);
  EXPECT_NE(out.find("--out"), std::string::npos) << out;
}

TEST(ReportCommand, ReplotsASavedStudy) {
  const fs::path dir = fresh_dir("cli-ok");
  test::SyntheticStudyOptions so;
  so.samples = 300;
  so.grid = 2;
  write_file_atomically(dir / "study.json", to_json_text(test::synthetic_study(reference_model(), so)));
  std::string out;
  ASSERT_EQ(run_zbar("report " + (dir / "study.json").string() + " --out " + (dir / "r").string() + " --no-pdf", out), 0) << out;
  expect_page_links_resolve(dir / "r");
  EXPECT_FALSE(fs::exists(dir / "r" / "figures" / "pose1-linkage.pdf"));
  expect_png(dir / "r" / "figures" / "pose1-linkage.png", 900, 720);
}

// ---- the tolerance engine's own output ----

TEST(ReferenceStudy, TheEnginesStudyReportsAndAgreesWithTheReportsEllipses) {
  const fs::path file = fs::path(ZBAR_EXAMPLES_DIR) / "studies" / "reference-joint-10k.json";
  const json s = json::parse(read_all(file));
  StudyReportOptions o;
  o.source_name = file.filename().string();
  const Page page = build_study_page(s, reference_model(), o);
  // Every joint gets its distribution panel and its probability plot from the stored samples.
  int joint_panels = 0, probability_plots = 0;
  for (const Figure* f : figures_of(page)) {
    joint_panels += f->stem.rfind("pose1-joint-", 0) == 0;
    probability_plots += f->stem.find("-probability-") != std::string::npos;
  }
  EXPECT_EQ(joint_panels, 9);
  EXPECT_EQ(probability_plots, 9);
  // The engine's ellipses (the one definition, zbar::error_ellipse, which the report also uses
  // for the DLM overlay) agree with an independent eigen-decomposition of the saved covariance.
  for (const auto& [name, j] : s["poses"][0]["joints"].items()) {
    Eigen::Matrix2d cov;
    cov << j["cov"][0][0].get<double>(), j["cov"][0][1].get<double>(), j["cov"][1][0].get<double>(), j["cov"][1][1].get<double>();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
    for (const auto& [key, p] : {std::pair{"ellipse95", 0.95}, std::pair{"ellipse9973", 0.9973}}) {
      const double k2 = -2.0 * std::log(1.0 - p);
      const Eigen::Vector2d major = eig.eigenvectors().col(1);
      Ellipse e;
      e.a = std::sqrt(k2 * eig.eigenvalues()(1));
      e.b = std::sqrt(k2 * std::max(eig.eigenvalues()(0), 0.0));
      e.angle_deg = std::atan2(major.y(), major.x()) * 180.0 / std::numbers::pi;
      EXPECT_NEAR(e.a, j[key]["a"].get<double>(), 1e-9 * e.a) << name << " " << key;
      EXPECT_NEAR(e.b, j[key]["b"].get<double>(), 1e-9 * e.a) << name << " " << key;
      if (e.a > 1.01 * e.b) {  // the orientation is defined only for a non-circular ellipse
        const double d = std::remainder(e.angle_deg - j[key]["angle_deg"].get<double>(), 180.0);
        EXPECT_NEAR(d, 0.0, 1e-6) << name << " " << key;
      }
    }
  }
  // The lift-capacity table shows the engine's numbers.
  for (const Table* t : tables_of(page))
    if (t->caption.rfind("Lift capacity", 0) == 0) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.3f", s["poses"][0]["lift_capacity_kg"]["std"].get<double>());
      EXPECT_EQ(t->rows[2][1], buf);
    }
}

namespace zbar::reports {
namespace {

// The stroke maps' cells lie over the strokes, and the settings say how many stored samples a
// scatter panel shows.
TEST(StudyPageText, StrokeMapsCoverTheStrokeAndScatterCountsAreTheStoredOnes) {
  const Model model = default_model();
  test::SyntheticStudyOptions so;
  so.samples = 500;
  const Page page = build_study_page(test::synthetic_study(model, so), model);
  int maps = 0;
  for (const Figure* f : figures_of(page))
    if (f->stem.rfind("grid-", 0) == 0) {
      const auto& m = std::get<HeatMap>(f->plot.panels.at(0));
      ASSERT_TRUE(m.x_bounds && m.y_bounds);
      EXPECT_EQ((*m.x_bounds)[0], 1175.0);
      EXPECT_EQ((*m.x_bounds)[1], 2185.0);
      EXPECT_EQ((*m.y_bounds)[0], 1200.0);
      EXPECT_EQ((*m.y_bounds)[1], 1980.0);
      ++maps;
    }
  EXPECT_EQ(maps, 2);
  bool found = false;
  for (const Table* t : tables_of(page))
    for (const auto& row : t->rows)
      if (row.size() == 2 && row[0] == "scatter points per joint panel") {
        found = true;
        EXPECT_NE(row[1].find(" of the "), std::string::npos) << row[1];
        EXPECT_EQ(row[1].find("3000"), std::string::npos) << row[1];
      }
  EXPECT_TRUE(found);
}

}  // namespace
}  // namespace zbar::reports

namespace zbar::reports {
namespace {

// A page needs of every pose it does not detail only that pose's summary
// (tolerance::keep_pose_summary): the page of the reduced document is the whole one's, which
// is what lets zbar report and zbar study --report hold summaries instead of whole poses.
TEST(StudyPageText, SummariesOfTheUndetailedPosesGiveTheSamePage) {
  const Model model = default_model();
  test::SyntheticStudyOptions so;
  so.samples = 300;
  const nlohmann::ordered_json whole = test::synthetic_study(model, so);
  nlohmann::ordered_json reduced = whole;
  for (std::size_t p = 1; p < reduced["poses"].size(); ++p) tolerance::keep_pose_summary(reduced["poses"][p]);
  ASSERT_LT(reduced.dump().size() * 2, whole.dump().size());
  const FigureOptions fo;
  EXPECT_EQ(render_html(build_study_page(reduced, model), fo), render_html(build_study_page(whole, model), fo));
}

}  // namespace
}  // namespace zbar::reports

namespace zbar::reports {
namespace {

// `zbar study --report` draws the page from the result itself (the poses it does not detail
// summarised without a document): the page of the result's whole document, for a sampled and a
// linearised study, one pose that does not assemble (the first, so that the detailed pose is
// the second) or none, and every pose detailed.
TEST(StudyPageText, TheResultItselfGivesTheDocumentsPage) {
  const Model model = default_model();
  const FigureOptions fo;
  for (const bool dlm : {false, true})
    for (const bool unassembled : {false, true})
      for (const DetailedPoses detailed : {DetailedPoses::First, DetailedPoses::All}) {
        test::SyntheticStudyOptions so;
        so.samples = 200;
        so.grid = 2;
        so.dlm_only = dlm;
        so.unassembled_pose = unassembled;
        so.plot_poses = detailed == DetailedPoses::All ? tolerance::PlotPoses::All : tolerance::PlotPoses::First;
        tolerance::StudyResult result = test::synthetic_study_result(model, so);
        if (unassembled) std::swap(result.poses[0], result.poses[1]);
        ASSERT_EQ(result.poses[0].nominal_status != PoseStatus::Ok, unassembled);
        // Every sample of these poses assembles: one summarised pose is made to have lost some,
        // so that the table's assembled fraction is the result's and not a constant.
        if (!dlm) result.poses.back().assembled -= 7;
        StudyReportOptions ro;
        ro.detailed_poses = detailed;
        const std::string from_result = render_html(build_study_page(result, model, ro), fo);
        EXPECT_EQ(from_result, render_html(build_study_page(tolerance::to_json(result), model, ro), fo))
            << "dlm " << dlm << ", unassembled " << unassembled << ", all " << (detailed == DetailedPoses::All);
        EXPECT_EQ(from_result.find("Pose 5:") != std::string::npos, detailed == DetailedPoses::All);
      }
}

// A summary's bad number is refused as the document's would be, naming the pose's pointer.
TEST(StudyPageText, TheResultsSummariesAreChecked) {
  const Model model = default_model();
  test::SyntheticStudyOptions so;
  so.samples = 100;
  so.grid = 1;
  tolerance::StudyResult result = test::synthetic_study_result(model, so);
  result.poses[1].joints[2].cov(0, 1) = std::nan("");
  StudyReportOptions ro;
  ro.source_name = "s.json";
  try {
    (void)build_study_page(result, model, ro);
    FAIL() << "a NaN covariance was drawn";
  } catch (const StudyFormatError& e) {
    EXPECT_EQ(std::string(e.what()), "s.json: /poses/1/joints/C/cov/0/1: is not finite");
  }
  result.poses[1].joints[2].cov(0, 1) = 0.0;
  result.poses[1].joints[2].cov(0, 0) = -1.0;
  EXPECT_THROW((void)build_study_page(result, model, ro), StudyFormatError);
}

// The stroke maps print each cell's value while the cells are wide enough to read it.
TEST(StudyPageText, StrokeMapsLabelTheirCellsOnSmallGridsOnly) {
  const Model model = default_model();
  for (const int grid : {3, 13}) {
    test::SyntheticStudyOptions so;
    so.samples = 40;
    so.grid = grid;
    const Page page = build_study_page(test::synthetic_study(model, so), model);
    int maps = 0;
    for (const Figure* f : figures_of(page))
      if (f->stem.rfind("grid-", 0) == 0) {
        EXPECT_EQ(std::get<HeatMap>(f->plot.panels.at(0)).annotate, grid <= 12) << grid;
        ++maps;
      }
    EXPECT_EQ(maps, 2);
  }
}

}  // namespace
}  // namespace zbar::reports
