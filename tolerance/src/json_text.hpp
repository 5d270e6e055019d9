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
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace zbar::tolerance::detail {

// The text nlohmann::detail::to_chars writes for v = n / scale, where n is a whole number and
// scale = 10^d, or nullptr where this cannot be sure (the caller then converts v itself).
// nlohmann's grisu2 writes the shortest digit string within (a slightly narrowed) rounding
// interval of v. When |n| < 10^15 that is n's own digits without their trailing zeros, the
// decimal n / 10^d, provided it lies inside the interval: no other decimal of 15 digits or fewer
// lies within an ulp of it. The check is |v * scale - n| (one fused multiply-add: exact product,
// one rounding) below 0.4 of the ulp below |v| times scale; grisu2 narrows the interval's
// half-width of 0.5 ulp by about 2^-10 of it, far less than the margin. The layout is
// nlohmann's format_buffer with its limits (exponent form below 10^-4 and from 10^15).
// Plot samples are tens of thousands of such numbers, and grisu2 took most of their time.
inline char* rounded_number_text(char* buf, double v, double n, double scale) {
  const double an = std::abs(n);
  if (!(an >= 1.0 && an < 1e15)) return nullptr;  // zero (and -0) and long numbers: grisu2
  const double av = std::abs(v);
  std::uint64_t bits;
  std::memcpy(&bits, &av, sizeof bits);
  double below;
  const std::uint64_t prev = bits - 1;
  std::memcpy(&below, &prev, sizeof below);
  const double ulp = av - below;  // the smaller of the two ulps at a power of two
  if (!(std::abs(std::fma(av, scale, -an)) < 0.4 * ulp * scale)) return nullptr;
  // Digits of |n|, and the decimal exponent: |v| = digits * 10^e.
  char digits[24];
  const auto r = std::to_chars(digits, digits + sizeof digits, static_cast<std::int64_t>(an));
  int k = static_cast<int>(r.ptr - digits);
  int stripped = 0;
  while (k > 1 && digits[k - 1] == '0') {
    --k;
    ++stripped;
  }
  int d = 0;
  for (double s = scale; s > 1.0; s /= 10.0) ++d;
  const int e = stripped - d;
  char* p = buf;
  if (std::signbit(v)) *p++ = '-';
  const int pos = k + e;  // the decimal point's position after the first digit
  constexpr int kMinExp = -4, kMaxExp = 15;
  if (k <= pos && pos <= kMaxExp) {
    std::memcpy(p, digits, static_cast<std::size_t>(k));
    std::memset(p + k, '0', static_cast<std::size_t>(pos - k));
    p += pos;
    *p++ = '.';
    *p++ = '0';
    return p;
  }
  if (0 < pos && pos <= kMaxExp) {
    std::memcpy(p, digits, static_cast<std::size_t>(pos));
    p += pos;
    *p++ = '.';
    std::memcpy(p, digits + pos, static_cast<std::size_t>(k - pos));
    return p + (k - pos);
  }
  if (kMinExp < pos && pos <= 0) {
    *p++ = '0';
    *p++ = '.';
    std::memset(p, '0', static_cast<std::size_t>(-pos));
    p += -pos;
    std::memcpy(p, digits, static_cast<std::size_t>(k));
    return p + k;
  }
  return nullptr;  // exponent form: rare in plot samples, left to nlohmann
}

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
  // std::round(x * scale) / scale, scale = 10^decimals (0 <= decimals <= 15), as number() writes
  // it: the same bytes, mostly without nlohmann's conversion (rounded_number_text).
  void rounded_number(double x, double scale) {
    const double n = std::round(x * scale);
    const double v = n / scale;
    if (!std::isfinite(v)) throw std::logic_error("study JSON: a non-finite number (" + std::to_string(v) + ")");
    separate();
    char buf[64];
    char* end = rounded_number_text(buf, v, n, scale);
    if (end == nullptr) end = nlohmann::detail::to_chars(buf, buf + sizeof buf, v);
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
