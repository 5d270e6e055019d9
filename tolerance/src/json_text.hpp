#pragma once
// JSON text written directly, in nlohmann::ordered_json::dump(indent)'s exact layout, without
// building a tree (internal to the study writer). A study over a large grid is tens of
// thousands of values per pose; building an nlohmann tree for each and dumping it cost more
// than the study itself.
//
// Byte-identity with dump(): doubles go through nlohmann's own shortest round-trip
// conversion (nlohmann::detail::to_chars, the function dump() calls, so the text is the same
// by construction, ".0" on whole numbers included); strings through dump() itself (they are
// rare: keys of fixed spelling are written as they are); the layout rules are dump()'s:
// with indent < 0 no whitespace at all; otherwise "{\n", each member on its own line
// indented by `indent` per level with ": " after the key, and the closing bracket on its own
// line; an empty container is "{}" or "[]". Non-finite numbers are refused, as
// reports::to_json_text refuses them.

#include <charconv>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace zbar::tolerance::detail {

class JsonText {
 public:
  // Appends to `out`; `level` is the nesting depth of the first value written (its
  // closing bracket is indented by level * indent).
  JsonText(std::string& out, int indent, int level = 0) : out_(out), indent_(indent), level_(level) {}

  void begin_object() { open('{'); }
  void end_object() { close('}'); }
  void begin_array() { open('['); }
  void end_array() { close(']'); }

  // A member's key; `key` must need no escaping (the study's keys are fixed ASCII names).
  void key(std::string_view key) {
    separate();
    out_ += '"';
    out_ += key;
    out_ += indent_ < 0 ? "\":" : "\": ";
    after_key_ = true;
  }

  void number(double v) {
    if (!std::isfinite(v)) throw std::logic_error("study JSON: a non-finite number (" + std::to_string(v) + ")");
    separate();
    char buf[64];
    char* end = nlohmann::detail::to_chars(buf, buf + sizeof buf, v);
    out_.append(buf, end);
  }
  void integer(std::int64_t v) {
    separate();
    char buf[24];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    out_.append(buf, r.ptr);
  }
  void null() {
    separate();
    out_ += "null";
  }
  void text(const std::string& s) {
    separate();
    out_ += nlohmann::ordered_json(s).dump();
  }
  void pair(double x, double y) {
    begin_array();
    number(x);
    number(y);
    end_array();
  }

 private:
  struct Frame {
    bool empty = true;
  };
  // Before a value or key: the comma and the new line that dump() puts between members.
  void separate() {
    if (after_key_) {  // a member's value follows its key directly
      after_key_ = false;
      return;
    }
    if (stack_.empty()) return;
    Frame& f = stack_.back();
    if (!f.empty) out_ += ',';
    f.empty = false;
    if (indent_ >= 0) {
      out_ += '\n';
      out_.append(static_cast<std::size_t>(indent_) * (static_cast<std::size_t>(level_) + stack_.size()), ' ');
    }
  }
  void open(char bracket) {
    separate();
    out_ += bracket;
    stack_.push_back(Frame{});
  }
  void close(char bracket) {
    const bool empty = stack_.back().empty;
    stack_.pop_back();
    if (!empty && indent_ >= 0) {
      out_ += '\n';
      out_.append(static_cast<std::size_t>(indent_) * (static_cast<std::size_t>(level_) + stack_.size()), ' ');
    }
    out_ += bracket;
  }

  std::string& out_;
  int indent_;
  int level_;
  bool after_key_ = false;
  std::vector<Frame> stack_;
};

}  // namespace zbar::tolerance::detail
