// zbar compare: two saved studies side by side (after a change of tolerance or model).
#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "json_document.hpp"
#include "zbar/reports/compare_report.hpp"
#include "zbar/reports/io.hpp"

namespace zbar::cli {

namespace {

struct CompareArgs {
  std::string a, b, json, report_dir;
  bool pdf = true;
  bool all_poses = false;
  double pose_match_mm = 1e-3;
};

int run_compare(const CompareArgs& a) {
  reports::check_outputs({{"--json", a.json}, {"--report", a.report_dir, reports::OutputPath::Kind::Directory}},
                         {a.a, a.b});
  const nlohmann::ordered_json ja = read_json_document(a.a, "the study file (the JSON of zbar study --json)"),
                               jb = read_json_document(a.b, "the study file (the JSON of zbar study --json)");
  reports::CompareOptions options;
  options.pose_match_mm = a.pose_match_mm;
  reports::StudyComparison c;
  try {
    c = reports::compare_studies(ja, a.a, jb, a.b, options);
  } catch (const reports::CompareFormatError& e) {
    throw UsageError(std::string(e.what()) + " (is this a zbar study JSON?)");
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  std::cout << reports::to_text(c);
  if (!a.json.empty()) {
    reports::write_file_atomically(a.json, reports::to_json_text(reports::to_json(c)));
    std::cout << "wrote " << a.json << " (the comparison, JSON)\n";
  }
  if (!a.report_dir.empty()) {
    reports::FigureOptions figures;
    figures.pdf = a.pdf;
    reports::write_compare_report(c, a.report_dir, figures, a.all_poses);
    std::cout << "report written: " << (std::filesystem::path(a.report_dir) / "index.html").string()
              << " (open it in a browser), its figures in "
              << (std::filesystem::path(a.report_dir) / "figures").string() << "\n";
  }
  return kExitOk;
}

}  // namespace

void add_compare_command(CLI::App& app, Runner& run) {
  auto a = std::make_shared<CompareArgs>();
  CLI::App* sub = app.add_subcommand(
      "compare", "Compare two saved studies: per pose and joint sigma and ellipse ratios, lift-spread ratio");
  sub->add_option("A", a->a, "The first study (zbar study --json); ratios are B / A")->required();
  sub->add_option("B", a->b, "The second study")->required();
  sub->add_option("--json", a->json, "Also write the comparison as JSON");
  sub->add_option("--report", a->report_dir, "Also write a page with both ellipses of every joint on one panel");
  sub->add_flag("--all-poses", a->all_poses, "With --report: ellipse figures for every pose, not only the first");
  sub->add_flag("--no-pdf", [a](std::int64_t) { a->pdf = false; }, "With --report: skip the PDF copy of each figure");
  sub->add_option("--pose-match", a->pose_match_mm, "Poses whose cylinder lengths agree within this are one pose, mm")
      ->capture_default_str();
  sub->callback([&run, a] { run = [a] { return run_compare(*a); }; });
}

}  // namespace zbar::cli
