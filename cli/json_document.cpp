#include "json_document.hpp"

#include <fstream>

#include "command.hpp"

namespace zbar::cli {

nlohmann::ordered_json read_json_document(const std::string& path, const std::string& what,
                                          const nlohmann::ordered_json::parser_callback_t& callback) {
  // Parsed from the stream, never from a copy of the text: a study of a large grid is a
  // gigabyte or more on disk.
  std::ifstream in(path, std::ios::binary);
  if (!in) throw UsageError(path + ": cannot open " + what);
  // A CSV (a sensor log, a study's --csv table) or TOML given here fails on its first byte with a
  // grammar message; say what the file looks like instead, and what is expected.
  {
    std::string head(256, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<std::size_t>(in.gcount()));
    in.clear();
    in.seekg(0);
    const auto first = head.find_first_not_of(" \t\r\n");
    if (first != std::string::npos && head[first] != '{' && head[first] != '[') {
      std::string begins = head.substr(first, head.find_first_of("\r\n", first) - first);
      if (begins.size() > 40) begins = begins.substr(0, 40) + "...";
      throw UsageError(path + ":1: not a JSON document (it begins '" + begins + "'); expected " + what);
    }
  }
  try {
    return nlohmann::ordered_json::parse(in, callback);
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte is the offset of the offending character; turn it into a line.
    std::ifstream again(path, std::ios::binary);
    std::size_t line = 1;
    char c;
    for (std::size_t k = 0; k < e.byte && again.get(c); ++k)
      if (c == '\n') ++line;
    throw UsageError(path + ":" + std::to_string(line) + ": not valid JSON: " + e.what());
  } catch (const nlohmann::json::out_of_range& e) {
    throw UsageError(path + ": not valid JSON: " + e.what());
  }
}

}  // namespace zbar::cli
