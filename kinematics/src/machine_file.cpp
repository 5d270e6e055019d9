#include "zbar/kinematics/machine_file.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <toml++/toml.h>

#include "zbar/kinematics/enum_names.hpp"
#include "zbar/kinematics/toml_reader.hpp"
#include "zbar/kinematics/validation.hpp"

namespace zbar::embedded {
extern const std::string_view default_machine_toml;
}

namespace zbar {

MachineFileError::MachineFileError(std::string source, int line, std::string field, const std::string& message)
    : std::runtime_error(source + ":" + (line > 0 ? std::to_string(line) + ":" : std::string()) +
                         (field.empty() ? std::string(" ") : " field '" + field + "': ") + message),
      source_(std::move(source)),
      line_(line),
      field_(std::move(field)) {}

namespace {

TomlReader machine_reader(const std::string& source) {
  return TomlReader(source, [source](int line, const std::string& field, const std::string& message) {
    throw MachineFileError(source, line, field, message);
  });
}

ToleranceModel parse_tolerance_model(TomlReader& r, const toml::table& t, const std::string& s) {
  if (ToleranceModel m; FromString(s, &m)) return m;
  r.fail(t.get("model"), "tolerance.model", "value \"" + s + "\": expected " + name_list(kToleranceModels, "\""));
}
ToleranceDistribution parse_distribution(TomlReader& r, const toml::table& t, const std::string& s) {
  if (ToleranceDistribution d; FromString(s, &d)) return d;
  r.fail(t.get("distribution"), "tolerance.distribution",
         "value \"" + s + "\": expected " + name_list(kToleranceDistributions, "\""));
}

CylinderSpec parse_cylinder(TomlReader& r, const toml::table& t, const std::string& path) {
  r.only(t, path, {"count", "bore_mm", "rod_mm", "retracted_mm", "stroke_mm", "relief_MPa"});
  CylinderSpec c;
  c.count = r.integer(t, "count", path + ".count");
  c.bore_mm = *r.number(t, "bore_mm", path + ".bore_mm", true);
  c.rod_mm = *r.number(t, "rod_mm", path + ".rod_mm", true);
  c.retracted_mm = *r.number(t, "retracted_mm", path + ".retracted_mm", true);
  c.stroke_mm = *r.number(t, "stroke_mm", path + ".stroke_mm", true);
  c.relief_MPa = *r.number(t, "relief_MPa", path + ".relief_MPa", true);
  return c;
}

Machine parse_machine(TomlReader& r, std::string_view text) {
  const toml::table root = r.parse(text);
  r.only(root, "", {"machine", "joints", "bores", "tolerance", "bodies", "payload", "cylinders", "sensors"});
  Machine m;
  const toml::table& mt = *r.table(root, "machine", "machine", true, nullptr);
  r.only(mt, "machine", {"name", "full_scale_payload_kg"});
  m.name = *r.string(mt, "name", "machine.name", true);
  m.full_scale_payload_kg = *r.number(mt, "full_scale_payload_kg", "machine.full_scale_payload_kg", true);

  const toml::table& jt = *r.table(root, "joints", "joints", true, nullptr);
  r.only(jt, "joints", {"A", "B", "C", "D", "E", "F", "G", "H", "I"});
  for (int j = 0; j < kJointCount; ++j) {
    const std::string key(kJointNames[j]);
    m.joints[j] = *r.vec2(jt, key, "joints." + key, true);
  }
  m.bores = m.nominal_bores();

  if (const toml::table* bt = r.table(root, "bores", "bores", false, nullptr)) {
    r.only(*bt, "bores", {"frame", "boom", "bell_crank", "bucket_link", "bucket"});
    for (const auto& [bk, bn] : *bt) {
      const std::string body_name(bk.str());
      const Body body = *body_from_name(body_name);
      const std::string path = "bores." + body_name;
      const toml::table* bodyt = r.table(*bt, bk.str(), path, true, bt);
      for (const auto& [jk, jn] : *bodyt) {
        const auto joint = joint_from_name(jk.str());
        const auto bore = joint ? bore_of(body, *joint) : std::nullopt;
        if (!bore) r.fail(&jn, path + "." + std::string(jk.str()), "the " + body_name + " has no bore at this joint");
        m.bores[index(*bore)] = *r.vec2(*bodyt, jk.str(), path + "." + std::string(jk.str()), true);
        m.bore_is_as_built[index(*bore)] = true;
      }
    }
  }

  const toml::table& tt = *r.table(root, "tolerance", "tolerance", true, nullptr);
  r.only(tt, "tolerance", {"model", "radius_mm", "distribution", "containment", "overrides"});
  m.tolerance.model = parse_tolerance_model(r, tt, r.string(tt, "model", "tolerance.model", false).value_or("bore"));
  m.tolerance.radius_mm = *r.number(tt, "radius_mm", "tolerance.radius_mm", true);
  m.tolerance.distribution =
      parse_distribution(r, tt, r.string(tt, "distribution", "tolerance.distribution", false).value_or("normal"));
  m.tolerance.containment = r.number(tt, "containment", "tolerance.containment", false).value_or(0.95);
  if (const toml::table* ot = r.table(tt, "overrides", "tolerance.overrides", false, &tt)) {
    r.only(*ot, "tolerance.overrides", {"A", "B", "C", "D", "E", "F", "G", "H", "I"});
    for (const auto& [k, v] : *ot) {
      const Joint j = *joint_from_name(k.str());
      m.tolerance.joint_radius_mm[index(j)] =
          *r.number(*ot, k.str(), "tolerance.overrides." + std::string(k.str()), true);
    }
  }

  const toml::table& bodies = *r.table(root, "bodies", "bodies", true, nullptr);
  r.only(bodies, "bodies", {"boom", "bell_crank", "bucket_link", "bucket"});
  for (Body b : {Body::Boom, Body::BellCrank, Body::BucketLink, Body::Bucket}) {
    const std::string path = "bodies." + std::string(name(b));
    const toml::table& t = *r.table(bodies, name(b), path, true, &bodies);
    r.only(t, path, {"mass_kg", "cg", "inertia_kgm2"});
    m.bodies[index(b)].mass_kg = *r.number(t, "mass_kg", path + ".mass_kg", true);
    m.bodies[index(b)].cg = *r.vec2(t, "cg", path + ".cg", true);
    m.bodies[index(b)].inertia_kgm2 = r.number(t, "inertia_kgm2", path + ".inertia_kgm2", false);
  }

  const toml::table& pt = *r.table(root, "payload", "payload", true, nullptr);
  r.only(pt, "payload", {"cg"});
  m.payload_cg = *r.vec2(pt, "cg", "payload.cg", true);

  const toml::table& ct = *r.table(root, "cylinders", "cylinders", true, nullptr);
  r.only(ct, "cylinders", {"boom", "bucket"});
  m.boom_cylinder = parse_cylinder(r, *r.table(ct, "boom", "cylinders.boom", true, &ct), "cylinders.boom");
  m.bucket_cylinder = parse_cylinder(r, *r.table(ct, "bucket", "cylinders.bucket", true, &ct), "cylinders.bucket");

  if (const toml::table* st = r.table(root, "sensors", "sensors", false, nullptr)) {
    r.only(*st, "sensors", {"boom_stroke_offset_mm", "bucket_stroke_offset_mm"});
    m.sensors.boom_stroke_offset_mm =
        r.number(*st, "boom_stroke_offset_mm", "sensors.boom_stroke_offset_mm", false).value_or(0.0);
    m.sensors.bucket_stroke_offset_mm =
        r.number(*st, "bucket_stroke_offset_mm", "sensors.bucket_stroke_offset_mm", false).value_or(0.0);
  }
  return m;
}

}  // namespace

Model parse_model(std::string_view toml_text, const std::string& source) {
  TomlReader r = machine_reader(source);
  Machine m = parse_machine(r, toml_text);
  if (auto p = find_problem(m)) throw MachineFileError(source, r.line_of(p->field), p->field, p->message);
  return Model::create(std::move(m));
}

Model load_model(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw MachineFileError(path.string(), 0, "", "cannot open the machine file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_model(ss.str(), path.string());
}

std::string_view default_machine_text() { return embedded::default_machine_toml; }

Model default_model() { return parse_model(default_machine_text(), "<default:zbar-15t>"); }

Model load_model_or_default(const std::string& path) { return path.empty() ? default_model() : load_model(path); }

namespace {

// Shortest text that reads back to the same double (std::to_chars), so a value carries the
// precision it has: 0.95, not 0.94999999999999996. Always with a '.' or exponent: TOML floats.
std::string number_text(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  std::string out(buf, res.ptr);
  if (out.find_first_of(".en") == std::string::npos) out += ".0";
  return out;
}
std::string pair_text(const Vec2& v) { return "[" + number_text(v.x()) + ", " + number_text(v.y()) + "]"; }
std::string string_text(const std::string& v) {
  std::ostringstream os;
  os << toml::value<std::string>(v);  // toml++ quotes and escapes
  return os.str();
}

}  // namespace

std::string to_toml(const Machine& m, std::string_view provenance) {
  // Written section by section in the order of examples/machines/zbar-15t.toml, so a written
  // file reads like one written by hand (toml++ would sort the tables by name).
  std::ostringstream os;
  os << "# zbar machine file. Lengths mm, masses kg, pressures MPa; front-frame system at the\n"
        "# reference pose, x forward, y up.\n";
  std::string_view rest = provenance;
  while (!rest.empty()) {
    const std::size_t nl = rest.find('\n');
    os << "# " << rest.substr(0, nl) << "\n";
    rest = nl == std::string_view::npos ? std::string_view() : rest.substr(nl + 1);
  }
  auto key = [&](std::string_view k, const std::string& text) { os << k << " = " << text << "\n"; };

  os << "\n[machine]\n";
  key("name", string_text(m.name));
  key("full_scale_payload_kg", number_text(m.full_scale_payload_kg));

  os << "\n[joints]\n";
  for (int j = 0; j < kJointCount; ++j) key(kJointNames[j], pair_text(m.joints[j]));

  for (Body body : {Body::Frame, Body::Boom, Body::BellCrank, Body::BucketLink, Body::Bucket}) {
    bool header = false;
    for (int b = 0; b < kBoreCount; ++b) {
      if (kBoreInfo[b].body != body) continue;
      if (!m.bore_is_as_built[b] && m.bores[b] == m.joints[index(kBoreInfo[b].joint)]) continue;
      if (!header) os << "\n[bores." << name(body) << "]\n";
      header = true;
      key(name(kBoreInfo[b].joint), pair_text(m.bores[b]));
    }
  }

  const ToleranceSpec& t = m.tolerance;
  os << "\n[tolerance]\n";
  key("model", string_text(ToString(t.model)));
  key("radius_mm", number_text(t.radius_mm));
  key("distribution", string_text(ToString(t.distribution)));
  key("containment", number_text(t.containment));
  bool overrides = false;
  for (int j = 0; j < kJointCount; ++j) {
    if (!t.joint_radius_mm[j]) continue;
    if (!overrides) os << "\n[tolerance.overrides]\n";
    overrides = true;
    key(kJointNames[j], number_text(*t.joint_radius_mm[j]));
  }

  for (Body b : {Body::Boom, Body::BellCrank, Body::BucketLink, Body::Bucket}) {
    const MassProperties& mp = m.bodies[index(b)];
    os << "\n[bodies." << name(b) << "]\n";
    key("mass_kg", number_text(mp.mass_kg));
    key("cg", pair_text(mp.cg));
    if (mp.inertia_kgm2) key("inertia_kgm2", number_text(*mp.inertia_kgm2));
  }

  os << "\n[payload]\n";
  key("cg", pair_text(m.payload_cg));

  for (auto [label, c] : {std::pair{"boom", &m.boom_cylinder}, std::pair{"bucket", &m.bucket_cylinder}}) {
    os << "\n[cylinders." << label << "]\n";
    key("count", std::to_string(c->count));
    key("bore_mm", number_text(c->bore_mm));
    key("rod_mm", number_text(c->rod_mm));
    key("retracted_mm", number_text(c->retracted_mm));
    key("stroke_mm", number_text(c->stroke_mm));
    key("relief_MPa", number_text(c->relief_MPa));
  }
  // Written only when set, so a drawing's file stays as it was.
  if (m.sensors.boom_stroke_offset_mm != 0.0 || m.sensors.bucket_stroke_offset_mm != 0.0) {
    os << "\n[sensors]\n";
    key("boom_stroke_offset_mm", number_text(m.sensors.boom_stroke_offset_mm));
    key("bucket_stroke_offset_mm", number_text(m.sensors.bucket_stroke_offset_mm));
  }
  return os.str();
}

}  // namespace zbar
