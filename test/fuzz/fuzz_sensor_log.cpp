// Sensor logs (zbar estimate, train and firmware-run's input) in both layouts, the virtual
// loader's CSV and the reference study's appendix-E TSV, strict and with skip_bad_rows, and
// the same text as a table (parse_table, zbar ambiguity's reader). Each is refused with
// LogFileError, or read into rows of finite numbers with time increasing, and:
//   - a log the strict reader takes reads the same with skip_bad_rows, nothing skipped;
//     a log only skip_bad_rows takes lists the strict reader's error line first;
//   - the log written back in its layout (shortest round-trip numbers) reads back the same;
//   - a log the reader takes is a table parse_table takes, with the same time column.
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>

#include "zbar/estimator/log.hpp"

namespace {

using namespace zbar::estimator;

void require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz_sensor_log: %s\n", what);
    __builtin_trap();
  }
}

std::string number(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

bool same_row(const SensorRow& a, const SensorRow& b) {
  return a.boom_rod_kPa == b.boom_rod_kPa && a.boom_head_kPa == b.boom_head_kPa && a.boom_pos_pct == b.boom_pos_pct &&
         a.bucket_rod_kPa == b.bucket_rod_kPa && a.bucket_head_kPa == b.bucket_head_kPa &&
         a.bucket_pos_pct == b.bucket_pos_pct && a.accel_x_mps2 == b.accel_x_mps2 && a.accel_y_mps2 == b.accel_y_mps2;
}

bool same(const SensorLog& a, const SensorLog& b) {
  if (a.layout != b.layout || a.has_accelerometer != b.has_accelerometer || a.time_s != b.time_s ||
      a.rows.size() != b.rows.size() || a.extra != b.extra)
    return false;
  for (std::size_t i = 0; i < a.rows.size(); ++i)
    if (!same_row(a.rows[i], b.rows[i])) return false;
  return true;
}

void check_log(const SensorLog& log) {
  const std::size_t n = log.size();
  require(n > 0, "a log without rows");
  require(log.time_s.size() == n && log.lines.size() == n, "columns of different lengths");
  for (std::size_t i = 0; i < n; ++i) {
    require(std::isfinite(log.time_s[i]), "a time is not finite");
    if (i > 0) require(log.time_s[i] > log.time_s[i - 1] && log.lines[i] > log.lines[i - 1], "time or line not increasing");
    const SensorRow& r = log.rows[i];
    for (double v : {r.boom_rod_kPa, r.boom_head_kPa, r.boom_pos_pct, r.bucket_rod_kPa, r.bucket_head_kPa,
                     r.bucket_pos_pct, r.accel_x_mps2, r.accel_y_mps2})
      require(std::isfinite(v), "a sensor value is not finite");
  }
  for (const auto& [name, column] : log.extra) {
    require(!name.empty() && column.size() == n, "an extra column of another length");
    for (double v : column) require(std::isfinite(v), "an extra value is not finite");
  }
  const double period = log.median_period_s();
  require(std::isfinite(period) && period > 0.0, "the median period is not positive");
}

// The log in its own layout: the known columns, then the extra ones; empty when a name
// cannot be written back as it was read (the delimiter of the layout in it).
std::optional<std::string> write_back(const SensorLog& log) {
  const bool study = log.layout == LogLayout::ReferenceStudy;
  const char d = study ? '\t' : ',';
  std::string out = study ? "Time (sec)\tBoomRod (kpa)\tBoomHead (kpa)\tBoomPos (%)\tBucketRod (kpa)\tBucketHead "
                            "(kpa)\tBucketPos (%)"
                          : "time_s,boom_rod_kPa,boom_head_kPa,boom_pos_pct,bucket_rod_kPa,bucket_head_kPa,bucket_pos_pct";
  if (log.has_accelerometer) out += study ? "\taccel_x_mps2\taccel_y_mps2" : ",accel_x_mps2,accel_y_mps2";
  for (const auto& [name, column] : log.extra) {
    if (name.find_first_of("\t,") != std::string::npos) return std::nullopt;
    out += d + name;
  }
  out += '\n';
  for (std::size_t i = 0; i < log.size(); ++i) {
    const SensorRow& r = log.rows[i];
    out += number(log.time_s[i]);
    for (double v : {r.boom_rod_kPa, r.boom_head_kPa, r.boom_pos_pct, r.bucket_rod_kPa, r.bucket_head_kPa,
                     r.bucket_pos_pct})
      out += d + number(v);
    if (log.has_accelerometer) out += d + number(r.accel_x_mps2) + d + number(r.accel_y_mps2);
    for (const auto& [name, column] : log.extra) out += d + number(column[i]);
    out += '\n';
  }
  return out;
}

void check_table(const NumericTable& t) {
  require(t.columns.size() == t.names.size(), "a table with names and columns of different counts");
  for (const auto& c : t.columns) {
    require(c.size() == t.lines.size(), "table columns of different lengths");
    for (double v : c) require(std::isfinite(v), "a table value is not finite");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::optional<SensorLog> strict, lenient;
  std::optional<LogFileError> strict_error;
  try {
    strict = parse_log(text, "fuzz.csv");
  } catch (const LogFileError& e) {
    strict_error = e;
  }
  try {
    lenient = parse_log(text, "fuzz.csv", LogReadOptions{.skip_bad_rows = true});
  } catch (const LogFileError&) {
  }
  if (strict) {
    check_log(*strict);
    require(strict->skipped.empty(), "the strict reader skipped rows");
    require(lenient && same(*strict, *lenient) && lenient->skipped.empty(),
            "skip_bad_rows reads a clean log otherwise");
    if (const auto back = write_back(*strict)) {
      try {
        require(same(*strict, parse_log(*back, "fuzz-roundtrip.csv")), "the log written back reads differently");
      } catch (const LogFileError& e) {
        std::fprintf(stderr, "%s\n", e.what());
        require(false, "the log written back is refused");
      }
    }
    try {
      const NumericTable t = parse_table(text, "fuzz.csv");
      check_table(t);
      require(t.lines == strict->lines, "the table has other rows than the log");
      const std::string time = strict->layout == LogLayout::ReferenceStudy ? "Time (sec)" : "time_s";
      require(t.column(time) == strict->time_s, "the table's time column differs from the log's");
    } catch (const LogFileError& e) {
      std::fprintf(stderr, "%s\n", e.what());
      require(false, "a log the log reader takes is refused as a table");
    }
  }
  if (lenient) {
    check_log(*lenient);
    if (!strict) {
      require(!lenient->skipped.empty(), "the strict reader refused a log in which nothing was skipped");
      require(lenient->skipped.front().line == strict_error->line(), "the first skipped line is not the strict error's");
    }
  }
  for (bool skip : {false, true}) {
    try {
      check_table(parse_table(text, "fuzz.csv", skip));
    } catch (const LogFileError&) {
    }
  }
  return 0;
}
