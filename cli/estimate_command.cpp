// zbar estimate, zbar train and zbar ambiguity: the payload estimator run over a log, its
// networks trained on logs, and the ambiguity of a training set.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "zbar/estimator/ambiguity.hpp"
#include "zbar/estimator/evaluate.hpp"
#include "zbar/estimator/log.hpp"
#include "zbar/estimator/model.hpp"
#include "zbar/estimator/summary.hpp"
#include "zbar/estimator/tare.hpp"
#include "zbar/estimator/train.hpp"
#include "zbar/kinematics/machine_file.hpp"
#include "zbar/reports/estimate_report.hpp"
#include "zbar/reports/io.hpp"

namespace zbar::cli {

namespace {

using namespace zbar::estimator;
using Json = nlohmann::ordered_json;

// An option's value as the user would write it back ("-1", "1e-07"), not std::to_string's
// six fixed decimals, which print a tiny value as "0.000000".
std::string format_value(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", v);
  return text;
}

// The weighing window's hold and release, as zbar estimate and zbar train take them.
double checked_hold_after_s(double s) {
  if (!(s >= 0.0 && s <= 60.0)) throw UsageError("option --hold-after-s: " + format_value(s) + ": must be 0 to 60 s");
  return s;
}
double checked_hold_release_kg(double kg) {
  if (!(kg >= 0.0 && std::isfinite(kg)))
    throw UsageError("option --hold-release-kg: " + format_value(kg) + ": must be 0 (never) or positive");
  return kg;
}

double checked_hold_persist_kg(double kg) {
  if (!(kg >= 0.0 && std::isfinite(kg)))
    throw UsageError("option --hold-persist-kg: " + format_value(kg) + ": must be 0 (no release by persistence) or positive");
  return kg;
}
double checked_hold_persist_s(double s) {
  if (!(s >= 0.0 && s <= 60.0))
    throw UsageError("option --hold-persist-s: " + format_value(s) + ": must be 0 (no release by persistence) to 60 s");
  return s;
}
// The first of the window's timing and release options given, for a message that names it.
const char* first_window_option(const std::optional<double>& after_s, const std::optional<double>& release_kg,
                                const std::optional<double>& persist_kg, const std::optional<double>& persist_s) {
  return after_s ? "--hold-after-s" : release_kg ? "--hold-release-kg" : persist_kg ? "--hold-persist-kg"
         : persist_s ? "--hold-persist-s" : nullptr;
}

void write_text(const std::string& path, const std::string& text, const std::string& option) {
  try {
    reports::write_file_atomically(path, text);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("option " + option + ": " + e.what());
  }
}

Method parse_method(const std::string& m, const std::string& option) {
  const auto mm = method_from_name(m);
  if (!mm) throw UsageError("option " + option + ": unknown method '" + m + "'; expected one of " + method_list());
  return *mm;
}

template <class F>
auto with_file_errors(F&& f) {
  try {
    return f();
  } catch (const LogFileError& e) {
    throw UsageError(e.what());
  } catch (const ModelFileError& e) {
    throw UsageError(e.what());
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
}

void list_skipped(const SensorLog& log) {
  for (const SkippedRow& s : log.skipped)
    std::cerr << "zbar: skipped " << log.source << ":" << s.line << ": "
              << (s.column.empty() ? std::string() : "column '" + s.column + "': ") << s.reason << "\n";
}

Json skipped_json(const SensorLog& log) {
  Json a = Json::array();
  for (const SkippedRow& s : log.skipped) a.push_back({{"line", s.line}, {"column", s.column}, {"reason", s.reason}});
  return a;
}

// ---------------------------------------------------------------- estimate

struct EstimateArgs {
  std::vector<std::string> files;
  std::string out, method, model, json, report, tare;
  bool skip_bad_rows = false;
  std::optional<double> input_cutoff_hz;
  std::optional<int> input_filter_order;
  std::optional<double> hold_bucket_mmps, hold_after_s, hold_release_kg, hold_persist_kg, hold_persist_s;
  bool score_second_half = false;
  bool pdf = true;
};

int run_estimate(const EstimateArgs& a) {
  if (a.files.empty() || a.files.size() > 2)
    throw UsageError("expected [MACHINE] LOG.csv: zbar estimate [MACHINE] LOG.csv --out EST.csv");
  // Refused before any work, not after it.
  std::vector<std::filesystem::path> inputs(a.files.begin(), a.files.end());
  if (!a.model.empty()) inputs.emplace_back(a.model);
  reports::check_outputs({{"--out", a.out},
                          {"--json", a.json},
                          {"--report", a.report, reports::OutputPath::Kind::Directory}},
                         inputs);
  const Model machine = load_model_or_default(a.files.size() == 2 ? a.files[0] : std::string());
  EstimatorModel model;
  if (!a.model.empty()) {
    model = with_file_errors([&] { return read_model_json(a.model); });
    if (!a.method.empty() && parse_method(a.method, "--method") != model.method)
      throw UsageError("option --method: " + a.method + " given, but " + a.model + " is a " +
                       std::string(name(model.method)) + " model; leave --method out with --model");
    if (a.input_cutoff_hz) throw UsageError("option --input-cutoff-hz: a model carries its own filters");
    if (a.input_filter_order) throw UsageError("option --input-filter-order: a model carries its own filters");
    with_file_errors([&] {
      require_same_design(model, machine.machine(), a.model);
      return 0;
    });
  } else {
    const Method m = parse_method(a.method.empty() ? "static" : a.method, "--method");
    if (has_network(m))
      throw UsageError("option --method: " + std::string(name(m)) + " needs --model MODEL.json from zbar train");
    // static: 0.25 Hz, the default method's filter (the boom bounces at 1 to 3 Hz; a step
    // in load is followed to 0.9 % 3 s later); thesis-eq1: none, as the study computed it.
    const double fc = a.input_cutoff_hz.value_or(default_input_cutoff_hz(m));
    model = with_file_errors([&] { return make_parameter_free_model(m, machine.machine(), fc); });
    if (a.input_filter_order) {
      if (*a.input_filter_order < 1 || *a.input_filter_order > 4)
        throw UsageError("option --input-filter-order: " + std::to_string(*a.input_filter_order) +
                         ": must be 1 to 4 stages");
      model.input_filter_order = *a.input_filter_order;
    }
  }
  // The weighing window (EstimatorModel::hold_bucket_mmps), set on any method's model. Each
  // option replaces its own field only, so a trained default model's window keeps its release
  // when only its speed is changed; a model without a window gets 1 s, 10 % of full scale and
  // the release by persistence zbar train gives default (kDefaultHoldPersist*).
  const double full_scale_kg = machine.machine().full_scale_payload_kg;
  const char* window_option = first_window_option(a.hold_after_s, a.hold_release_kg, a.hold_persist_kg, a.hold_persist_s);
  if (a.hold_bucket_mmps && *a.hold_bucket_mmps == 0.0) {  // off, also a trained default model's window
    if (window_option)
      throw UsageError(std::string("option ") + window_option + ": no weighing window with --hold-bucket-mmps 0");
    model.hold_bucket_mmps = model.hold_after_s = model.hold_release_kg = 0.0;
    model.hold_persist_kg = model.hold_persist_s = 0.0;
  } else {
    if (a.hold_bucket_mmps) {
      if (!(*a.hold_bucket_mmps > 0.0 && std::isfinite(*a.hold_bucket_mmps)))
        throw UsageError("option --hold-bucket-mmps: " + format_value(*a.hold_bucket_mmps) +
                         ": must be 0 (none) or positive");
      if (!(model.hold_bucket_mmps > 0.0)) {
        model.hold_after_s = 1.0;
        // A change of load beyond 10 % of the machine's full scale releases the window.
        model.hold_release_kg = 0.1 * full_scale_kg;
        model.hold_persist_kg = kDefaultHoldPersistFraction * full_scale_kg;
        model.hold_persist_s = kDefaultHoldPersist_s;
      }
      model.hold_bucket_mmps = *a.hold_bucket_mmps;
    }
    if (window_option && !(model.hold_bucket_mmps > 0.0))
      throw UsageError(std::string("option ") + window_option + ": needs --hold-bucket-mmps (" +
                       (a.model.empty() ? "no model" : "the model has no weighing window") + ")");
    if (a.hold_after_s) model.hold_after_s = checked_hold_after_s(*a.hold_after_s);
    if (a.hold_release_kg) model.hold_release_kg = checked_hold_release_kg(*a.hold_release_kg);
    if (a.hold_persist_kg) model.hold_persist_kg = checked_hold_persist_kg(*a.hold_persist_kg);
    if (a.hold_persist_s) model.hold_persist_s = checked_hold_persist_s(*a.hold_persist_s);
    // A model from before the release by persistence has neither: the one given takes the other's default.
    if (a.hold_persist_kg && !a.hold_persist_s && model.hold_persist_s == 0.0) model.hold_persist_s = kDefaultHoldPersist_s;
    if (a.hold_persist_s && !a.hold_persist_kg && model.hold_persist_kg == 0.0)
      model.hold_persist_kg = kDefaultHoldPersistFraction * full_scale_kg;
    // One of the two at 0 turns the release by persistence off; the model keeps both at 0 then.
    if (!(model.hold_persist_kg > 0.0 && model.hold_persist_s > 0.0)) model.hold_persist_kg = model.hold_persist_s = 0.0;
  }
  LogReadOptions ro;
  ro.skip_bad_rows = a.skip_bad_rows;
  const SensorLog log = with_file_errors([&] { return read_log(a.files.back(), ro); });
  list_skipped(log);
  if (a.model.empty()) model.sample_period_s = log.median_period_s();
  else if (std::abs(log.median_period_s() - model.sample_period_s) > 1e-6 * model.sample_period_s)
    throw UsageError(log.source + ": rows every " + std::to_string(log.median_period_s()) + " s, but the model " +
                     a.model + " was trained on rows every " + std::to_string(model.sample_period_s) + " s");
  double tare_N = 0.0, span_gain = 1.0;
  if (!a.tare.empty()) {
    const Tare t = with_file_errors([&] {
      Tare read = read_tare_json(a.tare);
      require_same_design(read, machine.machine(), a.tare);
      return read;
    });
    tare_N = t.boom_force_offset_N;
    span_gain = t.boom_force_gain;
  }
  const Pipeline pipeline =
      with_file_errors([&] { return Pipeline(machine, model, log.has_accelerometer, tare_N, span_gain); });
  const std::vector<Estimate> est = run_pipeline(pipeline, log);
  std::size_t served = 0;
  for (const Estimate& e : est) served += e.status == EstimateStatus::Ok;
  std::printf("estimated %zu rows of %s with %s (%zu served, %zu not served, %zu skipped as damaged)\n", log.size(),
              log.source.c_str(), std::string(name(model.method)).c_str(), served, log.size() - served,
              log.skipped.size());
  ScoringOptions so;
  so.score_from_fraction = a.score_second_half ? 0.5 : 0.0;
  std::optional<Scores> scores;
  if (log.column("true_payload_kg")) {
    scores = score(log, est, machine.machine().full_scale_payload_kg, so);
    std::cout << brief(*scores);
  }
  if (!a.out.empty()) {
    write_text(a.out, estimates_csv(log, est), "--out");
    std::printf("wrote %s (time_s,payload_kg,status)\n", a.out.c_str());
  }
  if (a.json.empty() && a.report.empty()) return kExitOk;
  EstimateRunInfo info;
  info.machine_name = machine.machine().name;
  info.full_scale_kg = machine.machine().full_scale_payload_kg;
  info.model = &model;
  info.model_path = a.model;
  info.tare_path = a.tare;
  info.tare_boom_force_offset_N = tare_N;
  info.tare_boom_force_gain = span_gain;
  const Json summary = estimate_summary(log, est, info, scores ? &*scores : nullptr, so);
  // One line: the series put one number on a line when indented.
  if (!a.json.empty()) {
    write_text(a.json, reports::to_json_text(summary, -1), "--json");
    std::printf("wrote %s (the summary, JSON)\n", a.json.c_str());
  }
  if (!a.report.empty()) {
    // The page is drawn from the summary, exactly as zbar report SUMMARY.json draws it.
    reports::EstimateReportOptions options;
    options.source_name = a.json.empty() ? log.source : a.json;
    options.figures.pdf = a.pdf;
    reports::write_estimate_report(summary, a.report, options);
    std::printf("report written: %s\n", (std::filesystem::path(a.report) / "index.html").string().c_str());
  }
  return kExitOk;
}

// ---------------------------------------------------------------- tare

struct TareArgs {
  std::vector<std::string> files;
  std::string out, method = "dynamic", span;
  double from_s = 5.0, to_s = -1.0;
  std::optional<double> known_payload_kg;
  double span_from_s = 5.0, span_to_s = -1.0;
};

int run_tare(const TareArgs& a) {
  if (a.files.empty() || a.files.size() > 2)
    throw UsageError("expected [MACHINE] LOG.csv: zbar tare [MACHINE] LOG.csv --out TARE.json");
  {
    std::vector<std::filesystem::path> inputs(a.files.begin(), a.files.end());
    inputs.emplace_back(a.span);
    reports::check_outputs({{"--out", a.out}}, inputs);
  }
  const Model machine = load_model_or_default(a.files.size() == 2 ? a.files[0] : std::string());
  TareOptions o;
  o.method = parse_method(a.method, "--method");
  o.from_s = a.from_s;
  o.to_s = a.to_s;
  if (std::string why; !o.IsValid(&why)) throw UsageError("zbar tare: " + why);
  if (a.span.empty() != !a.known_payload_kg)
    throw UsageError(a.span.empty() ? "option --known-payload-kg needs --span LOADED.csv (the hold with that weight)"
                                    : "option --span needs --known-payload-kg (the test weight in the bucket, kg)");
  TareOptions so = o;
  so.from_s = a.span_from_s;
  so.to_s = a.span_to_s;
  if (!a.span.empty()) {
    if (!(*a.known_payload_kg > 0.0) || !std::isfinite(*a.known_payload_kg))
      throw UsageError("option --known-payload-kg: " + std::to_string(*a.known_payload_kg) +
                       ": the test weight must be a positive number of kg");
    if (std::string why; !so.IsValid(&why)) throw UsageError("zbar tare: --span-from/--span-to: " + why);
  }
  const SensorLog log = with_file_errors([&] { return read_log(a.files.back(), LogReadOptions{}); });
  Tare t;
  if (a.span.empty()) {
    t = with_file_errors([&] { return measure_tare(machine, log, o); });
  } else {
    const SensorLog loaded = with_file_errors([&] { return read_log(a.span, LogReadOptions{}); });
    t = with_file_errors([&] { return measure_span(machine, log, o, loaded, so, *a.known_payload_kg); });
  }
  std::printf("tare of %s from %zu rows (%.3f to %.3f s): boom force offset %+.0f N (spread %.0f N), worth %+.1f kg "
              "of payload at that pose\n",
              log.source.c_str(), t.rows, t.from_s, t.to_s, t.boom_force_offset_N, t.std_N, t.payload_kg_equivalent);
  if (t.has_span)
    std::printf("span of %s from %zu rows (%.3f to %.3f s): %.1f kg read %.1f kg with the tare alone; boom force gain "
                "%.5f, offset %+.0f N\n",
                t.span_source.c_str(), t.span_rows, t.span_from_s, t.span_to_s, t.known_payload_kg,
                t.span_payload_kg_before, t.boom_force_gain, t.boom_force_offset_N);
  write_text(a.out, reports::to_json_text(to_json_document(t)), "--out");
  std::printf("wrote %s (give it to zbar estimate --tare, or zbar train --tares)\n", a.out.c_str());
  return kExitOk;
}

// ---------------------------------------------------------------- train

struct TrainArgs {
  std::vector<std::string> files;
  std::string out, method = "default", json, split = "half";
  std::uint64_t seed = 1;
  std::vector<int> hidden;
  std::vector<std::string> features, tares;
  std::optional<double> input_cutoff_hz, velocity_cutoff_hz, rest_gate_mmps, rest_gate_accel_mps2;
  std::optional<double> hold_bucket_mmps, hold_after_s, hold_release_kg, hold_persist_kg, hold_persist_s;
  std::optional<int> input_filter_order;
  int max_iterations = 200;
  std::size_t max_rows = 60000;
  std::optional<int> ensemble;        // unset: the method's own (method_ensemble)
  std::optional<double> weight_decay;  // unset: the method's own (method_weight_decay)
  int seed_candidates = TrainingOptions{}.seed_candidates;
  bool skip_bad_rows = false;
};

int run_train(const TrainArgs& a) {
  if (a.files.empty()) throw UsageError("expected [MACHINE] LOG.csv...: zbar train [MACHINE] LOG.csv... --out MODEL.json");
  {
    std::vector<std::filesystem::path> inputs(a.files.begin(), a.files.end());
    inputs.insert(inputs.end(), a.tares.begin(), a.tares.end());
    reports::check_outputs({{"--out", a.out}, {"--json", a.json}}, inputs);
  }
  // A first argument that is a machine file (TOML) is the machine; every other is a log.
  std::vector<std::string> logs = a.files;
  std::string machine_path;
  if (std::filesystem::path(logs.front()).extension() == ".toml") {
    machine_path = logs.front();
    logs.erase(logs.begin());
  }
  if (logs.empty()) throw UsageError("no logs given: zbar train [MACHINE] LOG.csv... --out MODEL.json");
  const Model machine = load_model_or_default(machine_path);
  TrainingOptions o;
  o.method = parse_method(a.method, "--method");
  if (!has_network(o.method))
    throw UsageError("option --method: " + a.method + " has no network to train; zbar estimate --method " + a.method +
                     " runs it directly");
  if (a.split == "half") o.split = Split::Half;
  else if (a.split == "none") o.split = Split::None;
  else throw UsageError("option --split: '" + a.split + "'; expected half or none");
  o.fit.seed = a.seed;
  o.fit.max_iterations = a.max_iterations;
  // Given on the command line, 0 is a value (no decay; an ensemble of none is refused), not
  // the library's "the method's own".
  if (a.weight_decay) {
    if (!(*a.weight_decay >= 0.0 && *a.weight_decay <= 1.0))
      throw UsageError("option --weight-decay: " + format_value(*a.weight_decay) + ": must be 0 (none) to 1");
    o.weight_decay = *a.weight_decay;
  }
  if (a.ensemble) {
    if (*a.ensemble < 1 || *a.ensemble > 8)
      throw UsageError("option --ensemble: " + std::to_string(*a.ensemble) + " networks; must be 1 to 8");
    o.ensemble = *a.ensemble;
  }
  o.seed_candidates = a.seed_candidates;
  o.hidden = a.hidden;
  for (const std::string& f : a.features) {
    const auto feature = feature_from_name(f);
    if (!feature) throw UsageError("option --features: unknown feature '" + f + "'; see estimator/README.md");
    o.features.push_back(*feature);
  }
  o.max_rows = a.max_rows;
  if (a.rest_gate_mmps) o.rest_gate_mmps = *a.rest_gate_mmps;
  // The weighing window the model carries (default's: 10 mm/s, 1 s, 10 % of full scale).
  if (a.hold_bucket_mmps) {
    if (!(*a.hold_bucket_mmps >= 0.0 && std::isfinite(*a.hold_bucket_mmps)))
      throw UsageError("option --hold-bucket-mmps: " + format_value(*a.hold_bucket_mmps) + ": must be 0 (no window) or positive");
    o.hold_bucket_mmps = *a.hold_bucket_mmps;
  }
  const bool window = o.hold_bucket_mmps > 0.0 || (o.hold_bucket_mmps < 0.0 && method_hold_bucket_mmps(o.method) > 0.0);
  if (const char* option = first_window_option(a.hold_after_s, a.hold_release_kg, a.hold_persist_kg, a.hold_persist_s);
      option && !window)
    throw UsageError(std::string("option ") + option + ": no weighing window (method " + a.method +
                     " without --hold-bucket-mmps V, or V = 0)");
  if (a.hold_after_s) o.hold_after_s = checked_hold_after_s(*a.hold_after_s);
  if (a.hold_release_kg) o.hold_release_kg = checked_hold_release_kg(*a.hold_release_kg);
  if (a.hold_persist_kg) o.hold_persist_kg = checked_hold_persist_kg(*a.hold_persist_kg);
  if (a.hold_persist_s) o.hold_persist_s = checked_hold_persist_s(*a.hold_persist_s);
  if (a.rest_gate_accel_mps2) o.rest_gate_accel_mps2 = *a.rest_gate_accel_mps2;
  if (a.input_cutoff_hz) o.input_cutoff_hz = *a.input_cutoff_hz;
  if (a.velocity_cutoff_hz) o.velocity_cutoff_hz = *a.velocity_cutoff_hz;
  if (a.input_filter_order) {
    if (*a.input_filter_order < 1 || *a.input_filter_order > 4)
      throw UsageError("option --input-filter-order: " + std::to_string(*a.input_filter_order) + ": must be 1 to 4 stages");
    o.input_filter_order = *a.input_filter_order;
  }
  if (!a.tares.empty() && a.tares.size() != logs.size())
    throw UsageError("option --tares: " + std::to_string(a.tares.size()) + " tares for " + std::to_string(logs.size()) +
                     " logs; give one per log, in the logs' order");
  for (const std::string& path : a.tares) {
    const Tare t = with_file_errors([&] {
      Tare read = read_tare_json(path);
      require_same_design(read, machine.machine(), path);
      return read;
    });
    o.boom_force_offsets_N.push_back(t.boom_force_offset_N);
    o.boom_force_gains.push_back(t.boom_force_gain);
  }
  if (std::string why; !o.IsValid(&why)) {
    for (const auto& [field, flag] : {std::pair<std::string, std::string>{"ensemble", "--ensemble"},
                                      {"seed_candidates", "--seed-candidates"},
                                      {"weight_decay", "--weight-decay"},
                                      {"hidden", "--hidden"}})
      if (why.compare(0, field.size() + 1, field + ":") == 0) throw UsageError("option " + flag + why.substr(field.size()));
    throw UsageError("zbar train: " + why);
  }
  LogReadOptions ro;
  ro.skip_bad_rows = a.skip_bad_rows;
  std::vector<SensorLog> data;
  for (const std::string& p : logs) {
    data.push_back(with_file_errors([&] { return read_log(p, ro); }));
    list_skipped(data.back());
  }
  TrainingSummary s;
  const EstimatorModel model = with_file_errors([&] { return train(machine, data, o, &s); });
  std::cout << s.FullReport() << "\n";
  write_text(a.out, to_json_text(model), "--out");
  if (!a.json.empty()) {
    Json j = model.training;
    j["method"] = name(model.method);
    j["seconds"] = s.fit.seconds;
    Json skipped = Json::object();
    for (const SensorLog& l : data) skipped[l.source] = skipped_json(l);
    j["skipped_rows"] = skipped;
    write_text(a.json, reports::to_json_text(j), "--json");
  }
  std::printf("wrote the model to %s\n", a.out.c_str());
  if (!a.json.empty()) std::printf("wrote the training report to %s\n", a.json.c_str());
  return kExitOk;
}

// ---------------------------------------------------------------- ambiguity

struct AmbiguityArgs {
  std::string data, output, json;
  std::vector<std::string> inputs;
  double radius = 0.02, jump = 0.1;
  bool skip_bad_rows = false;
};

int run_ambiguity(const AmbiguityArgs& a) {
  reports::check_outputs({{"--json", a.json}}, {a.data});
  AmbiguityOptions o;
  o.radius = a.radius;
  o.jump = a.jump;
  if (std::string why; !o.IsValid(&why)) throw UsageError("zbar ambiguity: " + why);
  const NumericTable t = with_file_errors([&] { return read_table(a.data, a.skip_bad_rows); });
  const AmbiguityReport r = with_file_errors([&] { return find_ambiguity(t, a.inputs, a.output, o); });
  std::cout << r.BriefReport() << "\n";
  const std::size_t shown = std::min<std::size_t>(r.pairs.size(), 20);
  for (std::size_t i = 0; i < shown; ++i) {
    const AmbiguousPair& p = r.pairs[i];
    std::printf("  lines %d and %d: distance %.4g, outputs differ by %.6g\n", p.line_a, p.line_b, p.distance,
                p.output_difference);
  }
  if (r.pairs.size() > shown) std::printf("  ... %zu more pairs (all in --json)\n", r.pairs.size() - shown);
  if (!a.json.empty()) {
    write_text(a.json, reports::to_json_text(to_json(r), -1), "--json");
    std::printf("wrote %s (every pair, JSON)\n", a.json.c_str());
  }
  return kExitOk;
}

}  // namespace

void add_estimate_commands(CLI::App& app, Runner& run) {
  {
    auto a = std::make_shared<EstimateArgs>();
    CLI::App* sub = app.add_subcommand("estimate", "Run the online payload estimator over a sensor log");
    sub->add_option("files", a->files, "[MACHINE] LOG.csv (the embedded zbar-15t when no machine is given)");
    sub->add_option("--out", a->out, "EST.csv to write: time_s,payload_kg,status")->required();
    sub->add_option("--method", a->method, "static (default without --model), thesis-eq1 or dynamic; trained methods need --model");
    sub->add_option("--model", a->model, "A model from zbar train (its method is used)");
    sub->add_option("--json", a->json,
                    "Write the summary (zbar.estimate-summary/1: scores when the log has true_payload_kg, and the series)");
    sub->add_option("--report", a->report,
                    "Write a page (estimate against truth over time, error histograms, tables) into this directory");
    sub->add_flag("--no-pdf", [a](std::int64_t) { a->pdf = false; }, "With --report: skip the PDF copy of each figure (PNG and SVG are written)");
    sub->add_flag("--skip-bad-rows", a->skip_bad_rows, "Use the clean rows of a damaged log, listing each skipped line");
    sub->add_option("--input-cutoff-hz", a->input_cutoff_hz, "Parameter-free methods: input low-pass cutoff (default: static 0.25 Hz, thesis-eq1 none, dynamic 0.45 Hz)");
    sub->add_option("--input-filter-order", a->input_filter_order, "Parameter-free methods: first-order stages of the input low-pass, 1 to 4 (default: dynamic 3, else 1)");
    sub->add_option("--hold-bucket-mmps", a->hold_bucket_mmps, "Weighing window: hold the last estimate while the filtered bucket cylinder velocity exceeds V mm/s (status 'held'; default: the model's, a trained default model carries 10; 0: none)");
    sub->add_option("--hold-after-s", a->hold_after_s, "With --hold-bucket-mmps: keep holding T s after the bucket stops (default 1)");
    sub->add_option("--hold-release-kg", a->hold_release_kg, "With --hold-bucket-mmps: a row whose own estimate departs from the held one by more than D kg releases the window (a change of load; default 10 % of the machine's full scale; 0: never)");
    sub->add_option("--hold-persist-kg", a->hold_persist_kg, "With --hold-bucket-mmps: rows whose own estimates stay more than d kg on one side of the held one for --hold-persist-s running release the window (a smaller change of load; default: the model's, else 4 % of the machine's full scale; 0: no such release)");
    sub->add_option("--hold-persist-s", a->hold_persist_s, "With --hold-bucket-mmps: how long the departure of --hold-persist-kg must last, s (default: the model's, else 1.25; 0: no such release)");
    sub->add_flag("--score-second-half", a->score_second_half, "Score only the second half (the protocol's test half)");
    sub->add_option("--tare", a->tare, "A tare from zbar tare: its boom force offset is subtracted from the boom force");
    sub->callback([&run, a] { run = [a] { return run_estimate(*a); }; });
  }
  {
    auto a = std::make_shared<TrainArgs>();
    CLI::App* sub = app.add_subcommand("train", "Train an estimator network on logs with true_payload_kg (Ceres LM)");
    sub->add_option("files", a->files, "[MACHINE.toml] LOG.csv...");
    sub->add_option("--method", a->method, "ann3, hybrid-velocity, hybrid-accel, default or dynamic-net")->capture_default_str();
    sub->add_option("--out", a->out, "MODEL.json to write")->required();
    sub->add_option("--split", a->split, "half: train on the first half of each log; none: on all of it")
        ->capture_default_str();
    sub->add_option("--seed", a->seed, "Seed of the initial weights")->capture_default_str();
    sub->add_option("--hidden", a->hidden, "Hidden layer widths, e.g. 5,10,10 (default: the method's)")->delimiter(',');
    sub->add_option("--features", a->features, "Network inputs from the feature vocabulary, e.g. dynamic_kg,boom_vel_mmps (default: the method's)")->delimiter(',');
    sub->add_option("--input-cutoff-hz", a->input_cutoff_hz, "Input low-pass cutoff (default: the method's)");
    sub->add_option("--velocity-cutoff-hz", a->velocity_cutoff_hz, "Velocity low-pass cutoff (default: the method's)");
    sub->add_option("--input-filter-order", a->input_filter_order, "First-order stages of the input low-pass, 1 to 4 (default: the method's)");
    sub->add_option("--rest-gate-accel", a->rest_gate_accel_mps2, "With --rest-gate-mmps: also open the gate by the accelerometer's activity A, m/s^2 (s^2 = (v/V)^2 + (activity/A)^2, gate s^2/(1+s^2))");
    sub->add_option("--hold-bucket-mmps", a->hold_bucket_mmps, "Weighing window the model carries: hold the last estimate while the filtered bucket cylinder velocity exceeds V mm/s (default: 10 for default, else none; 0: none)");
    sub->add_option("--hold-after-s", a->hold_after_s, "The window's hold after the bucket stops, s (default 1)");
    sub->add_option("--hold-release-kg", a->hold_release_kg, "A row departing from the held estimate by more than D kg releases the window (default 10 % of the machine's full scale; 0: never)");
    sub->add_option("--hold-persist-kg", a->hold_persist_kg, "Rows departing from the held estimate by more than d kg on one side for --hold-persist-s running release the window (default 4 % of the machine's full scale; 0: no such release)");
    sub->add_option("--hold-persist-s", a->hold_persist_s, "How long the departure of --hold-persist-kg must last, s (default 1.25; 0: no such release)");
    sub->add_option("--rest-gate-mmps", a->rest_gate_mmps, "default, dynamic-net: gate the residual by v^2 / (v^2 + V^2) on the boom velocity, mm/s (default: no gate)");
    sub->add_option("--tares", a->tares, "One TARE.json (zbar tare) per log, in the logs' order")->delimiter(',');
    sub->add_option("--max-iterations", a->max_iterations, "Levenberg-Marquardt iteration limit")->capture_default_str();
    sub->add_option("--ensemble", a->ensemble,
                    "Average K networks (seeds S, S+1, ...) into one of K x the hidden widths, 1 to 8 (default: the method's own, 2 for default, else 1)");
    sub->add_option("--seed-candidates", a->seed_candidates, "Fit N seeds (S, S+1, ...) and keep the --ensemble K with the lowest validation error (0: N = K)")
        ->capture_default_str();
    sub->add_option("--weight-decay", a->weight_decay,
                    "L2 regularisation: minimise the mean squared scaled error + LAMBDA x the sum of squared weights, 0 to 1 (default: the method's own, 1e-3 for default, else 0)");
    sub->add_option("--max-rows", a->max_rows, "Thin the training rows by a constant stride beyond this many")
        ->capture_default_str();
    sub->add_option("--json", a->json, "Write the training report as JSON");
    sub->add_flag("--skip-bad-rows", a->skip_bad_rows, "Use the clean rows of damaged logs");
    sub->callback([&run, a] { run = [a] { return run_train(*a); }; });
  }
  {
    auto a = std::make_shared<TareArgs>();
    CLI::App* sub = app.add_subcommand(
        "tare", "Measure the boom force offset from a parked hold with the bucket empty (the operator's tare)");
    sub->add_option("files", a->files, "[MACHINE] LOG.csv: parked, bucket empty, boom held");
    sub->add_option("--out", a->out, "TARE.json to write (zbar estimate --tare)")->required();
    sub->add_option("--from", a->from_s, "Start of the hold, s")->capture_default_str();
    sub->add_option("--to", a->to_s, "End of the hold, s (default: the end of the log)");
    sub->add_option("--method", a->method, "Pipeline that averages: dynamic or static")->capture_default_str();
    sub->add_option("--span", a->span,
                    "LOADED.csv: the same hold with a known test weight in the bucket; measures the boom force gain "
                    "(writes zbar.estimator-tare/2)");
    sub->add_option("--known-payload-kg", a->known_payload_kg, "With --span: the test weight, kg");
    sub->add_option("--span-from", a->span_from_s, "With --span: start of the loaded hold, s")->capture_default_str();
    sub->add_option("--span-to", a->span_to_s, "With --span: end of the loaded hold, s (default: the end of the log)");
    sub->callback([&run, a] { run = [a] { return run_tare(*a); }; });
  }
  {
    auto a = std::make_shared<AmbiguityArgs>();
    CLI::App* sub = app.add_subcommand("ambiguity", "Find rows whose inputs nearly agree and whose outputs do not");
    sub->add_option("data", a->data, "DATA.csv with a header")->required();
    sub->add_option("--inputs", a->inputs, "Input columns, comma-separated")->delimiter(',')->required();
    sub->add_option("--output", a->output, "Output column")->required();
    sub->add_option("--radius", a->radius, "Inputs closer than this (each scaled to [-1, 1] by its range)")
        ->capture_default_str();
    sub->add_option("--jump", a->jump, "Outputs differing by more than this (output scaled to [-1, 1])")
        ->capture_default_str();
    sub->add_option("--json", a->json, "Write every pair as JSON");
    sub->add_flag("--skip-bad-rows", a->skip_bad_rows, "Use the clean rows of a damaged file");
    sub->callback([&run, a] { run = [a] { return run_ambiguity(*a); }; });
  }
}

}  // namespace zbar::cli
