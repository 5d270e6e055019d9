// zbar export-estimator: one machine's parameter set for the fixed-point estimator.
// zbar firmware-run: a log through the AVR firmware in simavr, with its cycle counts.
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "zbar/estimator/evaluate.hpp"
#include "zbar/estimator/log.hpp"
#include "zbar/estimator/model.hpp"
#include "zbar/estimator/tare.hpp"
#include "zbar/firmware/export.hpp"
#include "zbar/firmware/run.hpp"
#include "zbar/kinematics/machine_file.hpp"
#include "zbar/reports/io.hpp"

namespace zbar::cli {
namespace {

void write_output(const std::string& path, const std::string& content, const std::string& option) {
  try {
    reports::write_file_atomically(path, content);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("option " + option + ": " + e.what());
  }
}

std::string shortest(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

firmware::TransducerRange range_option(const std::vector<double>& v, const firmware::TransducerRange& dflt,
                                       const std::string& option) {
  if (v.empty()) return dflt;
  if (v.size() != 2 || !(v[1] > v[0]))
    throw UsageError("option " + option + ": needs MIN,MAX with MIN < MAX");
  return {v[0], v[1]};
}

struct ExportArgs {
  std::string machine, model, method, out, header, tare;
  int nodes = 49;
  int dynamic_nodes = 17;
  std::optional<double> input_cutoff_hz;
  bool no_accelerometer = false;
  std::vector<double> pressure_range, position_range, accel_range;
};

int run_export(const ExportArgs& a) {
  reports::check_outputs({{"--out", a.out}, {"--header", a.header}}, {a.machine, a.model, a.tare});
  const Model model = load_model_or_default(a.machine);
  firmware::ExportOptions o;
  o.boom_nodes = o.bucket_nodes = a.nodes;
  o.dynamic_boom_nodes = o.dynamic_bucket_nodes = a.dynamic_nodes;
  o.use_accelerometer = !a.no_accelerometer;
  o.transducers.pressure_kPa = range_option(a.pressure_range, o.transducers.pressure_kPa, "--pressure-range");
  o.transducers.position_pct = range_option(a.position_range, o.transducers.position_pct, "--position-range");
  o.transducers.accel_mps2 = range_option(a.accel_range, o.transducers.accel_mps2, "--accel-range");
  std::string why;
  if (!o.IsValid(&why)) throw UsageError(why);
  estimator::EstimatorModel est;
  if (!a.model.empty()) {
    if (a.input_cutoff_hz) throw UsageError("option --input-cutoff-hz: a model carries its own filters");
    try {
      est = estimator::read_model_json(a.model);
      estimator::require_same_design(est, model.machine(), a.model);
    } catch (const estimator::ModelFileError& e) {
      throw UsageError(e.what());
    }
    const std::string trained(estimator::name(est.method));
    if (!a.method.empty() && a.method != trained)
      throw UsageError("option --method: '" + a.method + "' but " + a.model + " was trained for '" + trained + "'");
  } else if (!a.method.empty() && a.method != "static" && a.method != "thesis-eq1" && a.method != "dynamic") {
    throw UsageError("option --method: '" + a.method + "' needs a trained network (--model MODEL.json)");
  } else if (a.method == "dynamic") {
    // Parameter-free: the dynamic inverse behind its default filter (3 stages at 0.45 Hz).
    est = estimator::make_parameter_free_model(
        estimator::Method::Dynamic, model.machine(),
        a.input_cutoff_hz.value_or(estimator::default_input_cutoff_hz(estimator::Method::Dynamic)));
  } else if (a.method == "thesis-eq1") {
    est = firmware::eq1_model(model, a.input_cutoff_hz.value_or(estimator::default_input_cutoff_hz(estimator::Method::ThesisEq1)));
  } else {
    est = firmware::static_model(model, a.input_cutoff_hz.value_or(estimator::default_input_cutoff_hz(estimator::Method::Static)));
  }
  if (!a.tare.empty()) {
    // As zbar estimate --tare reads it: a tare of another design is refused.
    try {
      const estimator::Tare t = estimator::read_tare_json(a.tare);
      estimator::require_same_design(t, model.machine(), a.tare);
      o.boom_force_offset_N = t.boom_force_offset_N;
      o.boom_force_gain = t.boom_force_gain;
    } catch (const estimator::ModelFileError& e) {
      throw UsageError(e.what());
    }
    if (!o.IsValid(&why)) throw UsageError("option --tare: " + a.tare + ": " + why);
  }
  firmware::ExportSummary summary;
  std::vector<std::uint8_t> bytes;
  try {
    bytes = firmware::export_parameter_set(model, est, o, &summary);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  } catch (const std::domain_error& e) {
    throw AssemblyError(e.what());
  }
  write_output(a.out, std::string(bytes.begin(), bytes.end()), "--out");
  if (!a.header.empty()) write_output(a.header, firmware::parameter_set_header(bytes, "zbar_estimator_params"), "--header");
  std::cout << summary.BriefReport() << "wrote " << a.out << "\n";
  if (!a.header.empty()) std::cout << "wrote " << a.header << " (the same set as a C header)\n";
  return kExitOk;
}

struct RunArgs {
  std::vector<std::string> files;
  std::string out, json, elf, scores, machine;
  bool host = false, score_second_half = false;
};

int run_firmware(const RunArgs& a) {
  if (a.files.size() != 2) throw UsageError("expected PARAMS.bin LOG.csv: zbar firmware-run PARAMS.bin LOG.csv --out EST.csv");
  reports::check_outputs({{"--out", a.out}, {"--json", a.json}, {"--scores", a.scores}},
                     {a.files[0], a.files[1], a.elf, a.machine});
  if (a.host && !a.json.empty()) throw UsageError("option --json: cycle counts need the AVR (drop --host)");
  const std::vector<std::uint8_t> bytes = [&] {
    try {
      return firmware::read_parameter_file(a.files[0]);
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
  }();
  fxcore::Params params;
  try {
    params = firmware::read_parameter_header(bytes, a.files[0]);
  } catch (const std::invalid_argument& e) {
    // The two files the other way round is the likely slip: say the order.
    throw UsageError(std::string(e.what()) +
                     "; the parameter set (zbar export-estimator --out) comes first, then the log");
  }
  estimator::SensorLog log;
  try {
    log = estimator::read_log(a.files[1]);
  } catch (const estimator::LogFileError& e) {
    throw UsageError(e.what());
  }
  if (log.rows.empty()) throw UsageError(a.files[1] + ": the log has no rows");
  if (!a.scores.empty() && !log.column("true_payload_kg"))
    throw UsageError("option --scores: " + a.files[1] + " has no true_payload_kg column to score against");
  if ((params.flags & fxcore::kFlagAccelerometer) && !log.has_accelerometer)
    throw UsageError(a.files[1] + ": column 'accel_x_mps2': missing, and the parameter set uses the accelerometer "
                     "(export with --no-accelerometer)");
  const firmware::CodedLog coded = firmware::to_codes(params, log);
  const std::string elf = a.elf.empty() ? firmware::default_firmware_elf() : a.elf;
  const firmware::LogRun run = a.host ? firmware::run_on_host(bytes, coded) : firmware::run_in_simavr(elf, bytes, coded);

  std::ostringstream csv;
  csv << "time_s,payload_kg,status\n";
  for (std::size_t i = 0; i < log.rows.size(); ++i) {
    const fxcore::Estimate& e = run.estimates[i];
    csv << shortest(log.time_s[i]) << ",";
    // Rows the core cannot serve have no payload, as zbar estimate writes them.
    if (!(e.status & (fxcore::kStatusNoParams | fxcore::kStatusCannotLift))) csv << e.payload_kg;
    csv << "," << firmware::describe_status(e.status) << "\n";
  }
  write_output(a.out, csv.str(), "--out");
  if (log.column("true_payload_kg")) {
    // Scored as zbar estimate scores (estimator/evaluate.hpp), the boom raises found from the
    // core's own filtered boom velocity (the host build's: the AVR's estimates are the same bits).
    const Model machine = load_model_or_default(a.machine);
    // The set carries no full scale of its own: say which one the percentages are of, since
    // a set exported from another machine file is scored against zbar-15t's without --machine.
    if (a.machine.empty())
      std::cerr << "zbar firmware-run: scores in % of the embedded zbar-15t's full scale ("
                << machine.machine().full_scale_payload_kg << " kg); give --machine for another machine's\n";
    const std::vector<double> velocity =
        a.host ? run.boom_velocity_mmps : firmware::run_on_host(bytes, coded).boom_velocity_mmps;
    std::vector<estimator::Estimate> est(log.rows.size());
    for (std::size_t i = 0; i < est.size(); ++i) {
      const fxcore::Estimate& e = run.estimates[i];
      est[i].status = (e.status & (fxcore::kStatusNoParams | fxcore::kStatusCannotLift))
                          ? estimator::EstimateStatus::PayloadCannotBeWeighed
                          : estimator::EstimateStatus::Ok;
      est[i].payload_kg = e.payload_kg;
      est[i].features[estimator::index(estimator::Feature::BoomVelMmps)] = velocity[i];
    }
    estimator::ScoringOptions so;
    so.score_from_fraction = a.score_second_half ? 0.5 : 0.0;
    const estimator::Scores s = estimator::score(log, est, machine.machine().full_scale_payload_kg, so);
    std::cout << estimator::brief(s);
    if (!a.scores.empty()) {
      nlohmann::ordered_json j;
      j["log"] = log.source;
      j["parameter_set"] = a.files[0];
      j["core"] = a.host ? "host" : "avr";
      j["scored"] = a.score_second_half ? "second half" : "whole log";
      j["scores"] = estimator::to_json(s);
      write_output(a.scores, reports::to_json_text(j), "--scores");
      std::cout << "wrote " << a.scores << " (the scores, JSON)\n";
    }
  }
  for (int j = 0; j < 8; ++j)
    if (coded.saturated_rows[j])
      std::cerr << "zbar: warning: " << coded.saturated_rows[j] << " rows of " << firmware::kChannelNames[j]
                << " beyond the transducer's span: held at the converter's end (status rail:)\n";
  if (a.host) {
    std::cout << "estimated " << log.rows.size() << " rows on the host build of the core; wrote " << a.out << "\n";
    return kExitOk;
  }
  const firmware::CycleStats st = firmware::cycle_stats(run.cycles);
  nlohmann::ordered_json j;
  j["mcu"] = firmware::FirmwareSimulator::kMcu;
  j["f_cpu_hz"] = firmware::FirmwareSimulator::kFrequencyHz;
  j["updates"] = run.cycles.size();
  j["cycles"] = {{"max", st.max}, {"mean", st.mean}, {"p99", st.p99}};
  j["budget_cycles"] = firmware::kBudgetCycles;
  j["flash_bytes"] = run.resources.flash_bytes;
  j["sram_bytes"] = run.resources.sram_bytes;
  j["stack_bytes"] = run.resources.stack_bytes;
  if (!a.json.empty()) write_output(a.json, reports::to_json_text(j), "--json");
  std::printf("%zu updates on the %s at %u Hz: cycles max %llu, mean %.1f, p99 %llu (budget %llu); flash %zu B, "
              "SRAM %zu B + stack %zu B\nwrote %s\n",
              run.cycles.size(), firmware::FirmwareSimulator::kMcu, unsigned(firmware::FirmwareSimulator::kFrequencyHz),
              static_cast<unsigned long long>(st.max), st.mean, static_cast<unsigned long long>(st.p99),
              static_cast<unsigned long long>(firmware::kBudgetCycles), run.resources.flash_bytes,
              run.resources.sram_bytes, run.resources.stack_bytes, a.out.c_str());
  if (!a.json.empty()) std::printf("wrote %s (the timing and memory, JSON)\n", a.json.c_str());
  return kExitOk;
}

}  // namespace

void add_firmware_commands(CLI::App& app, Runner& run) {
  {
    auto a = std::make_shared<ExportArgs>();
    CLI::App* sub = app.add_subcommand("export-estimator",
                                       "Write one machine's parameter set for the fixed-point estimator firmware");
    sub->add_option("machine", a->machine, "Machine file, as drawn or as built (default: the embedded zbar-15t)");
    sub->add_option("--model", a->model, "Trained network (zbar train) for a network method");
    sub->add_option("--method", a->method, "static (default without --model), thesis-eq1, dynamic, or the model's method");
    sub->add_option("--out", a->out, "Parameter set to write (binary)")->required();
    sub->add_option("--header", a->header, "Also write the set as a C header");
    sub->add_option("--tare", a->tare,
                    "A tare (and span) from zbar tare, carried in the set: the core subtracts its boom force offset "
                    "and divides by its gain, as zbar estimate --tare does");
    sub->add_option("--nodes", a->nodes, "Table nodes over each cylinder's stroke")->capture_default_str();
    sub->add_option("--dynamic-nodes", a->dynamic_nodes,
                    "Dynamic methods: the dynamic inverse's table nodes over each stroke")
        ->capture_default_str();
    sub->add_option("--input-cutoff-hz", a->input_cutoff_hz,
                    "static without a model: input low-pass cutoff (default 0.25, as zbar estimate; 0 = none)");
    sub->add_flag("--no-accelerometer", a->no_accelerometer, "Use f = (0, g) instead of the accelerometer");
    sub->add_option("--pressure-range", a->pressure_range, "Pressure transducers' span MIN,MAX, kPa (default -2500,37500)")
        ->delimiter(',');
    sub->add_option("--position-range", a->position_range, "Stroke sensors' span MIN,MAX, % (default -5,105)")
        ->delimiter(',');
    sub->add_option("--accel-range", a->accel_range, "Accelerometer's span MIN,MAX, m/s^2 (default -39.2266,39.2266)")
        ->delimiter(',');
    sub->callback([&run, a] { run = [a] { return run_export(*a); }; });
  }
  {
    auto a = std::make_shared<RunArgs>();
    CLI::App* sub = app.add_subcommand(
        "firmware-run", "Run a log through the estimator firmware on a simulated ATmega2560 (simavr, 16 MHz)");
    sub->add_option("files", a->files, "PARAMS.bin LOG.csv");  // counted by the command, whose message says what is expected
    sub->add_option("--out", a->out, "Estimates to write (time_s,payload_kg,status)")->required();
    sub->add_option("--json", a->json, "Write the timing and memory figures (TIMING.json)");
    sub->add_option("--elf", a->elf, "Firmware ELF (default: the one this build made)");
    sub->add_flag("--host", a->host, "Run the host build of the same core instead (no cycle counts)");
    sub->add_option("--scores", a->scores,
                    "Write the scores against the log's true_payload_kg as zbar estimate --json has them");
    sub->add_flag("--score-second-half", a->score_second_half, "Score only the second half (the protocol's test half)");
    sub->add_option("--machine", a->machine, "Machine file for the full scale of the scores (default: the embedded zbar-15t)");
    sub->callback([&run, a] { run = [a] { return run_firmware(*a); }; });
  }
}

}  // namespace zbar::cli
