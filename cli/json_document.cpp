#include "json_document.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "command.hpp"

namespace zbar::cli {

nlohmann::ordered_json read_json_document(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw UsageError(path + ": cannot open " + what);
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
  } catch (const nlohmann::json::out_of_range& e) {
    throw UsageError(path + ": not valid JSON: " + e.what());
  }
}

}  // namespace zbar::cli
