// Estimate summary JSON (zbar report's input, from zbar estimate --json). Any JSON document is
// refused with EstimateFormatError, or becomes a page that renders to HTML. The figures are
// not drawn here (PLplot's files are slow to fuzz); their data are built.
#include <cstdint>
#include <string_view>

#include <nlohmann/json.hpp>

#include "zbar/reports/estimate_report.hpp"
#include "zbar/reports/page.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  nlohmann::ordered_json summary;
  try {
    summary = nlohmann::ordered_json::parse(data, data + size);
  } catch (const nlohmann::json::parse_error&) {
    return 0;
  } catch (const nlohmann::json::out_of_range&) {  // a number beyond double; zbar report refuses it too
    return 0;
  }
  zbar::reports::EstimateReportOptions options;
  options.source_name = "fuzz.json";
  try {
    const zbar::reports::Page page = zbar::reports::build_estimate_page(summary, options);
    (void)zbar::reports::render_html(page, options.figures);
  } catch (const zbar::reports::EstimateFormatError&) {
  }
  return 0;
}
