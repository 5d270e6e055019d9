// zbar report: re-plot a saved study (or calibration, or estimate summary) as figures and one offline page.
#include <filesystem>
#include <iostream>
#include <optional>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "json_document.hpp"
#include "option_binding.hpp"
#include "zbar/calibration/calibration_json.hpp"
#include "zbar/estimator/summary.hpp"
#include "zbar/kinematics/machine_file.hpp"
#include "zbar/reports/calibration_report.hpp"
#include "zbar/reports/estimate_report.hpp"
#include "zbar/reports/io.hpp"
#include "zbar/reports/study_report.hpp"
#include "zbar/tolerance/study_json.hpp"

namespace zbar::cli {

namespace {

// What zbar report reads, for the messages on a file that is not one.
constexpr const char* kReportInput = "the JSON that zbar study, calibrate or estimate writes with --json";

struct ReportArgs {
  reports::StudyReportOptions options;  // --magnification and --pdf bound into it
  std::optional<OptionBinding> binding;
  std::string study;
  std::string out;
  std::string machine;
  bool all_poses = false;
};

// The document, parsed from the file as it is read. Of a study's poses it keeps whole those the
// page details (the first that assembles, or all) and only the summary of the others
// (tolerance::keep_pose_summary): a 100x100 grid's whole tree is over a gigabyte, and the page
// reads nothing else of them. A document of another format that had something reduced is
// read again whole.
nlohmann::ordered_json read_document(const std::string& path, bool all_poses) {
  using json = nlohmann::ordered_json;
  std::string root_key;
  bool detailed_seen = false, reduced = false;
  const json::parser_callback_t reduce = [&](int depth, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::key && depth == 1 && parsed.is_string()) root_key = parsed.get<std::string>();
    // A pose: an object ending two levels down, in the root's "poses".
    if (event == json::parse_event_t::object_end && depth == 2 && root_key == "poses" && !all_poses) {
      if (!detailed_seen && !parsed.contains("nominal_status"))
        detailed_seen = true;  // the page details this one
      else {
        tolerance::keep_pose_summary(parsed);
        reduced = true;
      }
    }
    return true;
  };
  json doc = read_json_document(path, kReportInput, all_poses ? json::parser_callback_t() : reduce);
  // Read again only when something was reduced in a document that is not a study.
  if (reduced && !(doc.is_object() && doc.contains("format") && doc["format"] == tolerance::kStudyFormat))
    return read_json_document(path, kReportInput);
  return doc;
}

int run_report(const ReportArgs& a) {
  reports::check_outputs({{"--out", a.out, reports::OutputPath::Kind::Directory}});
  const nlohmann::ordered_json study = read_document(a.study, a.all_poses);
  // Every document says what it is; its schema lives in the library that writes it.
  if (!study.is_object() || !study.contains("format") || !study["format"].is_string())
    throw UsageError(a.study + ": /format: missing; zbar report reads a study (zbar study --json, format \"" +
                     tolerance::kStudyFormat + "\"), a calibration (zbar calibrate --json, format \"" +
                     calibration::kCalibrationFormat + "\") or an estimate summary (zbar estimate --json, format \"" +
                     estimator::kEstimateSummaryFormat + "\")");
  const std::string format = study["format"].get<std::string>();
  if (format == calibration::kCalibrationFormat) {
    reports::CalibrationReportOptions options;
    options.source_name = a.study;
    options.figures.pdf = a.options.figures.pdf;
    try {
      reports::write_calibration_report(study, a.out, options);
    } catch (const reports::CalibrationFormatError& e) {
      throw UsageError(e.what());
    }
    std::cout << "report written: " << (std::filesystem::path(a.out) / "index.html").string() << "\n";
    return kExitOk;
  }
  if (format == estimator::kEstimateSummaryFormat) {
    reports::EstimateReportOptions options;
    options.source_name = a.study;
    options.figures.pdf = a.options.figures.pdf;
    try {
      reports::write_estimate_report(study, a.out, options);
    } catch (const reports::EstimateFormatError& e) {
      throw UsageError(e.what());
    }
    std::cout << "report written: " << (std::filesystem::path(a.out) / "index.html").string() << "\n";
    return kExitOk;
  }
  if (format != tolerance::kStudyFormat)
    throw UsageError(a.study + ": /format: '" + format + "' is not a document zbar report draws; expected \"" +
                     tolerance::kStudyFormat + "\", \"" + calibration::kCalibrationFormat + "\" or \"" +
                     estimator::kEstimateSummaryFormat + "\"");
  if (!study.is_object() || !study.contains("machine") || !study["machine"].is_string())
    throw UsageError(a.study + ": /machine: missing (is this a zbar study JSON?)");
  Model model = load_model_or_default(a.machine);
  const std::string study_machine = study["machine"].get<std::string>();
  if (a.machine.empty() && study_machine != model.machine().name)
    throw UsageError(a.study + ": the study was run on machine '" + study_machine + "'; pass its machine file (zbar report " +
                     a.study + " --out " + a.out + " MACHINE.toml)");
  reports::StudyReportOptions options = a.options;
  options.source_name = a.study;
  options.detailed_poses = a.all_poses ? reports::DetailedPoses::All : reports::DetailedPoses::First;
  a.binding->check(options);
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
  CLI::App* sub = app.add_subcommand("report", "Re-plot a saved study, calibration or estimate: figures and an offline index.html");
  sub->add_option("study", args->study, "Study JSON (zbar study --json), calibration JSON (zbar calibrate --json) or estimate summary (zbar estimate --json)")->required();
  sub->add_option("machine", args->machine, "Machine file the study was run on; the embedded zbar-15t when omitted");
  sub->add_option("--out", args->out, "Directory for index.html and figures/ (created when absent)")->required();
  sub->add_flag("--all-poses", args->all_poses, "Per-pose figures for every pose, not only the first");
  sub->add_flag("--no-pdf", [args](std::int64_t) { args->options.figures.pdf = false; }, "Skip the PDF copy of each figure (PNG and SVG are written)");
  args->binding.emplace(sub);
  args->binding->bind("--magnification", "study report options: linkage_magnification",
                      args->options.linkage_magnification, "Ellipse magnification in the linkage drawing (0: automatic)");
  sub->callback([&run, args] { run = [args] { return run_report(*args); }; });
}

}  // namespace zbar::cli
