#pragma once
// Output that is never half-written and never carries a NaN.

#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace zbar::reports {

// Writes `content` to a temporary file beside `path`, then renames it over `path`, so a
// reader sees either the old file or the whole new one. Throws std::runtime_error naming
// the path on failure.
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

// The one implementation of the above, for writers that need a file name of their own
// (PLplot's drivers): `write` creates and fills the temporary file it is given; when it
// throws, the temporary is removed and nothing is renamed. Throws std::runtime_error naming
// the path when the directory is missing or the rename fails.
void write_file_atomically(const std::filesystem::path& path,
                           const std::function<void(const std::filesystem::path& temporary)>& write);

// Throws std::logic_error naming the JSON pointer of the first non-finite number.
void require_finite(const nlohmann::ordered_json& j);

// Output keeps insertion order (ordered_json) so that files read in the documented order.
// require_finite, then dump with a trailing newline: indented by `indent` spaces, or on one
// line when indent < 0 (large sample-bearing files, where indenting puts every number on a
// line of its own and more than doubles the size).
std::string to_json_text(const nlohmann::ordered_json& j, int indent = 2);

}  // namespace zbar::reports
