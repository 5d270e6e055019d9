#include "zbar/estimator/log.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>

#include <csv.h>

namespace zbar::estimator {

LogFileError::LogFileError(std::string source, int line, std::string column, const std::string& message)
    : std::runtime_error(source + ":" + (line > 0 ? std::to_string(line) + ":" : std::string()) + " " +
                         (column.empty() ? std::string() : "column '" + column + "': ") + message),
      source_(std::move(source)),
      line_(line),
      column_(std::move(column)),
      message_(message) {}

double SensorLog::median_period_s() const {
  if (time_s.size() < 2) return kDefaultSamplePeriod_s;
  std::vector<double> d(time_s.size() - 1);
  for (std::size_t i = 1; i < time_s.size(); ++i) d[i - 1] = time_s[i] - time_s[i - 1];
  std::nth_element(d.begin(), d.begin() + static_cast<long>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

namespace {

// Sensor columns, in the SensorRow order, with each layout's header name.
enum Sensor { kTime, kBoomRod, kBoomHead, kBoomPos, kBucketRod, kBucketHead, kBucketPos, kAx, kAy, kSensorCount };
constexpr std::array<std::string_view, kSensorCount> kLoaderNames{
    "time_s",          "boom_rod_kPa",    "boom_head_kPa", "boom_pos_pct", "bucket_rod_kPa",
    "bucket_head_kPa", "bucket_pos_pct",  "accel_x_mps2",  "accel_y_mps2"};
constexpr std::array<std::string_view, 7> kStudyNames{"Time (sec)",      "BoomRod (kpa)",     "BoomHead (kpa)",
                                                      "BoomPos (%)",     "BucketRod (kpa)",   "BucketHead (kpa)",
                                                      "BucketPos (%)"};

struct Record {
  std::vector<std::string> fields;
  int line = 0;
};

struct Collector {
  std::vector<Record> records;
  Record current;
  int line = 1;
};

void on_field(void* s, std::size_t len, void* data) {
  auto* c = static_cast<Collector*>(data);
  c->current.fields.emplace_back(static_cast<const char*>(s), len);
}

void on_record_end(int, void* data) {
  auto* c = static_cast<Collector*>(data);
  if (!c->current.fields.empty() && !(c->current.fields.size() == 1 && c->current.fields[0].empty())) {
    c->current.line = c->line;
    c->records.push_back(std::move(c->current));
  }
  c->current = Record{};
  c->line += 1;
}

std::vector<Record> tokenize(std::string_view raw, const std::string& source, unsigned char delimiter) {
  std::string text;
  text.reserve(raw.size());
  int line = 1;
  for (std::size_t i = 0; i < raw.size(); ++i) {
    if (raw[i] == '\n') ++line;
    if (raw[i] == '\r') {
      if (i + 1 < raw.size() && raw[i + 1] == '\n') continue;
      throw LogFileError(source, line, "", "a carriage return without a line feed; lines must end in LF or CRLF");
    }
    if (raw[i] == '"') throw LogFileError(source, line, "", "a quote character; log cells are plain numbers");
    text.push_back(raw[i]);
  }
  csv_parser p;
  // No quoting in logs (refused above), so every '\n' ends exactly one record: line numbers are exact.
  if (csv_init(&p, CSV_STRICT | CSV_REPALL_NL | CSV_STRICT_FINI | CSV_APPEND_NULL) != 0)
    throw std::runtime_error("libcsv: cannot initialise the parser");
  csv_set_delim(&p, delimiter);
  Collector c;
  const std::size_t parsed = csv_parse(&p, text.data(), text.size(), on_field, on_record_end, &c);
  const bool ok = parsed == text.size() && csv_fini(&p, on_field, on_record_end, &c) == 0;
  const int error = csv_error(&p);
  csv_free(&p);
  if (!ok) throw LogFileError(source, c.line, "", std::string("not a valid table: ") + csv_strerror(error));
  return c.records;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

std::optional<double> to_number(const std::string& cell) {
  const std::string s = trim(cell);
  if (s.empty()) return std::nullopt;
  const char* begin = s.data();
  if (*begin == '+') ++begin;  // from_chars takes no leading '+'
  double v = 0.0;
  const auto [end, ec] = std::from_chars(begin, s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

// The text a table starts at. A spreadsheet's "CSV UTF-8" begins with a byte-order mark, which
// would otherwise be part of the first column's name ("time_s missing from the header"); zbar's
// own JSON (a study, a model, a tare) given where a table belongs is named as such.
std::string_view table_text(std::string_view text, const std::string& source, bool log) {
  if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return text;
  const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(first), '\n'));
  if (text[first] == '{')
    throw LogFileError(source, line, "",
                       log ? "a JSON document, not a sensor log; a log is a CSV table whose header starts with time_s "
                             "(zbar simulate-run --out writes one)"
                           : "a JSON document, not a CSV table with a header");
  // A machine or scenario file given where a log belongs (the files of `zbar estimate [MACHINE]
  // LOG.csv` the other way round): a TOML table or comment line first.
  if (text[first] == '[' || text[first] == '#')
    throw LogFileError(source, line, "",
                       log ? "a TOML file (a machine or a scenario?), not a sensor log; a machine file comes before "
                             "the log: zbar COMMAND [MACHINE.toml] LOG.csv"
                           : "a TOML file (a machine or a scenario?), not a CSV table with a header");
  return text;
}

struct RowError {
  std::string column;
  std::string reason;
};

}  // namespace

SensorLog parse_log(std::string_view text, const std::string& source, const LogReadOptions& options) {
  text = table_text(text, source, true);
  const auto first_newline = text.find('\n');
  const std::string_view first_line = text.substr(0, first_newline);
  const bool study = first_line.find('\t') != std::string_view::npos;
  const std::vector<Record> records = tokenize(text, source, study ? '\t' : ',');
  if (records.empty()) throw LogFileError(source, 0, "", "the file is empty; a log needs a header and rows");
  const Record& header = records.front();

  SensorLog log;
  log.source = source;
  log.layout = study ? LogLayout::ReferenceStudy : LogLayout::VirtualLoader;
  std::array<int, kSensorCount> at;
  at.fill(-1);
  std::vector<std::string> names;
  for (const std::string& h : header.fields) names.push_back(trim(h));
  for (std::size_t i = 0; i < names.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (names[i] == names[j])
        throw LogFileError(source, header.line, names[i], "appears twice in the header");
  std::vector<int> extra_at;
  for (std::size_t i = 0; i < names.size(); ++i) {
    bool known = false;
    const std::size_t count = study ? kStudyNames.size() : kLoaderNames.size();
    for (std::size_t c = 0; c < count; ++c)
      if (names[i] == (study ? kStudyNames[c] : kLoaderNames[c])) {
        at[c] = static_cast<int>(i);
        known = true;
      }
    if (!known) {
      if (names[i].empty()) throw LogFileError(source, header.line, "", "an empty column name in the header");
      extra_at.push_back(static_cast<int>(i));
      log.extra[names[i]];
    }
  }
  // A spreadsheet set to another list separator writes the whole header as one field.
  if (!study && names.size() == 1 && names[0].find(';') != std::string::npos)
    throw LogFileError(source, header.line, "",
                       "the header is one column with ';' in it: a log is separated by commas (a spreadsheet's "
                       "list separator set to ';' writes semicolons, and often decimal commas)");
  for (std::size_t c = 0; c < kAx; ++c)
    if (at[c] < 0) {
      const std::string_view want = study ? kStudyNames[c] : kLoaderNames[c];
      for (const std::string& n : names)
        if (n.size() == want.size() && std::equal(n.begin(), n.end(), want.begin(), [](char x, char y) {
              return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
            }))
          throw LogFileError(source, header.line, std::string(want),
                             "missing from the header, which has '" + n + "': column names are case-sensitive");
      std::string list;
      for (std::size_t k = 0; k < kAx; ++k)
        list += (list.empty() ? "" : study ? "\t" : ",") + std::string(study ? kStudyNames[k] : kLoaderNames[k]);
      throw LogFileError(source, header.line, std::string(study ? kStudyNames[c] : kLoaderNames[c]),
                         "missing from the header; a log starts with " + list);
    }
  if ((at[kAx] < 0) != (at[kAy] < 0))
    throw LogFileError(source, header.line, at[kAx] < 0 ? "accel_x_mps2" : "accel_y_mps2",
                       "missing; the accelerometer columns come as a pair");
  log.has_accelerometer = at[kAx] >= 0;

  const std::size_t expected = header.fields.size();
  std::vector<double> cells(expected);
  for (std::size_t r = 1; r < records.size(); ++r) {
    const Record& rec = records[r];
    std::optional<RowError> bad;
    if (rec.fields.size() != expected) {
      bad = RowError{"", std::to_string(rec.fields.size()) + " cells, but the header has " + std::to_string(expected)};
    } else {
      for (std::size_t i = 0; i < expected && !bad; ++i) {
        const auto v = to_number(rec.fields[i]);
        if (!v)
          bad = RowError{names[i], "value '" + rec.fields[i] + "' is not a finite number"};
        else
          cells[i] = *v;
      }
      if (!bad && !log.time_s.empty() && !(cells[static_cast<std::size_t>(at[kTime])] > log.time_s.back())) {
        std::ostringstream m;
        m << "time " << cells[static_cast<std::size_t>(at[kTime])] << " does not increase (the row before, line "
          << log.lines.back() << ", is at " << log.time_s.back() << ")";
        bad = RowError{names[static_cast<std::size_t>(at[kTime])], m.str()};
      }
    }
    if (bad) {
      if (!options.skip_bad_rows) throw LogFileError(source, rec.line, bad->column, bad->reason);
      log.skipped.push_back(SkippedRow{rec.line, bad->column, bad->reason});
      continue;
    }
    auto cell = [&](Sensor s) { return cells[static_cast<std::size_t>(at[s])]; };
    SensorRow row;
    row.boom_rod_kPa = cell(kBoomRod);
    row.boom_head_kPa = cell(kBoomHead);
    row.boom_pos_pct = cell(kBoomPos);
    row.bucket_rod_kPa = cell(kBucketRod);
    row.bucket_head_kPa = cell(kBucketHead);
    row.bucket_pos_pct = cell(kBucketPos);
    if (log.has_accelerometer) {
      row.accel_x_mps2 = cell(kAx);
      row.accel_y_mps2 = cell(kAy);
    }
    log.time_s.push_back(cell(kTime));
    log.rows.push_back(row);
    log.lines.push_back(rec.line);
    for (int i : extra_at) log.extra[names[static_cast<std::size_t>(i)]].push_back(cells[static_cast<std::size_t>(i)]);
  }
  if (log.rows.empty())
    throw LogFileError(source, 0, "",
                       log.skipped.empty() ? "no rows after the header" : "every row is damaged; nothing to estimate");
  return log;
}

const std::vector<double>& NumericTable::column(const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return columns[i];
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
  throw LogFileError(source, 1, name, "not in the header (" + list + ")");
}

NumericTable parse_table(std::string_view text, const std::string& source, bool skip_bad_rows) {
  text = table_text(text, source, false);
  const std::string_view first_line = text.substr(0, text.find('\n'));
  const std::vector<Record> records =
      tokenize(text, source, first_line.find('\t') != std::string_view::npos ? '\t' : ',');
  if (records.empty()) throw LogFileError(source, 0, "", "the file is empty; it needs a header and rows");
  NumericTable t;
  t.source = source;
  for (const std::string& h : records.front().fields) t.names.push_back(trim(h));
  t.columns.resize(t.names.size());
  std::vector<double> cells(t.names.size());
  for (std::size_t r = 1; r < records.size(); ++r) {
    const Record& rec = records[r];
    std::optional<RowError> bad;
    if (rec.fields.size() != t.names.size())
      bad = RowError{"", std::to_string(rec.fields.size()) + " cells, but the header has " +
                             std::to_string(t.names.size())};
    for (std::size_t i = 0; !bad && i < t.names.size(); ++i) {
      const auto v = to_number(rec.fields[i]);
      if (!v) bad = RowError{t.names[i], "value '" + rec.fields[i] + "' is not a finite number"};
      else cells[i] = *v;
    }
    if (bad) {
      if (!skip_bad_rows) throw LogFileError(source, rec.line, bad->column, bad->reason);
      t.skipped.push_back(SkippedRow{rec.line, bad->column, bad->reason});
      continue;
    }
    for (std::size_t i = 0; i < cells.size(); ++i) t.columns[i].push_back(cells[i]);
    t.lines.push_back(rec.line);
  }
  return t;
}

NumericTable read_table(const std::filesystem::path& path, bool skip_bad_rows) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw LogFileError(path.string(), 0, "", "cannot open the file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_table(ss.str(), path.string(), skip_bad_rows);
}

SensorLog read_log(const std::filesystem::path& path, const LogReadOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw LogFileError(path.string(), 0, "", "cannot open the log");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_log(ss.str(), path.string(), options);
}

}  // namespace zbar::estimator
