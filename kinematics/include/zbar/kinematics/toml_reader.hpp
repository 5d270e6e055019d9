#pragma once
// Typed reading of one TOML document (toml++) for zbar's file readers -- machine files
// (machine_file.cpp) and the virtual loader's scenarios (simulation/src/scenario.cpp) -- so
// that every such file reports its errors alike: "FILE:LINE: field 'x': message" with the
// offending value, unknown keys refused, numbers finite.
//
// Each reader has its own exception type (MachineFileError, ScenarioFileError): the
// TomlReader raises through the function it is given, which must throw. Include this
// header only from a target that links tomlplusplus::tomlplusplus.

#include <cstdint>
#include <functional>
#include <initializer_list>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include <toml++/toml.h>

#include "zbar/kinematics/machine.hpp"

namespace zbar {

class TomlReader {
 public:
  // Throws the file format's error for (line, field, message); line 0 when unknown. Must
  // not return.
  using Raise = std::function<void(int line, const std::string& field, const std::string& message)>;

  TomlReader(std::string source, Raise raise);

  const std::string& source() const { return source_; }
  // The line of the node (0 without one), through raise; never returns.
  [[noreturn]] void fail(const toml::node* at, const std::string& field, const std::string& message) const;
  // The document, or "not valid TOML: ..." at the line toml++ names (no field).
  toml::table parse(std::string_view text) const;
  // The line where `field` (a dotted path) was read, 0 when it was not read: for errors found
  // after reading (validation of the whole machine).
  int line_of(const std::string& field) const;

  // Absent: nullptr, or "missing table [path]" at `context`'s line when required. Present
  // but not a table: "expected a table".
  const toml::table* table(const toml::table& parent, std::string_view key, const std::string& path,
                           bool required = false, const toml::node* context = nullptr);
  // An integer or a float ("expected a number"); a float must be finite ("must be a finite
  // number"). Absent: nullopt, or "missing field 'key' (a number)" when required.
  std::optional<double> number(const toml::table& t, std::string_view key, const std::string& path, bool required);
  // As number, not required, and within [lo, hi]: "value V: must be a finite number",
  // "value V: must lie in [lo, hi]". Sets `out` to the value times `scale` and returns true
  // when the key is present.
  bool number_in(const toml::table& t, std::string_view key, const std::string& path, double lo, double hi,
                 double& out, double scale = 1.0);
  bool number_in(const toml::table& t, std::string_view key, const std::string& path, double lo, double hi,
                 std::optional<double>& out, double scale = 1.0);
  // A whole number in [0, 1000], required ("value N: out of range", "expected a whole number").
  int integer(const toml::table& t, std::string_view key, const std::string& path);
  // "expected a string"; absent: nullopt, or "missing field 'key' (a string)" when required.
  std::optional<std::string> string(const toml::table& t, std::string_view key, const std::string& path,
                                    bool required = false);
  // [x, y] of two numbers, floats finite ("expected an array of two numbers [x, y]").
  std::optional<Vec2> vec2(const toml::table& t, std::string_view key, const std::string& path, bool required);
  // Unknown keys are errors: a misspelt key silently falling back to a default is worse.
  // "unknown key; expected one of: a, b, c" at the key's line, field path.key.
  void only(const toml::table& t, const std::string& path, std::initializer_list<std::string_view> allowed) const;

 private:
  void note(const std::string& path, const toml::node* n);
  double finite(const toml::node* n, const std::string& path, double v) const;

  std::string source_;
  Raise raise_;
  std::map<std::string, int> lines_;
};

}  // namespace zbar
