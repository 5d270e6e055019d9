// zbar simulate-measurements and zbar calibrate: synthetic measurements of a perturbed
// machine, and the fit of an individual machine's as-built geometry to measurements.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "option_binding.hpp"
#include "zbar/calibration/calibrate.hpp"
#include "zbar/calibration/calibration_json.hpp"
#include "zbar/calibration/measurements.hpp"
#include "zbar/calibration/plan.hpp"
#include "zbar/calibration/prior.hpp"
#include "zbar/calibration/simulate.hpp"
#include "zbar/kinematics/machine_file.hpp"
#include "zbar/reports/calibration_report.hpp"
#include "zbar/reports/io.hpp"

namespace zbar::cli {

namespace {

using namespace zbar::calibration;
using Json = nlohmann::ordered_json;

std::vector<Joint> parse_joints(const std::vector<std::string>& names, const std::string& option) {
  std::vector<Joint> out;
  for (const std::string& n : names) {
    const auto j = joint_from_name(n);
    if (!j) throw UsageError("option " + option + ": unknown joint '" + n + "'; expected A, B, C, D, E, F, G, H or I");
    out.push_back(*j);
  }
  return out;
}

std::vector<Body> parse_bodies(const std::vector<std::string>& names, const std::string& option) {
  std::vector<Body> out;
  for (const std::string& n : names) {
    const auto b = body_from_name(n);
    if (!b || *b == Body::Frame)
      throw UsageError("option " + option + ": unknown body '" + n + "'; expected boom, bell_crank, bucket_link or bucket");
    out.push_back(*b);
  }
  return out;
}

ObservationKind parse_kind(const std::string& k, const std::string& option) {
  if (ObservationKind kind; FromString(k, &kind)) return kind;
  throw UsageError("option " + option + ": unknown kind '" + k + "'; expected " + name_list(kObservationKinds));
}

// Library argument checks name the field; the command names the option.
template <class F>
auto with_option_names(F&& f) {
  try {
    return f();
  } catch (const MeasurementFileError& e) {
    throw UsageError(e.what());
  } catch (const CalibrationRefused& e) {
    throw UsageError(std::string("calibration refused: ") + e.what());
  } catch (const MachineFileError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
}

void write_text(const std::string& path, const std::string& text, const std::string& option) {
  try {
    reports::write_file_atomically(path, text);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("option " + option + ": " + e.what());
  }
}

// ---------------------------------------------------------------- simulate-measurements

std::vector<std::string> names(const std::vector<Joint>& joints) {
  std::vector<std::string> out;
  for (Joint j : joints) out.emplace_back(zbar::name(j));
  return out;
}
std::vector<std::string> names(const std::vector<Body>& bodies) {
  std::vector<std::string> out;
  for (Body b : bodies) out.emplace_back(zbar::name(b));
  return out;
}

struct SimulateArgs {
  SimulationOptions options;  // bound option by option: its defaults and checks are the library's
  std::optional<OptionBinding> binding;
  std::string machine, as_built, out, truth;
  std::optional<std::uint64_t> perturb_seed, noise_seed;
  double perturb_scale = 1.0;
  std::vector<std::string> kinds{ToString(ObservationKind::Point)};
  std::vector<std::string> point_targets = names(SimulationOptions{}.point_targets);
  std::vector<std::string> angle_targets = names(SimulationOptions{}.angle_targets);
  std::vector<double> offsets{0.0, 0.0};
  bool planned = false;
};

int run_simulate(const SimulateArgs& a) {
  reports::check_outputs({{"--out", a.out}, {"--truth", a.truth}}, {a.machine, a.as_built});
  const Model prior = load_model_or_default(a.machine);
  if (a.as_built.empty() && !a.perturb_seed)
    throw UsageError("give the true machine: --as-built FILE, or --perturb-seed S (with --perturb-scale K)");
  if (!(a.perturb_scale >= 0.0) || !std::isfinite(a.perturb_scale))
    throw UsageError("option --perturb-scale: value " + number_text(a.perturb_scale) + " must be zero or positive");
  if (a.offsets.size() != 2) throw UsageError("option --offsets: expected two numbers BOOM,BUCKET (mm)");
  SimulationOptions o = a.options;
  o.points = o.angles = false;
  for (const std::string& k : a.kinds) (parse_kind(k, "--kinds") == ObservationKind::Point ? o.points : o.angles) = true;
  o.point_targets = parse_joints(a.point_targets, "--point-targets");
  o.angle_targets = parse_bodies(a.angle_targets, "--angle-targets");
  o.boom_offset_mm = a.offsets[0];
  o.bucket_offset_mm = a.offsets[1];
  o.seed = a.noise_seed.value_or(a.perturb_seed.value_or(1));
  a.binding->check(o);
  if (a.planned) {
    // Where zbar calibrate --plan would send the technician, for the first kind given.
    PlanOptions po;
    po.poses = o.poses;
    po.kind = o.points ? ObservationKind::Point : ObservationKind::Angle;
    po.point_targets = o.point_targets;
    po.angle_targets = o.angle_targets;
    po.sigma_mm = o.noise_mm;
    po.sigma_deg = o.noise_deg;
    po.min_transmission_deg = o.min_transmission_deg;
    for (const PlannedPose& p : with_option_names([&] { return plan_poses(prior, po); }).poses)
      o.readings.emplace_back(p.boom_cyl_mm, p.bucket_cyl_mm);
  }
  const Model truth = [&] {
    if (!a.as_built.empty()) return load_model(a.as_built);
    Machine m = perturb_machine(prior.machine(), *a.perturb_seed, a.perturb_scale);
    std::ostringstream name;
    name << prior.machine().name << " as-built (simulated: seed " << *a.perturb_seed << ", " << a.perturb_scale
         << "x tolerance)";
    m.name = name.str();
    return Model::create(std::move(m));
  }();
  MeasurementSet m = with_option_names([&] { return simulate_measurements(truth, prior, o); });
  m.source = a.out;
  write_text(a.out, to_csv(m), "--out");
  if (!a.truth.empty()) {
    // The truth carries the stroke-sensor offsets the readings were simulated with, so that
    // the virtual loader and the estimator can be run on exactly this machine.
    Machine true_machine = truth.machine();
    true_machine.sensors.boom_stroke_offset_mm = o.boom_offset_mm;
    true_machine.sensors.bucket_stroke_offset_mm = o.bucket_offset_mm;
    std::ostringstream provenance;
    provenance << "The true machine '" << true_machine.name << "' of the simulated measurements " << a.out
               << ",\nwritten by zbar simulate-measurements; stroke-sensor offsets as simulated.";
    write_text(a.truth, to_toml(true_machine, provenance.str()), "--truth");
  }
  std::printf("wrote %zu observations at %zu poses of '%s' to %s\n", m.observations.size(), m.poses.size(),
              truth.machine().name.c_str(), a.out.c_str());
  if (!a.truth.empty()) std::printf("wrote the true machine to %s\n", a.truth.c_str());
  return kExitOk;
}

// ---------------------------------------------------------------- calibrate

struct CalibrateArgs {
  // Bound option by option: their defaults and checks are the library's.
  CalibrationOptions options;
  PlanOptions plan_options;  // --plan
  std::optional<OptionBinding> binding;
  std::vector<std::string> files;
  std::string out, json, report_dir, name;
  bool report_pdf = true;
  bool fix_offsets = false;
  std::string prior_scale = "auto";
  bool verbose = false;
  bool plan = false;
  std::vector<std::string> point_targets = names(PlanOptions{}.point_targets);
  std::vector<std::string> angle_targets = names(PlanOptions{}.angle_targets);
};

std::string short_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

void write_report_page(const Json& report, const CalibrateArgs& a) {
  reports::CalibrationReportOptions options;
  options.source_name = a.json.empty() ? std::string("calibration") : a.json;
  options.figures.pdf = a.report_pdf;
  reports::require_finite(report);
  reports::write_calibration_report(report, a.report_dir, options);
  std::printf("report written: %s (open it in a browser)\n",
              (std::filesystem::path(a.report_dir) / "index.html").string().c_str());
}

int run_plan(const CalibrateArgs& a) {
  if (a.files.size() > 1)
    throw UsageError("--plan takes at most one file (the machine); measurements are what the plan is for");
  reports::check_outputs({{"--out", a.out}, {"--json", a.json}}, {a.files.begin(), a.files.end()});
  const Model prior = load_model_or_default(a.files.empty() ? std::string() : a.files[0]);
  PlanOptions o = a.plan_options;
  o.point_targets = parse_joints(a.point_targets, "--point-targets");
  o.angle_targets = parse_bodies(a.angle_targets, "--angle-targets");
  o.fit_sensor_offsets = !a.fix_offsets;
  a.binding->check(o);
  const PlanSummary s = with_option_names([&] { return plan_poses(prior, o); });
  std::cout << s.FullReport();
  if (!a.out.empty()) {
    std::string csv = "pose,boom_cyl_mm,bucket_cyl_mm\n";
    char line[128];
    for (std::size_t i = 0; i < s.poses.size(); ++i) {
      std::snprintf(line, sizeof line, "p%zu,%.3f,%.3f\n", i + 1, s.poses[i].boom_cyl_mm, s.poses[i].bucket_cyl_mm);
      csv += line;
    }
    write_text(a.out, csv, "--out");
    std::printf("wrote the planned poses to %s\n", a.out.c_str());
  }
  if (!a.json.empty()) write_text(a.json, reports::to_json_text(to_json(s, prior, o.kind)), "--json");
  if (!a.json.empty()) std::printf("wrote the plan to %s\n", a.json.c_str());
  return kExitOk;
}

int run_calibrate(const CalibrateArgs& a) {
  if (a.plan) return run_plan(a);
  if (a.files.empty()) throw UsageError("missing the measurements: zbar calibrate [MACHINE] MEASUREMENTS.csv --out FILE");
  if (a.files.size() > 2) throw UsageError("too many files: zbar calibrate [MACHINE] MEASUREMENTS.csv --out FILE");
  if (a.out.empty()) throw UsageError("option --out: the as-built machine file to write is required");
  // Refused before the fit, not after it.
  reports::check_outputs(
      {{"--out", a.out}, {"--json", a.json}, {"--report", a.report_dir, reports::OutputPath::Kind::Directory}},
      {a.files.begin(), a.files.end()});
  const Model prior = load_model_or_default(a.files.size() == 2 ? a.files[0] : std::string());
  const MeasurementSet m = with_option_names([&] { return read_measurements(a.files.back()); });
  CalibrationOptions o = a.options;
  o.fit_sensor_offsets = !a.fix_offsets;
  if (a.prior_scale != "auto") {
    double k = 0.0;
    std::istringstream in(a.prior_scale);
    if (!(in >> k) || !in.eof() || !(k > 0.0) || !std::isfinite(k))
      throw UsageError("option --prior-scale: value '" + a.prior_scale + "' must be auto or a positive number");
    o.prior_scale = k;
  }
  a.binding->check(o);
  const CalibrationSummary s = with_option_names([&] { return calibrate(prior, m, o); });
  std::cout << (a.verbose ? s.FullReport() + "\n" : s.BriefReport() + "\n" + s.OutlierReport());
  if (s.status == CalibrationStatus::Misfit) {
    // Not a result: no as-built file. The report, when asked for, says what went wrong and where.
    const Json report = to_json(s, m, prior);
    if (!a.json.empty()) {
      write_text(a.json, reports::to_json_text(report), "--json");
      std::printf("wrote the report of the misfit to %s\n", a.json.c_str());
    }
    if (!a.report_dir.empty()) write_report_page(report, a);
    std::cerr << "zbar: error: calibration misfit: " << s.message
              << (o.loss == RobustLoss::None ? " (--loss huber)" : "") << "; the as-built machine was not written to "
              << a.out << "\n";
    return kExitMisfit;
  }
  if (s.status != CalibrationStatus::Converged) {
    std::cerr << "zbar: error: calibration " << name(s.status) << ": " << s.message << "; nothing was written\n";
    return kExitFailure;
  }
  // The as-built file must read back as a machine that every command accepts.
  Machine as_built = s.as_built;
  // The estimator reads the stroke sensors through these, so the as-built file carries them.
  if (s.boom_offset.fitted) as_built.sensors.boom_stroke_offset_mm = s.boom_offset.estimate_mm;
  if (s.bucket_offset.fitted) as_built.sensors.bucket_stroke_offset_mm = s.bucket_offset.estimate_mm;
  // Its own name, so an as-built file is never taken for the drawing it came from.
  as_built.name = a.name.empty() ? std::filesystem::path(a.files.back()).stem().string() : a.name;
  std::ostringstream provenance;
  provenance << "As-built machine '" << as_built.name << "', written by zbar calibrate from the measurements "
             << a.files.back() << "\non the prior machine '" << prior.machine().name << "'"
             << (a.files.size() == 2 ? " (" + a.files[0] + ")" : std::string(" (embedded)")) << ": "
             << s.observation_count << " observations, loss " << s.loss << ", prior scale "
             << short_number(s.prior_scale) << ", residual RMS " << short_number(s.rms_after)
             << " sigma.";
  const std::string toml = to_toml(as_built, provenance.str());
  parse_model(toml, a.out);
  const Json report = a.json.empty() && a.report_dir.empty() ? Json() : to_json(s, m, prior);
  const std::string json = a.json.empty() ? std::string() : reports::to_json_text(report);
  write_text(a.out, toml, "--out");
  if (!a.json.empty()) write_text(a.json, json, "--json");
  std::printf("wrote the as-built machine to %s%s%s\n", a.out.c_str(), a.json.empty() ? "" : " and the report to ",
              a.json.c_str());
  if (!a.report_dir.empty()) write_report_page(report, a);
  return kExitOk;
}

}  // namespace

void add_simulate_measurements_command(CLI::App& app, Runner& run) {
  auto a = std::make_shared<SimulateArgs>();
  CLI::App* sub = app.add_subcommand(
      "simulate-measurements", "Synthetic calibration measurements of a machine perturbed within (K times) its tolerance");
  sub->add_option("machine", a->machine, "Machine file (TOML); the embedded zbar-15t when omitted");
  auto* ab = sub->add_option("--as-built", a->as_built, "The true machine, as a machine file")->check(CLI::ExistingFile);
  auto* ps = sub->add_option("--perturb-seed", a->perturb_seed, "Draw the true machine from the tolerance with this seed");
  ab->excludes(ps);
  sub->add_option("--perturb-scale", a->perturb_scale, "Multiply every drawn bore deviation by K")->capture_default_str();
  a->binding.emplace(sub);
  OptionBinding& bind = *a->binding;
  SimulationOptions& o = a->options;
  // Required, so its default is not shown: "INT=12 REQUIRED" read as a contradiction.
  bind.bind("--poses", "poses", o.poses, "Number of poses, drawn uniformly over both strokes")
      ->required()
      ->default_str("");
  sub->add_option("--kinds", a->kinds, "Measurement kinds: point, angle")->delimiter(',')->capture_default_str();
  sub->add_option("--point-targets", a->point_targets, "Pins the tracker measures")->delimiter(',')->capture_default_str();
  sub->add_option("--angle-targets", a->angle_targets, "Bodies carrying inclinometers")->delimiter(',')->capture_default_str();
  bind.bind("--noise-mm", "noise_mm", o.noise_mm, "Point noise, standard deviation per axis, mm");
  bind.bind("--noise-deg", "noise_deg", o.noise_deg, "Angle noise, standard deviation, deg");
  sub->add_option("--offsets", a->offsets,
                  "Stroke-sensor offsets of the boom and the bucket cylinder, mm, as BOOM,BUCKET (true length = "
                  "reading + offset); default 0,0")
      ->delimiter(',')
      ->expected(2)
      ->type_name("BOOM_MM,BUCKET_MM");
  sub->add_option("--noise-seed", a->noise_seed, "Seed of the poses and the noise (default: the perturbation seed, or 1)");
  bind.bind("--min-transmission", "min_transmission_deg", o.min_transmission_deg,
            "Only poses whose dyads transmit at least this well, deg");
  sub->add_flag("--planned", a->planned, "Measure at the poses zbar calibrate --plan proposes instead of random ones");
  sub->add_option("--out", a->out, "Measurements CSV to write")->required();
  sub->add_option("--truth", a->truth, "Also write the true machine (TOML)");
  sub->callback([&run, a] { run = [a] { return run_simulate(*a); }; });
}

void add_calibrate_command(CLI::App& app, Runner& run) {
  auto a = std::make_shared<CalibrateArgs>();
  CLI::App* sub = app.add_subcommand("calibrate", "Fit one machine's as-built bores and stroke-sensor offsets to measurements");
  sub->add_option("files", a->files, "[MACHINE] MEASUREMENTS.csv (the embedded zbar-15t when no machine is given)");
  sub->add_option("--out", a->out,
                  "Required: the as-built machine file to write (with --plan optional: the planned poses as CSV)");
  sub->add_option("--json", a->json, "Write the calibration (or plan) report as JSON");
  sub->add_option("--name", a->name, "Name of the as-built machine (default: the measurement file's stem)");
  sub->add_option("--report", a->report_dir, "Also write figures and an offline index.html into this directory");
  sub->add_flag("--no-pdf", [a](std::int64_t) { a->report_pdf = false; }, "With --report: skip the PDF copy of each figure (PNG and SVG are written)");
  a->binding.emplace(sub);
  OptionBinding& bind = *a->binding;
  CalibrationOptions& o = a->options;
  PlanOptions& po = a->plan_options;
  bind.bind_enum("--loss", "loss", o.loss, kRobustLosses, "Robust loss");
  bind.bind("--loss-scale", "loss_scale", o.loss_scale, "Residual, in sigmas, beyond which the loss down-weights");
  sub->add_flag("--fix-offsets", a->fix_offsets, "Take the stroke sensors as exact (offsets fixed at zero)");
  bind.bind("--max-iterations", "max_iterations", o.max_iterations, "Solver iteration limit");
  bind.bind("--unidentifiable-ratio", "unidentifiable_std_ratio", o.unidentifiable_std_ratio,
            "Report a length as unidentifiable when its std stays above this fraction of the prior's");
  sub->add_option("--prior-scale", a->prior_scale,
                  "Prior sigma = tolerance sigma x this; auto: estimated from the data, never below 1")
      ->capture_default_str();
  bind.bind("--misfit-probability", "misfit_probability", o.misfit_probability,
            "Exit 4 and write no as-built file when correct data would give residuals this large with less "
            "than this probability (chi-square test; 0: never)");
  sub->add_flag("-v,--verbose", a->verbose, "Print every table and the solver's full report, not the one-line summary");
  sub->add_flag("--plan", a->plan, "Propose the poses to measure (D-optimal over the stroke grid) instead of fitting");
  bind.bind_enum("--kind", "kind", po.kind, kObservationKinds, "--plan: measurement kind");
  bind.bind("--poses", "poses", po.poses, "--plan: number of poses");
  sub->add_option("--point-targets", a->point_targets, "--plan: pins measured")->delimiter(',')->capture_default_str();
  sub->add_option("--angle-targets", a->angle_targets, "--plan: bodies with inclinometers")->delimiter(',')->capture_default_str();
  bind.bind("--sigma-mm", "sigma_mm", po.sigma_mm, "--plan: point measurement sigma, mm");
  bind.bind("--sigma-deg", "sigma_deg", po.sigma_deg, "--plan: angle measurement sigma, deg");
  bind.bind("--grid", "grid", po.grid, "--plan: candidate lengths per stroke");
  bind.bind("--min-transmission", "min_transmission_deg", po.min_transmission_deg,
            "--plan: skip poses transmitting worse, deg");
  sub->callback([&run, a] { run = [a] { return run_calibrate(*a); }; });
}

}  // namespace zbar::cli
