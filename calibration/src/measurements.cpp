#include "zbar/calibration/measurements.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include <csv.h>

#include "zbar/kinematics/enum_names.hpp"
#include "zbar/kinematics/number_text.hpp"
#include "zbar/kinematics/pose.hpp"

namespace zbar::calibration {

MeasurementFileError::MeasurementFileError(std::string source, int line, const std::string& message)
    : std::runtime_error(source + ":" + (line > 0 ? std::to_string(line) + ": " : std::string(" ")) + message),
      source_(std::move(source)),
      line_(line) {}

const char* ToString(ObservationKind k) {
  switch (k) {
    case ObservationKind::Point: return "point";
    case ObservationKind::Angle: return "angle";
  }
  return "unknown";
}
bool FromString(std::string_view name, ObservationKind* k) { return value_named(kObservationKinds, name, k); }

std::string Observation::target() const {
  return kind == ObservationKind::Point ? std::string(zbar::name(joint)) : std::string(zbar::name(body));
}

int MeasurementSet::value_count() const {
  int n = 0;
  for (const Observation& o : observations) n += o.kind == ObservationKind::Point ? 2 : 1;
  return n;
}

namespace {

constexpr std::array<std::string_view, 9> kColumns{"pose", "boom_cyl_mm", "bucket_cyl_mm", "kind", "target",
                                                   "x_mm", "y_mm", "angle_deg", "sigma"};
enum Column { kPose, kBoomCyl, kBucketCyl, kKind, kTarget, kX, kY, kAngle, kSigma };

// One record as libcsv hands it over, with the line it started on.
struct Record {
  std::vector<std::string> fields;
  int line = 0;
};

struct Collector {
  std::vector<Record> records;
  Record current;
  int line = 1;  // line the current record started on
  int embedded_newlines = 0;
};

void on_field(void* s, std::size_t len, void* data) {
  auto* c = static_cast<Collector*>(data);
  std::string f(static_cast<const char*>(s), len);
  c->embedded_newlines += static_cast<int>(std::count(f.begin(), f.end(), '\n'));
  c->current.fields.push_back(std::move(f));
}

void on_record_end(int, void* data) {
  auto* c = static_cast<Collector*>(data);
  if (!c->current.fields.empty()) {
    c->current.line = c->line;
    c->records.push_back(std::move(c->current));
  }
  c->current = Record{};
  c->line += 1 + c->embedded_newlines;  // every record end is one '\n' (CRLF folded first)
  c->embedded_newlines = 0;
}

std::vector<Record> tokenize(std::string_view raw, const std::string& source) {
  std::string text;
  text.reserve(raw.size());
  for (std::size_t i = 0; i < raw.size(); ++i) {
    if (raw[i] == '\r') {
      if (i + 1 < raw.size() && raw[i + 1] == '\n') continue;
      const int line = 1 + static_cast<int>(std::count(raw.begin(), raw.begin() + static_cast<long>(i), '\n'));
      throw MeasurementFileError(source, line, "a carriage return without a line feed; lines must end in LF or CRLF");
    }
    text.push_back(raw[i]);
  }
  csv_parser p;
  if (csv_init(&p, CSV_STRICT | CSV_REPALL_NL | CSV_STRICT_FINI | CSV_APPEND_NULL) != 0)
    throw std::runtime_error("libcsv: cannot initialise the parser");
  Collector c;
  const std::size_t parsed = csv_parse(&p, text.data(), text.size(), on_field, on_record_end, &c);
  const bool ok = parsed == text.size() && csv_fini(&p, on_field, on_record_end, &c) == 0;
  const int error = csv_error(&p);
  csv_free(&p);
  if (!ok) {
    // A quote left open runs to the end of the file: name the line its record started on.
    const int line = parsed == text.size()
                         ? c.line
                         : 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(parsed), '\n'));
    throw MeasurementFileError(source, line, std::string("not valid CSV: ") + csv_strerror(error) +
                                                 " (a stray or unterminated quote?)");
  }
  return c.records;
}

class RowReader {
 public:
  RowReader(const std::string& source, const Record& r, const std::array<int, kColumns.size()>& at)
      : source_(source), record_(r), at_(at) {}

