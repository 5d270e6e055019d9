// zbar simulate-run: the virtual loader. Runs a scenario on one machine and writes the
// sensor log a controller would have recorded, with truth columns beside it.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "zbar/kinematics/machine_file.hpp"
#include "zbar/reports/io.hpp"
#include "zbar/simulation/simulate.hpp"

namespace zbar::cli {

namespace {

using Json = nlohmann::ordered_json;
using namespace zbar::simulation;

struct SimulateArgs {
  std::vector<std::string> files;  // [MACHINE] SCENARIO
  std::optional<double> payload_kg;
  std::optional<double> payload_after_kg, change_at_s;
  std::uint64_t seed = 1;
  std::string out, json, as_built;
  double oil_temp_C = 50.0;
  bool ideal = false, lossless = false;
};


// Columns' printed precision: what each sensor resolves, and enough for truth.
std::string format_row(const LogRow& r) {
  static const int decimals[] = {3, 1, 1, 2, 1, 1, 2, 4, 4, 1, 3, 3, 4, 2, 2, 2, 2, 4, 4, 4, 3, 3, 0};
  std::string line;
  char buf[48];
  for (size_t i = 0; i < r.size(); ++i) {
    double v = r[i];
    const double q = std::pow(10.0, -decimals[i]);
    if (std::abs(v) < 0.5 * q) v = 0.0;  // no "-0.0"
    std::snprintf(buf, sizeof buf, "%.*f", decimals[i], v);
    if (i) line += ',';
    line += buf;
  }
  line += '\n';
  return line;
}

Json summary_json(const SimulationSummary& s, const SimulateArgs& a) {
  Json j;
  j["scenario"] = s.scenario;
  j["machine"] = s.machine;
  j["seed"] = s.seed;
  j["payload_kg"] = *a.payload_kg;
  j["payload_after_kg"] = a.payload_after_kg ? Json(*a.payload_after_kg) : Json(nullptr);
  j["change_at_s"] = a.change_at_s ? Json(*a.change_at_s) : Json(nullptr);
  j["ideal"] = a.ideal;
  j["oil_temperature_C"] = a.oil_temp_C;
  j["oil_viscosity_mm2_per_s"] = s.oil_viscosity_mm2_per_s;
  j["duration_s"] = s.duration_s;
  j["rows"] = s.rows;
  const IntegratorStatistics& i = s.integrator;
  j["integrator"] = {{"method", i.method},
                     {"absolute_tolerance", i.absolute_tolerance},
                     {"relative_tolerance", i.relative_tolerance},
                     {"accepted_steps", i.accepted_steps},
                     {"rejected_steps", i.rejected_steps},
                     {"rhs_evaluations", i.rhs_evaluations},
                     {"jacobian_evaluations", i.jacobian_evaluations},
                     {"min_step_s", i.min_step_s},
                     {"max_step_s", i.max_step_s}};
  const SensorDraw& d = s.sensors;
  j["sensor_errors"] = {
      {"pressure_offset_kPa",
       {{"boom_rod", d.boom_rod_offset_kPa}, {"boom_head", d.boom_head_offset_kPa}, {"bucket_rod", d.bucket_rod_offset_kPa},
        {"bucket_head", d.bucket_head_offset_kPa}}},
      {"pressure_gain",
       {{"boom_rod", d.boom_rod_gain}, {"boom_head", d.boom_head_gain}, {"bucket_rod", d.bucket_rod_gain},
        {"bucket_head", d.bucket_head_gain}}},
      {"stroke_gain", {{"boom", d.boom_stroke_gain}, {"bucket", d.bucket_stroke_gain}}},
      {"accel_offset_mps2", {{"x", d.accel_x_offset_mps2}, {"y", d.accel_y_offset_mps2}}},
      {"accel_gain", {{"x", d.accel_x_gain}, {"y", d.accel_y_gain}}}};
  j["chassis_mass_kg"] = s.chassis_mass_kg;
  j["machine_mass_kg"] = s.total_mass_kg;
  j["peak_head_pressure_MPa"] = {{"boom", s.max_boom_head_MPa}, {"bucket", s.max_bucket_head_MPa}};
  j["end_stop_contact_s"] = s.end_stop_contact_s;
  j["status"] = s.status == SimulationStatus::TippedOver ? "tipped_over" : "completed";
  j["stopped_at_s"] = s.status == SimulationStatus::TippedOver ? Json(s.stopped_at_s) : Json(nullptr);
  j["stability"] = {{"chassis_cg_x_mm", s.chassis_cg_x_mm},
                    {"static_tipping_load_kg", s.static_tipping_load_kg},
                    {"max_abs_pitch_deg", s.max_abs_pitch_deg},
                    {"pitch_limit_deg", s.pitch_limit_deg},
                    {"first_lift_off_s", s.first_lift_off_s ? Json(*s.first_lift_off_s) : Json(nullptr)},
                    {"lift_off_axle", s.first_lift_off_s ? Json(s.lift_off_axle) : Json(nullptr)},
                    {"lift_off_s", s.lift_off_s},
                    {"lift_off_boom_pct", s.first_lift_off_s ? Json(s.lift_off_boom_pct) : Json(nullptr)},
                    {"lift_off_pose_static_tipping_load_kg",
                     s.first_lift_off_s && std::isfinite(s.lift_off_pose_tipping_load_kg)
                         ? Json(s.lift_off_pose_tipping_load_kg) : Json(nullptr)}};
  if (a.lossless) j["energy"] = {{"initial_J", s.energy_initial_J}, {"max_drift_J", s.energy_max_drift_J},
                                 {"max_drift_fraction", s.energy_max_drift_J / std::abs(s.energy_initial_J)}};
  j["warnings"] = s.warnings;
  return j;
}

int run_simulate(SimulateArgs& a) {
  if (a.files.empty() || a.files.size() > 2)
    throw UsageError("expected [MACHINE] SCENARIO.toml: zbar simulate-run [MACHINE] SCENARIO.toml --payload KG --out LOG.csv");
  if (!a.payload_kg) throw UsageError("option --payload: the payload in the bucket (kg) is required");
  if (a.out.empty()) throw UsageError("option --out: the log to write is required");
  const std::string machine_path = a.files.size() == 2 ? a.files[0] : std::string();
  const std::string scenario_path = a.files.back();
  const Model drawing = load_model_or_default(machine_path);
  const std::optional<Model> as_built = a.as_built.empty() ? std::nullopt : std::optional<Model>(load_model(a.as_built));
  const Model& plant = as_built ? *as_built : drawing;
  // The machine is embedded but the scenarios are not: the README's `examples/runs/...` paths are
  // the repository's, and from another folder they name nothing.
  if (std::error_code ec; !std::filesystem::exists(scenario_path, ec))
    throw UsageError(scenario_path + ": no such scenario file" +
                     (std::filesystem::path(scenario_path).is_relative()
                          ? " in " + std::filesystem::current_path(ec).string() +
                                " (the example scenarios are in the repository's examples/runs/: give their path "
                                "from here)"
                          : std::string()));
  Scenario scenario;
  try {
    scenario = load_scenario(scenario_path);
  } catch (const ScenarioFileError& e) {
    // The machine given alone, or after the scenario: its first table is not a scenario's.
    static const std::array<std::string_view, 6> machine_tables{"machine", "joints",   "bores",
                                                                "tolerance", "bodies", "cylinders"};
    const bool machine = std::find(machine_tables.begin(), machine_tables.end(), e.field()) != machine_tables.end();
    throw UsageError(std::string(e.what()) + (machine ? " (this is a machine file, not a scenario: zbar "
                                                        "simulate-run [MACHINE.toml] SCENARIO.toml)"
                                                      : ""));
  }
  // Reading the inputs is quick; the outputs are checked next, before the run.
  // An output on an input (`--out SCENARIO.toml`) is refused: it would replace the scenario.
  {
    std::vector<std::filesystem::path> inputs{scenario_path};
    if (!machine_path.empty()) inputs.emplace_back(machine_path);
    if (!a.as_built.empty()) inputs.emplace_back(a.as_built);
    reports::check_outputs({{"--out", a.out}, {"--json", a.json}}, inputs);
  }
  SimulationOptions o;
  o.payload_kg = *a.payload_kg;
  o.payload_after_kg = a.payload_after_kg;
  o.change_at_s = a.change_at_s;
  o.seed = a.seed;
  o.oil_temperature_C = a.oil_temp_C;
  o.ideal = a.ideal;
  o.lossless = a.lossless;
  o.record_energy = a.lossless;
  std::string why;
  if (!o.IsValid(scenario, &why)) {
    std::string opt = "--payload";
    if (why.find("change time") != std::string::npos || why.find("both") != std::string::npos) opt = "--payload-after/--change-at";
    else if (why.find("after the change") != std::string::npos) opt = "--payload-after";
    else if (why.find("oil") != std::string::npos) opt = "--oil-temp";
    throw UsageError("option " + opt + ": " + why);
  }
  std::string csv;
  for (size_t i = 0; i < log_columns().size(); ++i) csv += (i ? "," : "") + log_columns()[i];
  csv += '\n';
  SimulationSummary s;
  try {
    s = simulate(plant, scenario, o, [&](const LogRow& r) { csv += format_row(r); });
  } catch (const PoseFailure& e) {
    throw AssemblyError(e.what());
  } catch (const std::invalid_argument& e) {
    throw UsageError(scenario_path + ": " + e.what());
  }
  reports::write_file_atomically(a.out, csv);
  if (!a.json.empty()) reports::write_file_atomically(a.json, reports::to_json_text(summary_json(s, a)));
  std::cout << s.FullReport();
  std::cout << "wrote " << a.out << " (the sensor log, CSV)";
  if (!a.json.empty()) std::cout << " and " << a.json << " (the run summary, JSON)";
  std::cout << "\n";
  if (s.status == SimulationStatus::TippedOver) {
    // The log and summary up to the stop are written; the run itself failed physically.
    std::cerr << "zbar: error: " << s.warnings.back() << " (payload " << *a.payload_kg
              << " kg; static tipping load " << std::lround(s.static_tipping_load_kg) << " kg)\n";
    return kExitDoesNotAssemble;
  }
  return kExitOk;
}

}  // namespace

void add_simulate_run_command(CLI::App& app, Runner& run) {
  auto a = std::make_shared<SimulateArgs>();
  CLI::App* sub = app.add_subcommand("simulate-run", "Run the virtual loader through a scenario and write its sensor log");
  sub->add_option("files", a->files, "[MACHINE] SCENARIO.toml (the machine defaults to the embedded zbar-15t)");  // counted by the command, whose message says what is expected
  sub->add_option("--payload", a->payload_kg, "Payload in the bucket, kg (required; 0 for an empty bucket)");
  sub->add_option("--payload-after", a->payload_after_kg, "Payload from --change-at on, kg");
  sub->add_option("--change-at", a->change_at_s, "Time of the payload change, s");
  sub->add_option("--seed", a->seed,
                  "Seed of the road and the sensor errors (the machine's transducer offsets and gains: a tare run "
                  "with the same seed is the same machine's tare)")
      ->capture_default_str();
  sub->add_option("--out", a->out,
                  "Log (CSV) to write (required): the sensors' columns, then the truth's (true_payload_kg, ...)");
  sub->add_option("--json", a->json, "Write the run summary (with the integrator's step statistics) as JSON");
  sub->add_option("--as-built", a->as_built, "Simulate this individual machine (as-built file); MACHINE stays the drawing");
  sub->add_option("--oil-temp", a->oil_temp_C, "Oil temperature, C")->capture_default_str();
  sub->add_flag("--ideal", a->ideal, "Static and Coulomb friction and sensor offsets, gains and noise off");
  sub->add_flag("--lossless", a->lossless,
                "Every loss off and the spools closed: the energy check (the summary's 'energy')");
  sub->callback([&run, a] { run = [a] { return run_simulate(*a); }; });
}

}  // namespace zbar::cli
