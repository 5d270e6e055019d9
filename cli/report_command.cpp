// zbar report: re-plot a saved study (or calibration) as figures and one offline page.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "zbar/kinematics/machine_file.hpp"
#include "zbar/reports/calibration_report.hpp"
#include "zbar/reports/study_report.hpp"

namespace zbar::cli {

namespace {

struct ReportArgs {
  std::string study;
  std::string out;
  std::string machine;
  bool all_poses = false;
  bool pdf = true;
  double magnification = 0.0;
};

nlohmann::ordered_json read_study(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw UsageError(path + ": cannot open the study file");
  std::ostringstream text;
  text << in.rdbuf();
  try {
    return nlohmann::ordered_json::parse(text.str());
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte is the offset of the offending character; turn it into a line.
    const std::string s = text.str();
    const size_t upto = std::min<size_t>(e.byte, s.size());
    const auto line = 1 + std::count(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(upto), '\n');
    throw UsageError(path + ":" + std::to_string(line) + ": not valid JSON: " + e.what());
  }
}

int run_report(const ReportArgs& a) {
  std::error_code ec;
  if (std::filesystem::exists(a.out, ec) && !std::filesystem::is_directory(a.out, ec))
    throw UsageError("option --out: " + a.out + " exists and is not a directory");
  const nlohmann::ordered_json study = read_study(a.study);
  // A saved calibration (zbar calibrate --json) re-plots as a calibration report.
  if (study.is_object() && study.contains("sensor_offsets_mm") && study.contains("link_lengths_mm")) {
    reports::CalibrationReportOptions options;
    options.source_name = a.study;
    options.figures.pdf = a.pdf;
    try {
      reports::write_calibration_report(study, a.out, options);
    } catch (const reports::CalibrationFormatError& e) {
      throw UsageError(e.what());
    }
    std::cout << "report written: " << (std::filesystem::path(a.out) / "index.html").string() << "\n";
    return kExitOk;
  }
  if (!study.is_object() || !study.contains("machine") || !study["machine"].is_string())
    throw UsageError(a.study + ": /machine: missing (is this a zbar study JSON?)");
  Model model = load_model_or_default(a.machine);
  const std::string study_machine = study["machine"].get<std::string>();
  if (a.machine.empty() && study_machine != model.machine().name)
    throw UsageError(a.study + ": the study was run on machine '" + study_machine + "'; pass its machine file (zbar report " +
                     a.study + " --out " + a.out + " MACHINE.toml)");
  reports::StudyReportOptions options;
  options.source_name = a.study;
  options.detailed_poses = a.all_poses ? reports::DetailedPoses::All : reports::DetailedPoses::First;
  options.figures.pdf = a.pdf;
  options.linkage_magnification = a.magnification;
  try {
    options.validate();
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("option --magnification: ") + e.what());
  }
  try {
    reports::write_study_report(study, model, a.out, options);
  } catch (const reports::StudyFormatError& e) {
    throw UsageError(e.what());
  } catch (const reports::StudyMachineMismatch& e) {
    throw UsageError(a.study + ": " + e.what());
  }
  std::cout << "report written: " << (std::filesystem::path(a.out) / "index.html").string() << "\n";
  return kExitOk;
}

}  // namespace

void add_report_command(CLI::App& app, Runner& run) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* sub = app.add_subcommand("report", "Re-plot a saved study or calibration: figures and an offline index.html");
  sub->add_option("study", args->study, "Study JSON (zbar study --json) or calibration JSON (zbar calibrate --json)")->required();
  sub->add_option("machine", args->machine, "Machine file the study was run on; the embedded zbar-15t when omitted");
  sub->add_option("--out", args->out, "Directory for index.html and figures/ (created when absent)")->required();
  sub->add_flag("--all-poses", args->all_poses, "Per-pose figures for every pose, not only the first");
  sub->add_flag("--no-pdf", [args](std::int64_t) { args->pdf = false; }, "Skip the PDF copy of each figure (PNG and SVG are written)");
  sub->add_option("--magnification", args->magnification,
                  "Ellipse magnification in the linkage drawing (default: automatic)");
  sub->callback([&run, args] { run = [args] { return run_report(*args); }; });
}

}  // namespace zbar::cli