  [[noreturn]] void fail(const std::string& message) const { throw MeasurementFileError(source_, record_.line, message); }
  const std::string& text(Column c) const { return record_.fields[static_cast<std::size_t>(at_[c])]; }
  bool empty(Column c) const { return text(c).empty(); }
  double number(Column c) const {
    const std::string& s = text(c);
    if (s.empty()) fail("column '" + std::string(kColumns[c]) + "' is empty; it needs a number");
    double v = 0.0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v))
      fail("column '" + std::string(kColumns[c]) + "': value '" + s + "' is not a finite number");
    return v;
  }
  void require_empty(Column c, const char* kind) const {
    if (!empty(c))
      fail("column '" + std::string(kColumns[c]) + "': value '" + text(c) + "' must be empty for kind " + kind);
  }

 private:
  const std::string& source_;
  const Record& record_;
  const std::array<int, kColumns.size()>& at_;
};

std::string format_number(double v) { return exact_text(v); }

}  // namespace

MeasurementSet parse_measurements(std::string_view csv_text, const std::string& source) {
  // A spreadsheet's "CSV UTF-8" byte-order mark is not part of the first column's name.
  if (csv_text.starts_with("\xEF\xBB\xBF")) csv_text.remove_prefix(3);
  if (const auto first = csv_text.find_first_not_of(" \t\r\n");
      first != std::string_view::npos && csv_text[first] == '{')
    throw MeasurementFileError(source, 1,
                               "a JSON document, not measurements; they are a CSV table (zbar simulate-measurements "
                               "--out writes one)");
  const std::vector<Record> records = tokenize(csv_text, source);
  if (records.empty()) throw MeasurementFileError(source, 0, "the file is empty; it needs a header and observations");
  const Record& header = records.front();
  std::array<int, kColumns.size()> at;
  at.fill(-1);
  for (std::size_t i = 0; i < header.fields.size(); ++i) {
    const std::string& h = header.fields[i];
    const auto it = std::find(kColumns.begin(), kColumns.end(), h);
    if (it == kColumns.end()) {
      std::string list;
      for (auto c : kColumns) {
        if (!list.empty()) list += ',';
        list += c;
      }
      if (header.fields.size() == 1 && h.find(';') != std::string::npos)
        throw MeasurementFileError(source, header.line,
                                   "the header is one column with ';' in it: measurements are separated by commas (a "
                                   "spreadsheet's list separator set to ';' writes semicolons)");
      throw MeasurementFileError(source, header.line, "unknown column '" + h + "' in the header; expected " + list);
    }
    int& slot = at[static_cast<std::size_t>(it - kColumns.begin())];
    if (slot >= 0) throw MeasurementFileError(source, header.line, "column '" + h + "' appears twice in the header");
    slot = static_cast<int>(i);
  }
  for (std::size_t c = 0; c < kColumns.size(); ++c)
    if (at[c] < 0)
      throw MeasurementFileError(source, header.line, "missing column '" + std::string(kColumns[c]) + "' in the header");

  MeasurementSet m;
  m.source = source;
  std::map<std::string, std::size_t> pose_index;
  for (std::size_t r = 1; r < records.size(); ++r) {
    const Record& rec = records[r];
    const RowReader row(source, rec, at);
    if (rec.fields.size() != header.fields.size())
      row.fail(std::to_string(rec.fields.size()) + " fields, but the header has " + std::to_string(header.fields.size()));
    const std::string& pose_id = row.text(kPose);
    if (pose_id.empty()) row.fail("column 'pose' is empty; every row needs a pose id");
    const double boom = row.number(kBoomCyl), bucket = row.number(kBucketCyl);
    if (!(boom > 0.0)) row.fail("column 'boom_cyl_mm': value " + format_number(boom) + " must be a positive length");
    if (!(bucket > 0.0))
      row.fail("column 'bucket_cyl_mm': value " + format_number(bucket) + " must be a positive length");
    auto [it, inserted] = pose_index.try_emplace(pose_id, m.poses.size());
    if (inserted) {
      m.poses.push_back(MeasuredPose{pose_id, boom, bucket, rec.line});
    } else {
      const MeasuredPose& p = m.poses[it->second];
      // The readings of one pose are one reading of each sensor; text such as 1500 and
      // 1500.0 parses to the same double, so exact comparison is the honest test.
      if (p.boom_cyl_mm != boom || p.bucket_cyl_mm != bucket)
        row.fail("pose '" + pose_id + "' has readings boom_cyl_mm=" + format_number(boom) +
                 ", bucket_cyl_mm=" + format_number(bucket) + ", but line " + std::to_string(p.line) +
                 " gave it boom_cyl_mm=" + format_number(p.boom_cyl_mm) + ", bucket_cyl_mm=" +
                 format_number(p.bucket_cyl_mm) + "; every row of a pose carries the same readings");
    }
    Observation o;
    o.pose = it->second;
    o.line = rec.line;
    const std::string& kind = row.text(kKind);
    const std::string& target = row.text(kTarget);
    ObservationKind parsed_kind{};
    if (!FromString(kind, &parsed_kind))
      row.fail("column 'kind': unknown kind '" + kind + "'; expected " + name_list(kObservationKinds));
    if (parsed_kind == ObservationKind::Point) {
      o.kind = ObservationKind::Point;
      const auto j = joint_from_name(target);
      if (!j) row.fail("column 'target': unknown joint '" + target + "' for kind point; expected one of A, B, C, D, E, F, G, H, I");
      o.joint = *j;
      o.point_mm = Vec2(row.number(kX), row.number(kY));
      row.require_empty(kAngle, "point");
    } else {
      o.kind = ObservationKind::Angle;
      const auto b = body_from_name(target);
      if (!b || *b == Body::Frame)
        row.fail("column 'target': unknown body '" + target +
                 "' for kind angle; expected one of boom, bell_crank, bucket_link, bucket");
      o.body = *b;
      o.angle_deg = row.number(kAngle);
      row.require_empty(kX, "angle");
      row.require_empty(kY, "angle");
    }
    o.sigma = row.number(kSigma);
    if (!(o.sigma > 0.0))
      row.fail("column 'sigma': value " + format_number(o.sigma) + " must be positive (" +
               (o.kind == ObservationKind::Point ? "mm" : "deg") + ")");
    m.observations.push_back(o);
  }
  return m;
}

