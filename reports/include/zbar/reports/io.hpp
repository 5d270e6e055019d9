#pragma once
// Output that is never half-written and never carries a NaN, and the check that every
// output a command will write can be written, made before the command does any work.

#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace zbar::reports {

// Writes `content` beside `path` and renames it over `path`, so a reader sees either the
// old file or the whole new one. The content goes first into an unnamed file (O_TMPFILE)
// that the kernel discards if the process dies, even by SIGKILL; it gets a name
// (temporary_path_for) only for the instant between linking and renaming. On file systems
// without unnamed files it is written under that name from the start, and the next write of
// the same path removes what a killed writer left. A symbolic link at `path` is written
// through, not replaced. Throws std::runtime_error naming the path on failure.
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

// The temporary name of `target` for this process (".NAME.tmp.PID" beside it) for writers
// that need a named file (PLplot opens its output by name). Removes the temporaries of
// `target` left by processes that no longer run, so a killed run leaves nothing a later run
// trips over.
std::filesystem::path temporary_path_for(const std::filesystem::path& target);

// The same guarantee for writers that need a file name of their own (PLplot's drivers):
// `write` creates and fills the temporary file it is given (temporary_path_for); when it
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

// One output a command will write, named by the option that gave it.
struct OutputPath {
  enum class Kind {
    File,       // written with write_file_atomically; its folder must exist
    Directory,  // created when absent (with missing parents), files written inside it
  };
  std::string option;          // "--json"
  std::filesystem::path path;  // empty: the option was not given, nothing to check
  Kind kind = Kind::File;
};

// An output that cannot be written. what() reads "option --json: PATH: why".
class OutputPathError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Called by every command before any work, so that a study is not run for an hour and then
// thrown away. Refuses, naming the option and the path: a file path that is a directory or
// another non-regular file (a device would be replaced), whose folder does not exist or is
// not a folder, or in which no file can be created (probed by creating an unnamed file); a
// directory path that exists as something else, or whose nearest existing ancestor cannot be
// written; two outputs on one file; an output that is one of the command's `inputs`.
void check_outputs(const std::vector<OutputPath>& outputs, const std::vector<std::filesystem::path>& inputs = {});

}  // namespace zbar::reports
