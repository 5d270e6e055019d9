#include "zbar/simulation/scenario.hpp"

#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>

#include <toml++/toml.h>

#include "zbar/kinematics/toml_reader.hpp"

namespace zbar::simulation {

ScenarioFileError::ScenarioFileError(std::string source, int line, std::string field, const std::string& message)
    : std::runtime_error(source + ":" + (line > 0 ? std::to_string(line) + ":" : std::string()) +
                         (field.empty() ? std::string(" ") : " field '" + field + "': ") + message),
      source_(std::move(source)),
      line_(line),
      field_(std::move(field)) {}

double Scenario::duration_s() const {
  double t = 0.0;
  for (const Segment& s : segments) t += s.duration_s;
  return t;
}

const char* name(RoadClass c) {
  switch (c) {
    case RoadClass::Level: return "level";
    case RoadClass::A: return "A";
    case RoadClass::B: return "B";
    case RoadClass::C: return "C";
    case RoadClass::D: return "D";
    case RoadClass::E: return "E";
    case RoadClass::F: return "F";
    case RoadClass::G: return "G";
    case RoadClass::H: return "H";
  }
  return "?";
}

namespace {

std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

TomlReader scenario_reader(const std::string& source) {
  return TomlReader(source, [source](int line, const std::string& field, const std::string& message) {
    throw ScenarioFileError(source, line, field, message);
  });
}

constexpr double kInf = 1e300;

// A table of plain numbers: key, file scale (to SI), range, target.
struct NumberField {
  std::string_view key;
  double lo, hi, scale;
  std::function<void(double)> set;
};

void read_numbers(TomlReader& r, const toml::table& t, const std::string& path, const std::vector<NumberField>& fields,
                  std::initializer_list<std::string_view> extra = {}) {
  for (const auto& [k, v] : t) {
    bool ok = false;
    for (const auto& f : fields) ok = ok || f.key == k.str();
    for (auto e : extra) ok = ok || e == k.str();
    if (!ok) {
      std::string list;
      for (const auto& f : fields) list += (list.empty() ? "" : ", ") + std::string(f.key);
      for (auto e : extra) list += ", " + std::string(e);
      r.fail(&v, path + "." + std::string(k.str()), "unknown key; expected one of: " + list);
    }
  }
  for (const auto& f : fields) {
    double v;
    if (r.number_in(t, f.key, path + "." + std::string(f.key), f.lo, f.hi, v)) f.set(v * f.scale);
  }
}

CylinderCommand parse_command(TomlReader& r, const toml::table& t, const std::string& path, const std::string& which) {
  CylinderCommand c;
  r.number_in(t, which + "_lever", path + "." + which + "_lever", -1.0, 1.0, c.lever);
  double target;
  if (r.number_in(t, which + "_target_pct", path + "." + which + "_target_pct", 0.0, 100.0, target)) {
    c.target_pct = target;
    if (!t.get(which + "_lever")) r.fail(t.get(which + "_target_pct"), path + "." + which + "_target_pct",
                                         "a target needs " + which + "_lever (how far the operator opens the lever)");
  }
  return c;
}

void parse_plant(TomlReader& r, const toml::table& root, PlantParameters& p) {
  if (const toml::table* t = r.table(root, "vehicle", "vehicle")) {
    VehicleParameters& v = p.vehicle;
    auto opt = [](std::optional<double>& o) { return [&o](double x) { o = x; }; };
    auto val = [](double& o) { return [&o](double x) { o = x; }; };
    read_numbers(r, *t, "vehicle",
                 {{"chassis_mass_kg", 1.0, kInf, 1.0, opt(v.chassis_mass_kg)},
                  {"operating_weight_per_payload", 1.0, 20.0, 1.0, val(v.operating_weight_per_payload)},
                  {"front_axle_x_mm", -kInf, kInf, 1e-3, opt(v.front_axle_x_m)},
                  {"front_axle_y_mm", -kInf, kInf, 1e-3, opt(v.front_axle_y_m)},
                  {"wheelbase_mm", 100.0, kInf, 1e-3, opt(v.wheelbase_m)},
                  {"chassis_cg_x_mm", -kInf, kInf, 1e-3, opt(v.chassis_cg_x_m)},
                  {"chassis_cg_y_mm", -kInf, kInf, 1e-3, opt(v.chassis_cg_y_m)},
                  {"static_tipping_load_per_payload", 1.0, 10.0, 1.0, val(v.static_tipping_load_per_payload)},
                  {"pitch_limit_deg", 0.5, 80.0, 3.14159265358979323846 / 180.0, val(v.pitch_limit_rad)},
                  {"chassis_pitch_inertia_kgm2", 1.0, kInf, 1.0, opt(v.chassis_pitch_inertia_kgm2)},
                  {"tyre_stiffness_N_per_m", 1e3, 1e9, 1.0, opt(v.tyre_vertical_stiffness_N_per_m)},
                  {"tyre_damping_Ns_per_m", 0.0, 1e8, 1.0, opt(v.tyre_vertical_damping_Ns_per_m)},
                  {"tyre_radius_mm", 50.0, 5000.0, 1e-3, opt(v.tyre_radius_m)},
                  {"longitudinal_stiffness_N_per_m", 1e3, 1e10, 1.0, opt(v.tyre_longitudinal_stiffness_N_per_m)},
                  {"longitudinal_damping_Ns_per_m", 0.0, 1e9, 1.0, opt(v.tyre_longitudinal_damping_Ns_per_m)},
                  {"traction_coefficient", 0.01, 2.0, 1.0, val(v.traction_coefficient)},
                  {"contact_length_mm", 0.0, 3000.0, 1e-3, val(v.contact_length_m)},
                  {"acceleration_mps2", 0.01, 10.0, 1.0, val(v.acceleration_mps2)},
                  {"braking_mps2", 0.01, 10.0, 1.0, val(v.braking_mps2)},
                  {"accelerometer_x_mm", -kInf, kInf, 1e-3, opt(v.accelerometer_x_m)},
                  {"accelerometer_y_mm", -kInf, kInf, 1e-3, opt(v.accelerometer_y_m)}});
  }
  if (const toml::table* t = r.table(root, "hydraulics", "hydraulics")) {
    HydraulicParameters& h = p.hydraulics;
    auto opt = [](std::optional<double>& o) { return [&o](double x) { o = x; }; };
    auto val = [](double& o) { return [&o](double x) { o = x; }; };
    read_numbers(r, *t, "hydraulics",
                 {{"oil_density_kg_per_m3", 600.0, 1200.0, 1.0, val(h.oil_density_kg_per_m3)},
                  {"oil_bulk_modulus_MPa", 100.0, 5000.0, 1e6, val(h.oil_bulk_modulus_Pa)},
                  {"air_fraction", 0.0, 0.2, 1.0, val(h.air_fraction_at_atmosphere)},
                  {"air_polytropic_index", 1.0, 1.4, 1.0, val(h.air_polytropic_index)},
                  {"hose_bulk_modulus_MPa", 10.0, 1e5, 1e6, val(h.hose_bulk_modulus_Pa)},
                  {"boom_head_hose_L", 0.0, 100.0, 1.0, opt(h.boom_head_hose_L)},
                  {"boom_rod_hose_L", 0.0, 100.0, 1.0, opt(h.boom_rod_hose_L)},
                  {"bucket_head_hose_L", 0.0, 100.0, 1.0, opt(h.bucket_head_hose_L)},
                  {"bucket_rod_hose_L", 0.0, 100.0, 1.0, opt(h.bucket_rod_hose_L)},
                  {"dead_length_mm", 1.0, 500.0, 1e-3, val(h.dead_length_m)},
                  {"pump_displacement_cm3", 1.0, 2000.0, 1e-6, opt(h.pump_displacement_m3_per_rev)},
                  {"load_sense_margin_MPa", 0.1, 10.0, 1e6, val(h.load_sense_margin_Pa)},
                  {"pump_regulation_band_MPa", 0.01, 10.0, 1e6, val(h.pump_regulation_band_Pa)},
                  {"pump_line_L", 0.01, 100.0, 1.0, val(h.pump_line_L)},
                  {"tank_MPa", 0.0, 2.0, 1e6, val(h.tank_Pa)},
                  {"spool_area_mm2", 0.1, 10000.0, 1e-6, opt(h.spool_area_m2)},
                  {"spool_overlap", 0.0, 0.9, 1.0, val(h.spool_overlap)},
                  {"discharge_coefficient", 0.1, 1.0, 1.0, val(h.discharge_coefficient)},
                  {"laminar_transition_MPa", 0.001, 5.0, 1e6, val(h.laminar_transition_Pa)},
                  {"port_relief_factor", 1.0, 2.0, 1.0, val(h.port_relief_factor)},
                  {"lever_ramp_s", 0.01, 10.0, 1.0, val(h.lever_ramp_s)},
                  {"target_band", 0.001, 0.5, 1.0, val(h.target_band_fraction)},
                  {"cushion_length_mm", 0.0, 200.0, 1e-3, val(h.cushion_length_m)},
                  {"cushion_damping_Ns_per_m", 0.0, 1e9, 1.0, val(h.cushion_damping_Ns_per_m)}});
  }
  if (const toml::table* t = r.table(root, "friction", "friction")) {
    FrictionParameters& f = p.friction;
    auto opt = [](std::optional<double>& o) { return [&o](double x) { o = x; }; };
    auto val = [](double& o) { return [&o](double x) { o = x; }; };
    read_numbers(r, *t, "friction",
                 {{"seal_coulomb_N", 0.0, 1e6, 1.0, opt(f.seal_coulomb_N)},
                  {"seal_coulomb_per_force", 0.0, 0.5, 1.0, val(f.seal_coulomb_per_force)},
                  {"seal_static_ratio", 1.0, 5.0, 1.0, val(f.seal_static_ratio)},
                  {"stribeck_velocity_mmps", 0.01, 1000.0, 1e-3, val(f.stribeck_velocity_mps)},
                  {"smoothing_velocity_mmps", 0.01, 100.0, 1e-3, val(f.smoothing_velocity_mps)},
                  {"seal_viscous_Ns_per_m", 0.0, 1e8, 1.0, opt(f.seal_viscous_Ns_per_m)},
                  {"seal_viscous_per_MPa_Ns_per_m", 0.0, 1e7, 1.0, opt(f.seal_viscous_per_MPa_Ns_per_m)},
                  {"viscosity_40C_mm2_per_s", 1.0, 1000.0, 1.0, val(f.viscosity_40C_mm2_per_s)},
                  {"viscosity_100C_mm2_per_s", 0.5, 200.0, 1.0, val(f.viscosity_100C_mm2_per_s)},
                  {"pin_coefficient", 0.0, 1.0, 1.0, val(f.pin_friction_coefficient)}},
                 {"pin_radius_mm"});
    if (const toml::table* pr = r.table(*t, "pin_radius_mm", "friction.pin_radius_mm")) {
      r.only(*pr, "friction.pin_radius_mm", {"A", "B", "C", "D", "E", "F", "G", "H", "I"});
      for (int j = 0; j < kJointCount; ++j) {
        const std::string key(kJointNames[j]);
        r.number_in(*pr, key, "friction.pin_radius_mm." + key, 1.0, 1000.0, f.pin_radius_m[j], 1e-3);
      }
    }
    if (f.viscosity_100C_mm2_per_s >= f.viscosity_40C_mm2_per_s)
      r.fail(t, "friction.viscosity_100C_mm2_per_s", "value " + num(f.viscosity_100C_mm2_per_s) +
                                                         ": must be below the 40 C viscosity");
  }
  if (const toml::table* t = r.table(root, "sensors", "sensors")) {
    SensorParameters& s = p.sensors;
    auto val = [](double& o) { return [&o](double x) { o = x; }; };
    read_numbers(r, *t, "sensors",
                 {{"pressure_full_scale_MPa", 1.0, 200.0, 1e6, val(s.pressure_full_scale_Pa)},
                  {"pressure_offset_sigma_kPa", 0.0, 1e4, 1e3, val(s.pressure_offset_sigma_Pa)},
                  {"pressure_gain_sigma", 0.0, 0.2, 1.0, val(s.pressure_gain_sigma)},
                  {"pressure_noise_sigma_kPa", 0.0, 1e4, 1e3, val(s.pressure_noise_sigma_Pa)},
                  {"pressure_adc_bits", 4.0, 24.0, 1.0, val(s.pressure_adc_bits)},
                  {"stroke_gain_sigma", 0.0, 0.2, 1.0, val(s.stroke_gain_sigma)},
                  {"stroke_noise_sigma_pct", 0.0, 10.0, 1.0, val(s.stroke_noise_sigma_pct)},
                  {"stroke_quantum_pct", 0.0, 10.0, 1.0, val(s.stroke_quantum_pct)},
                  {"accel_offset_sigma_mps2", 0.0, 5.0, 1.0, val(s.accel_offset_sigma_mps2)},
                  {"accel_gain_sigma", 0.0, 0.2, 1.0, val(s.accel_gain_sigma)},
                  {"accel_noise_sigma_mps2", 0.0, 5.0, 1.0, val(s.accel_noise_sigma_mps2)},
                  {"lowpass_hz", 0.1, 100.0, 1.0, val(s.lowpass_hz)}});
  }
  if (const toml::table* t = r.table(root, "solver", "solver")) {
    SolverParameters& s = p.solver;
    auto val = [](double& o) { return [&o](double x) { o = x; }; };
    read_numbers(r, *t, "solver",
                 {{"absolute_tolerance", 1e-12, 1e-2, 1.0, val(s.absolute_tolerance)},
                  {"relative_tolerance", 1e-12, 1e-2, 1.0, val(s.relative_tolerance)}});
  }
  if (const toml::table* t = r.table(root, "payload", "payload")) {
    auto val = [](double& o) { return [&o](double x) { o = x; }; };
    read_numbers(r, *t, "payload", {{"inertia_m2_per_kg", 0.0, 10.0, 1.0, val(p.payload_inertia_m2_per_kg)}});
  }
}

}  // namespace

Scenario parse_scenario(std::string_view text, const std::string& source) {
  TomlReader r = scenario_reader(source);
  const toml::table root = r.parse(text);
  r.only(root, "", {"scenario", "start", "road", "segment", "vehicle", "hydraulics", "friction", "sensors", "solver",
                    "payload"});
  Scenario s;
  s.source = source;
  const toml::table* st = r.table(root, "scenario", "scenario");
  if (!st) r.fail(nullptr, "scenario", "missing table [scenario]");
  r.only(*st, "scenario", {"name", "description"});
  const auto nm = r.string(*st, "name", "scenario.name");
  if (!nm) r.fail(st, "scenario.name", "missing field 'name' (a string)");
  s.name = *nm;
  r.string(*st, "description", "scenario.description");

  if (const toml::table* t = r.table(root, "start", "start")) {
    r.only(*t, "start", {"boom_pct", "bucket_pct"});
    r.number_in(*t, "boom_pct", "start.boom_pct", 0.0, 100.0, s.start_boom_pct);
    r.number_in(*t, "bucket_pct", "start.bucket_pct", 0.0, 100.0, s.start_bucket_pct);
  }
  if (const toml::table* t = r.table(root, "road", "road")) {
    r.only(*t, "road", {"class"});
    if (auto c = r.string(*t, "class", "road.class")) {
      static const std::pair<const char*, RoadClass> classes[] = {
          {"level", RoadClass::Level}, {"A", RoadClass::A}, {"B", RoadClass::B}, {"C", RoadClass::C},
          {"D", RoadClass::D},         {"E", RoadClass::E}, {"F", RoadClass::F}, {"G", RoadClass::G},
          {"H", RoadClass::H}};
      bool found = false;
      for (const auto& [k, v] : classes)
        if (*c == k) s.road = v, found = true;
      if (!found) r.fail(t->get("class"), "road.class", "value \"" + *c + "\": expected \"level\" or an ISO 8608 class A..H");
    }
  }
  const toml::node* segs = root.get("segment");
  if (!segs) r.fail(nullptr, "segment", "missing [[segment]] entries (the operator's commands)");
  const toml::array* arr = segs->as_array();
  if (!arr || arr->empty()) r.fail(segs, "segment", "expected an array of tables [[segment]]");
  int i = 0;
  for (const toml::node& n : *arr) {
    const std::string path = "segment[" + std::to_string(i++) + "]";
    const toml::table* t = n.as_table();
    if (!t) r.fail(&n, path, "expected a table");
    r.only(*t, path, {"name", "duration_s", "speed_kmh", "engine_rpm", "boom_lever", "boom_target_pct", "bucket_lever",
                      "bucket_target_pct"});
    Segment seg;
    seg.name = r.string(*t, "name", path + ".name").value_or("");
    if (!r.number_in(*t, "duration_s", path + ".duration_s", 0.001, 1e6, seg.duration_s))
      r.fail(t, path + ".duration_s", "missing field 'duration_s' (a number of seconds)");
    if (std::abs(seg.duration_s * 1000.0 - std::round(seg.duration_s * 1000.0)) > 1e-6)
      r.fail(t->get("duration_s"), path + ".duration_s", "value " + num(seg.duration_s) + ": must be whole milliseconds");
    double kmh = 0.0;
    r.number_in(*t, "speed_kmh", path + ".speed_kmh", -60.0, 60.0, kmh);
    seg.speed_mps = kmh / 3.6;
    r.number_in(*t, "engine_rpm", path + ".engine_rpm", 0.0, 5000.0, seg.engine_rpm);
    seg.boom = parse_command(r, *t, path, "boom");
    seg.bucket = parse_command(r, *t, path, "bucket");
    s.segments.push_back(seg);
  }
  parse_plant(r, root, s.plant);
  return s;
}

Scenario load_scenario(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioFileError(path.string(), 0, "", "cannot open the scenario file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_scenario(ss.str(), path.string());
}

}  // namespace zbar::simulation
