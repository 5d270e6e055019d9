#pragma once
// Output that is never half-written and never carries a NaN.

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace zbar::reports {

// Writes `content` to a temporary file beside `path`, then renames it over `path`, so a
// reader sees either the old file or the whole new one. Throws std::runtime_error naming
// the path on failure.
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

// Throws std::logic_error naming the JSON pointer of the first non-finite number.
void require_finite(const nlohmann::ordered_json& j);

// Output keeps insertion order (ordered_json) so that files read in the documented order.
// require_finite, then dump with a trailing newline: indented by `indent` spaces, or on one
// line when indent < 0 (large sample-bearing files, where indenting puts every number on a
// line of its own and more than doubles the size).
std::string to_json_text(const nlohmann::ordered_json& j, int indent = 2);

}  // namespace zbar::reports
