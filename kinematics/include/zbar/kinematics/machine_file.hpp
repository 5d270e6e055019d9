#pragma once
// Machine files (TOML): reading with line-accurate errors, writing (as-built files),
// and the embedded default machine (examples/machines/zbar-15t.toml).

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

#include "zbar/kinematics/machine.hpp"
#include "zbar/kinematics/model.hpp"

namespace zbar {

// A machine file that cannot be used. what() reads "FILE:LINE: field 'F': message".
class MachineFileError : public std::runtime_error {
 public:
  MachineFileError(std::string source, int line, std::string field, const std::string& message);
  const std::string& source() const { return source_; }
  int line() const { return line_; }  // 0 when the problem has no line (e.g. a missing table)
  const std::string& field() const { return field_; }

 private:
  std::string source_;
  int line_;
  std::string field_;
};

// Parses and validates a machine file's text; `source` names it in messages.
Model parse_model(std::string_view toml_text, const std::string& source);
Model load_model(const std::filesystem::path& path);
// The embedded reference machine (source name "<default:zbar-15t>").
Model default_model();
std::string_view default_machine_text();
// `path` empty -> the default machine.
Model load_model_or_default(const std::string& path);

// The machine as a TOML file that parse_model reads back to the same machine (every number
// in its shortest round-trip form), sections in the order of the example file. Bores that
// differ from their joint's nominal centre are written under [bores.<body>]. `provenance`
// (what produced the file, from what; lines split at '\n') becomes comment lines at the top.
std::string to_toml(const Machine& machine, std::string_view provenance = {});

}  // namespace zbar
