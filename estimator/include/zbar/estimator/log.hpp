#pragma once
// Sensor logs: the virtual loader's CSV and the reference study's appendix E layout
// (tab-separated, "Time (sec)", "BoomRod (kpa)", ..., E-notation). Strict: the first damaged
// row (a cell that is not a finite number, a missing or extra cell, time not increasing) is
// an error naming FILE:LINE and the column, unless skip_bad_rows, which keeps the clean rows
// and lists every skipped line. Negative gauge readings are data (transducer offsets).
//
// Units: s, kPa, percent of stroke, m/s^2 (specific force, machine axes), truth columns as named.

#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "zbar/estimator/pipeline.hpp"

namespace zbar::estimator {

enum class LogLayout { VirtualLoader, ReferenceStudy };

class LogFileError : public std::runtime_error {
 public:
  // what(): "FILE:LINE: column 'C': message" (no column part when column is empty).
  LogFileError(std::string source, int line, std::string column, const std::string& message);
  const std::string& source() const { return source_; }
  int line() const { return line_; }
  const std::string& column() const { return column_; }
  std::string message() const { return message_; }

 private:
  std::string source_;
  int line_;
  std::string column_;
  std::string message_;
};

struct SkippedRow {
  int line = 0;
  std::string column;  // empty when the row as a whole is wrong (cell count)
  std::string reason;
};

struct LogReadOptions {
  bool skip_bad_rows = false;
};

struct SensorLog {
  std::string source;
  LogLayout layout = LogLayout::VirtualLoader;
  bool has_accelerometer = false;
  std::vector<double> time_s;
  std::vector<SensorRow> rows;
  std::vector<int> lines;  // file line of each row
  // Every other numeric column (true_payload_kg, true_ground_speed_mps, ...), by header name.
  std::map<std::string, std::vector<double>> extra;
  std::vector<SkippedRow> skipped;

  std::size_t size() const { return rows.size(); }
  const std::vector<double>* column(const std::string& name) const {
    const auto it = extra.find(name);
    return it == extra.end() ? nullptr : &it->second;
  }
  // The median row interval (s); the pipeline's sample period for this log.
  double median_period_s() const;
};

// Any CSV of numbers with a header (ambiguity data, logs): columns by name, strict like the
// logs (a damaged row is an error naming FILE:LINE and column, or skipped and listed).
struct NumericTable {
  std::string source;
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;  // columns[c][row]
  std::vector<int> lines;
  std::vector<SkippedRow> skipped;
  // Throws LogFileError (header line) naming the column when absent.
  const std::vector<double>& column(const std::string& name) const;
};
NumericTable parse_table(std::string_view text, const std::string& source, bool skip_bad_rows = false);
NumericTable read_table(const std::filesystem::path& path, bool skip_bad_rows = false);

SensorLog parse_log(std::string_view text, const std::string& source, const LogReadOptions& options = {});
SensorLog read_log(const std::filesystem::path& path, const LogReadOptions& options = {});

}  // namespace zbar::estimator
