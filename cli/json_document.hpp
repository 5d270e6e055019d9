#pragma once
// Reading a saved JSON document (a study, a calibration, an estimate summary) for the commands
// that draw or compare them, with the errors every such command gives alike.

#include <string>

#include <nlohmann/json.hpp>

namespace zbar::cli {

// The document at `path`, in its key order. Throws UsageError (exit 2): "PATH: cannot open
// <what>" when it cannot be read, "PATH:LINE: not valid JSON: ..." at a syntax error, and
// "PATH: not valid JSON: ..." for a number beyond double (1e999), which the parser refuses
// without a position. `callback`, when given, is nlohmann's parser callback: it sees every
// value as it is parsed and may drop or reduce it (zbar report keeps only what a page draws).
nlohmann::ordered_json read_json_document(const std::string& path, const std::string& what,
                                          const nlohmann::ordered_json::parser_callback_t& callback = nullptr);

}  // namespace zbar::cli
