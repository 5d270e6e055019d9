#include "zbar/firmware/log.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include <csv.h>

#include "zbar/firmware/export.hpp"

namespace zbar::firmware {
namespace {

struct Record {
  std::vector<std::string> fields;
  int line = 0;
};
struct Collector {
  std::vector<Record> records;
  Record current;
  int line = 1;
};

void on_field(void* s, size_t len, void* data) {
  auto* c = static_cast<Collector*>(data);
  if (c->current.fields.empty()) c->current.line = c->line;
  c->current.fields.emplace_back(static_cast<const char*>(s), len);
}
void on_record(int, void* data) {
  auto* c = static_cast<Collector*>(data);
  c->records.push_back(std::move(c->current));
  c->current = Record{};
  ++c->line;
}

}  // namespace

SensorLog read_sensor_log(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw LogError(path + ": cannot open the log");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_sensor_log(ss.str(), path);
}

SensorLog parse_sensor_log(const std::string& text, const std::string& source) {
  Collector c;
  csv_parser p;
  if (csv_init(&p, CSV_STRICT | CSV_REPALL_NL | CSV_STRICT_FINI | CSV_APPEND_NULL) != 0)
    throw LogError(source + ": cannot start the CSV parser");
  const std::size_t parsed = csv_parse(&p, text.data(), text.size(), on_field, on_record, &c);
  const bool ok = parsed == text.size() && csv_fini(&p, on_field, on_record, &c) == 0;
  const int error = csv_error(&p);
  csv_free(&p);
  if (!ok) throw LogError(source + ":" + std::to_string(c.line) + ": not valid CSV: " + csv_strerror(error));
  if (c.records.empty()) throw LogError(source + ": empty log (no header)");
  const Record& header = c.records.front();
  // Log column names in fxcore::Channel order.
  const std::array<const char*, 8> names = {"boom_head_kPa", "boom_rod_kPa", "bucket_head_kPa", "bucket_rod_kPa",
                                            "boom_pos_pct",  "bucket_pos_pct", "accel_x_mps2",  "accel_y_mps2"};
  std::array<int, 8> at;
  at.fill(-1);
  int time_at = -1, truth_at = -1;
  for (std::size_t i = 0; i < header.fields.size(); ++i) {
    const std::string& h = header.fields[i];
    for (int j = 0; j < 8; ++j)
      if (h == names[j]) at[j] = int(i);
    if (h == "time_s") time_at = int(i);
    if (h == "true_payload_kg") truth_at = int(i);
  }
  if (time_at < 0) throw LogError(source + ":" + std::to_string(header.line) + ": column 'time_s': missing in the header");
  for (int j = 0; j < 6; ++j)
    if (at[j] < 0)
      throw LogError(source + ":" + std::to_string(header.line) + ": column '" + names[j] + "': missing in the header");
  if ((at[6] < 0) != (at[7] < 0))
    throw LogError(source + ":" + std::to_string(header.line) + ": column '" + (at[6] < 0 ? names[6] : names[7]) +
                   "': missing while its other axis is there");
  SensorLog log;
  log.source = source;
  log.has_accelerometer = at[6] >= 0;
  for (std::size_t r = 1; r < c.records.size(); ++r) {
    const Record& rec = c.records[r];
    if (rec.fields.size() == 1 && rec.fields[0].empty()) continue;  // a blank line
    auto fail = [&](const std::string& column, const std::string& m) {
      throw LogError(source + ":" + std::to_string(rec.line) + ": column '" + column + "': " + m);
    };
    if (rec.fields.size() != header.fields.size())
      fail(header.fields[std::min(rec.fields.size(), header.fields.size() - 1)],
           std::to_string(rec.fields.size()) + " cells, the header has " + std::to_string(header.fields.size()));
    auto value = [&](int index, const std::string& column) {
      const std::string& f = rec.fields[std::size_t(index)];
      double v = 0.0;
      const auto res = std::from_chars(f.data(), f.data() + f.size(), v);
      if (f.empty() || res.ec != std::errc() || res.ptr != f.data() + f.size()) fail(column, "'" + f + "' is not a number");
      if (!std::isfinite(v)) fail(column, "'" + f + "' is not finite");
      return v;
    };
    LogRow row;
    row.line = rec.line;
    row.time_s = value(time_at, "time_s");
    if (!log.rows.empty() && !(row.time_s > log.rows.back().time_s))
      fail("time_s", "time " + rec.fields[std::size_t(time_at)] + " does not increase");
    for (int j = 0; j < 8; ++j) row.channel[j] = at[j] >= 0 ? value(at[j], names[j]) : (j == 7 ? 9.80665 : 0.0);
    if (truth_at >= 0) row.true_payload_kg = value(truth_at, "true_payload_kg");
    log.rows.push_back(row);
  }
  return log;
}

}  // namespace zbar::firmware
