// Study JSON (zbar report's input, from zbar study --json). Any JSON document is refused
// with StudyFormatError or StudyMachineMismatch, or becomes a page that renders to HTML.
// The figures are not drawn here (PLplot's files are slow to fuzz); their data are built.
#include <cstdint>
#include <string_view>

#include <nlohmann/json.hpp>

#include "zbar/kinematics/machine_file.hpp"
#include "zbar/reports/page.hpp"
#include "zbar/reports/study_report.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const zbar::Model model = zbar::default_model();
  nlohmann::ordered_json study;
  try {
    study = nlohmann::ordered_json::parse(data, data + size);
  } catch (const nlohmann::json::parse_error&) {
    return 0;
  } catch (const nlohmann::json::out_of_range&) {  // a number beyond double; zbar report refuses it too
    return 0;
  }
  zbar::reports::StudyReportOptions options;
  options.source_name = "fuzz.json";
  options.detailed_poses = zbar::reports::DetailedPoses::All;
  try {
    const zbar::reports::Page page = zbar::reports::build_study_page(study, model, options);
    (void)zbar::reports::render_html(page, options.figures);
  } catch (const zbar::reports::StudyFormatError&) {
  } catch (const zbar::reports::StudyMachineMismatch&) {
  }
  return 0;
}
