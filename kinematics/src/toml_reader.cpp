#include "zbar/kinematics/toml_reader.hpp"

#include <cmath>
#include <cstdlib>
#include <sstream>
#include <utility>

namespace zbar {

namespace {

// A file of another kind given where TOML is expected (a study or model JSON as the machine, a
// sensor log as the scenario) fails on its first line with a TOML grammar message that does not
// say so; this names what the file looks like.
std::string kind_hint(std::string_view text) {
  if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return "";
  if (text[first] == '{') return " (this is a JSON document, not TOML)";
  const std::string_view line = text.substr(first, text.find('\n', first) - first);
  if (line.find(',') != std::string_view::npos && line.find('=') == std::string_view::npos &&
      line.find('[') == std::string_view::npos && line.find('#') == std::string_view::npos)
    return " (the first line reads like a CSV header, not TOML)";
  return "";
}

// As an ostream prints it (1e+300, 0.5): the form the scenario messages have always had.
std::string value_text(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace

TomlReader::TomlReader(std::string source, Raise raise) : source_(std::move(source)), raise_(std::move(raise)) {}

void TomlReader::fail(const toml::node* at, const std::string& field, const std::string& message) const {
  raise_(at ? static_cast<int>(at->source().begin.line) : 0, field, message);
  std::abort();  // Raise must throw; a reader that went on after an error would read garbage
}

toml::table TomlReader::parse(std::string_view text) const {
  try {
    return toml::parse(text, source_);
  } catch (const toml::parse_error& e) {
    raise_(static_cast<int>(e.source().begin.line), "",
           "not valid TOML: " + std::string(e.description()) + kind_hint(text));
    std::abort();
  }
}

int TomlReader::line_of(const std::string& field) const {
  const auto it = lines_.find(field);
  return it == lines_.end() ? 0 : it->second;
}

void TomlReader::note(const std::string& path, const toml::node* n) {
  lines_[path] = static_cast<int>(n->source().begin.line);
}

double TomlReader::finite(const toml::node* n, const std::string& path, double v) const {
  if (!std::isfinite(v)) fail(n, path, "must be a finite number");
  return v;
}

const toml::table* TomlReader::table(const toml::table& parent, std::string_view key, const std::string& path,
                                     bool required, const toml::node* context) {
  const toml::node* n = parent.get(key);
  if (!n) {
    if (required) fail(context, path, "missing table [" + path + "]");
    return nullptr;
  }
  if (!n->is_table()) fail(n, path, "expected a table");
  note(path, n);
  return n->as_table();
}

std::optional<double> TomlReader::number(const toml::table& t, std::string_view key, const std::string& path,
                                         bool required) {
  const toml::node* n = t.get(key);
  if (!n) {
    if (required) fail(&t, path, "missing field '" + std::string(key) + "' (a number)");
    return std::nullopt;
  }
  note(path, n);
  if (auto v = n->value_exact<double>()) return finite(n, path, *v);
  if (auto v = n->value_exact<int64_t>()) return static_cast<double>(*v);
  fail(n, path, "expected a number");
}

bool TomlReader::number_in(const toml::table& t, std::string_view key, const std::string& path, double lo, double hi,
                           double& out, double scale) {
  const toml::node* n = t.get(key);
  if (!n) return false;
  note(path, n);
  double v;
  if (auto d = n->value_exact<double>())
    v = *d;
  else if (auto i = n->value_exact<int64_t>())
    v = static_cast<double>(*i);
  else
    fail(n, path, "expected a number");
  if (!std::isfinite(v)) fail(n, path, "value " + value_text(v) + ": must be a finite number");
  if (v < lo || v > hi)
    fail(n, path, "value " + value_text(v) + ": must lie in [" + value_text(lo) + ", " + value_text(hi) + "]");
  out = v * scale;
  return true;
}

bool TomlReader::number_in(const toml::table& t, std::string_view key, const std::string& path, double lo, double hi,
                           std::optional<double>& out, double scale) {
  double v;
  if (!number_in(t, key, path, lo, hi, v, scale)) return false;
  out = v;
  return true;
}

int TomlReader::integer(const toml::table& t, std::string_view key, const std::string& path) {
  const toml::node* n = t.get(key);
  if (!n) fail(&t, path, "missing field '" + std::string(key) + "' (a whole number)");
  note(path, n);
  if (auto v = n->value_exact<int64_t>()) {
    if (*v < 0 || *v > 1000) fail(n, path, "value " + std::to_string(*v) + ": out of range");
    return static_cast<int>(*v);
  }
  fail(n, path, "expected a whole number");
}

std::optional<std::string> TomlReader::string(const toml::table& t, std::string_view key, const std::string& path,
                                              bool required) {
  const toml::node* n = t.get(key);
  if (!n) {
    if (required) fail(&t, path, "missing field '" + std::string(key) + "' (a string)");
    return std::nullopt;
  }
  note(path, n);
  if (auto v = n->value_exact<std::string>()) return *v;
  fail(n, path, "expected a string");
}

std::optional<Vec2> TomlReader::vec2(const toml::table& t, std::string_view key, const std::string& path,
                                     bool required) {
  const toml::node* n = t.get(key);
  if (!n) {
    if (required) fail(&t, path, "missing field '" + std::string(key) + "' (an array [x, y] in mm)");
    return std::nullopt;
  }
  note(path, n);
  const toml::array* a = n->as_array();
  if (!a || a->size() != 2) fail(n, path, "expected an array of two numbers [x, y]");
  Vec2 out;
  for (int i = 0; i < 2; ++i) {
    const toml::node& e = *a->get(static_cast<size_t>(i));
    if (auto v = e.value_exact<double>())
      out[i] = finite(&e, path, *v);
    else if (auto w = e.value_exact<int64_t>())
      out[i] = static_cast<double>(*w);
    else
      fail(&e, path, "expected an array of two numbers [x, y]");
  }
  return out;
}

void TomlReader::only(const toml::table& t, const std::string& path,
                      std::initializer_list<std::string_view> allowed) const {
  for (const auto& [k, v] : t) {
    bool ok = false;
    for (auto a : allowed) ok = ok || a == k.str();
    if (!ok) {
      std::string list;
      for (auto a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      fail(&v, path.empty() ? std::string(k.str()) : path + "." + std::string(k.str()),
           "unknown key; expected one of: " + list);
    }
  }
}

}  // namespace zbar
