#pragma once
// How numbers become text, in one place for every module:
//  - exact_text: the shortest text that reads back as the same double (std::to_chars), for
//    data files (CSV dumps, measurement files) that must round-trip;
//  - message_text: 12 significant digits, for the offending value in an error message;
//  - fixed_text / significant_text: printf's %.*f and %.*g, for reports and summaries.

#include <charconv>
#include <cstdio>
#include <sstream>
#include <string>

namespace zbar {

inline void append_exact_text(std::string& out, double v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

inline std::string exact_text(double v) {
  std::string s;
  append_exact_text(s, v);
  return s;
}

inline std::string message_text(double v) {
  std::ostringstream os;
  os.precision(12);
  os << v;
  return os.str();
}

inline std::string fixed_text(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

inline std::string significant_text(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

}  // namespace zbar