MeasurementSet read_measurements(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw MeasurementFileError(path.string(), 0, "cannot open the measurement file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_measurements(ss.str(), path.string());
}

void require_poses_assemble(const MeasurementSet& m, const Model& model) {
  PoseData<double> d;
  for (const MeasuredPose& p : m.poses) {
    const PoseStatus s = solve_pose(model.geometry(), p.boom_cyl_mm, p.bucket_cyl_mm, d);
    if (s != PoseStatus::Ok)
      throw MeasurementFileError(m.source, p.line,
                                 "pose '" + p.id + "' (boom_cyl_mm=" + format_number(p.boom_cyl_mm) +
                                     ", bucket_cyl_mm=" + format_number(p.bucket_cyl_mm) +
                                     ") does not assemble for the machine '" + model.machine().name + "': " +
                                     describe(s));
  }
}

std::string to_csv(const MeasurementSet& m) {
  std::string out;
  for (std::size_t c = 0; c < kColumns.size(); ++c) {
    if (c) out += ',';
    out += kColumns[c];
  }
  out += "\n";
  for (const Observation& o : m.observations) {
    const MeasuredPose& p = m.poses[o.pose];
    // Pose ids are written as given; quote them only if they need it.
    std::string id = p.id;
    if (id.find_first_of(",\"\n ") != std::string::npos) {
      std::string q = "\"";
      for (char ch : id) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
      id = q + "\"";
    }
    out += id + "," + format_number(p.boom_cyl_mm) + "," + format_number(p.bucket_cyl_mm) + "," + name(o.kind) + "," +
           o.target() + ",";
    if (o.kind == ObservationKind::Point)
      out += format_number(o.point_mm.x()) + "," + format_number(o.point_mm.y()) + ",,";
    else
      out += ",," + format_number(o.angle_deg) + ",";
    out += format_number(o.sigma) + "\n";
  }
  return out;
}

}  // namespace zbar::calibration
