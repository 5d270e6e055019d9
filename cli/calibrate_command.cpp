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
#include "zbar/calibration/calibrate.hpp"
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
  if (k == "point") return ObservationKind::Point;
  if (k == "angle") return ObservationKind::Angle;
  throw UsageError("option " + option + ": unknown kind '" + k + "'; expected point or angle");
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

struct SimulateArgs {
  std::string machine, as_built, out, truth;
  std::optional<std::uint64_t> perturb_seed, noise_seed;
  double perturb_scale = 1.0;
  int poses = 0;
  std::vector<std::string> kinds{"point"};
  std::vector<std::string> point_targets{"D", "E", "F", "G", "H", "I"};
  std::vector<std::string> angle_targets{"boom", "bell_crank", "bucket"};
  double noise_mm = 0.02, noise_deg = 0.05;
  std::vector<double> offsets{0.0, 0.0};
  double min_transmission_deg = 15.0;
  bool planned = false;
};

int run_simulate(const SimulateArgs& a) {
  const Model prior = load_model_or_default(a.machine);
  if (a.as_built.empty() && !a.perturb_seed)
    throw UsageError("give the true machine: --as-built FILE, or --perturb-seed S (with --perturb-scale K)");
  if (!(a.perturb_scale >= 0.0) || !std::isfinite(a.perturb_scale))
    throw UsageError("option --perturb-scale: value " + number_text(a.perturb_scale) + " must be zero or positive");
  if (a.offsets.size() != 2) throw UsageError("option --offsets: expected two numbers BOOM,BUCKET (mm)");
  SimulationOptions o;
  o.poses = a.poses;
  o.points = o.angles = false;
  for (const std::string& k : a.kinds) (parse_kind(k, "--kinds") == ObservationKind::Point ? o.points : o.angles) = true;
  o.point_targets = parse_joints(a.point_targets, "--point-targets");
  o.angle_targets = parse_bodies(a.angle_targets, "--angle-targets");
  o.noise_mm = a.noise_mm;
  o.noise_deg = a.noise_deg;
  o.boom_offset_mm = a.offsets[0];
  o.bucket_offset_mm = a.offsets[1];
  o.min_transmission_deg = a.min_transmission_deg;
  o.seed = a.noise_seed.value_or(a.perturb_seed.value_or(1));
  if (a.planned) {
    // Where zbar calibrate --plan would send the technician, for the first kind given.
    PlanOptions po;
    po.poses = a.poses;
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
  std::vector<std::string> files;
  std::string out, json, report_dir, name;
  bool report_pdf = true;
  std::string loss = "none";
  double loss_scale = 3.0;
  bool fix_offsets = false;
  int max_iterations = 100;
  double unidentifiable_ratio = 0.9;
  std::string prior_scale = "auto";
  double misfit_probability = 1e-6;
  bool verbose = false;
  // --plan
  bool plan = false;
  std::string kind = "point";
  int poses = 12;
  std::vector<std::string> point_targets{"D", "E", "F", "G", "H", "I"};
  std::vector<std::string> angle_targets{"boom", "bell_crank", "bucket"};
  double sigma_mm = 0.02, sigma_deg = 0.05;
  int grid = 9;
  double min_transmission_deg = 15.0;
};

Json vec2(const Vec2& v) { return Json::array({v.x(), v.y()}); }

std::string short_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

Json calibration_json(const CalibrationSummary& s, const MeasurementSet& m, const Model& prior) {
  Json j;
  j["machine"] = prior.machine().name;
  j["measurements"] = m.source;
  j["status"] = name(s.status);
  j["message"] = s.message;
  j["iterations"] = s.iterations;
  j["total_iterations"] = s.total_iterations;
  j["misfit_test"] = {{"chi_square", s.kept_chi_square},
                      {"degrees_of_freedom", s.kept_degrees_of_freedom},
                      {"limit", s.misfit_chi_square_limit},
                      {"rows", s.loss == "none" ? "all" : "all but the suspected outliers"}};
  j["loss"] = s.loss;
  j["prior_scale"] = {{"value", s.prior_scale}, {"estimated", s.prior_scale_estimated}};
  Json lengths = Json::object();
  for (const LengthEstimate& L : s.lengths)
    lengths[L.key] = {{"nominal", L.nominal_mm},   {"prior", L.prior_mm},         {"estimate", L.estimate_mm},
                      {"shift", L.estimate_mm - L.prior_mm}, {"std", L.std_mm}, {"prior_std", L.prior_std_mm},
                      {"tolerance_std", L.tolerance_std_mm}, {"identified", L.identified}};
  j["link_lengths_mm"] = lengths;
  auto offset = [](const OffsetEstimate& o) {
    return Json{{"estimate", o.estimate_mm}, {"std", o.std_mm}, {"fitted", o.fitted}};
  };
  j["sensor_offsets_mm"] = {{"boom", offset(s.boom_offset)}, {"bucket", offset(s.bucket_offset)}};
  j["residual_rms"] = {{"before", s.rms_before}, {"after", s.rms_after}, {"unit", "sigma"}};
  auto optional_pair = [](const std::optional<double>& b, const std::optional<double>& a) {
    return b ? Json{{"before", *b}, {"after", *a}} : Json(nullptr);
  };
  j["residual_rms_mm"] = optional_pair(s.point_rms_mm_before, s.point_rms_mm_after);
  j["residual_rms_deg"] = optional_pair(s.angle_rms_deg_before, s.angle_rms_deg_after);
  j["chi_square"] = s.chi_square;
  j["degrees_of_freedom"] = s.degrees_of_freedom;
  j["chi_square_per_dof"] = s.chi_square_per_dof;
  j["condition_number"] = s.condition_number;
  j["singular_values"] = Json(std::vector<double>(s.singular_values.data(), s.singular_values.data() + s.singular_values.size()));
  Json unseen = Json::array();
  for (const UnseenDirection& u : s.unidentifiable) {
    Json comps = Json::object();
    for (const auto& [k, v] : u.components) comps[k] = v;
    unseen.push_back({{"std_ratio", u.std_ratio}, {"components_mm", comps}, {"description", u.description()}});
  }
  j["unidentifiable"] = unseen;
  j["unidentifiable_lengths"] = s.unidentifiable_lengths;
  j["data_null_directions"] = s.data_null_directions;
  Json bores = Json::object();
  for (int b = 0; b < kBoreCount; ++b)
    bores[bore_name(static_cast<Bore>(b))] = {{"prior", vec2(prior.machine().bores[b])},
                                              {"estimate", vec2(s.as_built.bores[b])},
                                              {"std", vec2(s.bore_std_mm[b])}};
  j["bores_mm"] = bores;
  Json params;
  params["names"] = s.parameter_names;
  params["estimate"] = std::vector<double>(s.parameters.data(), s.parameters.data() + s.parameters.size());
  std::vector<double> sd;
  for (int i = 0; i < s.covariance.rows(); ++i) sd.push_back(std::sqrt(std::max(0.0, s.covariance(i, i))));
  params["std"] = sd;
  Json corr = Json::array();
  for (int i = 0; i < s.correlation.rows(); ++i) {
    std::vector<double> row(static_cast<std::size_t>(s.correlation.cols()));
    for (int k = 0; k < s.correlation.cols(); ++k) row[static_cast<std::size_t>(k)] = s.correlation(i, k);
    corr.push_back(row);
  }
  params["correlation"] = corr;
  j["parameters"] = params;
  // Per pose, for the report page: residuals before and after.
  Json poses = Json::array();
  for (std::size_t p = 0; p < m.poses.size(); ++p) {
    Json obs = Json::array();
    double sum_before = 0.0, sum_after = 0.0;
    int values = 0;
    for (const ObservationResidual& r : s.residuals) {
      const Observation& o = m.observations[r.observation];
      if (o.pose != p) continue;
      const bool point = o.kind == ObservationKind::Point;
      sum_before += r.whitened_before * r.whitened_before;
      sum_after += r.whitened_after * r.whitened_after;
      values += point ? 2 : 1;
      obs.push_back({{"line", o.line},
                     {"kind", name(o.kind)},
                     {"target", o.target()},
                     {"sigma", o.sigma},
                     {"residual_before", point ? vec2(r.before) : Json(r.before.x())},
                     {"residual_after", point ? vec2(r.after) : Json(r.after.x())},
                     {"whitened_before", r.whitened_before},
                     {"whitened_after", r.whitened_after},
                     {"weight", r.weight},
                     {"suspected_outlier", r.suspected_outlier}});
    }
    poses.push_back({{"pose", m.poses[p].id},
                     {"line", m.poses[p].line},
                     {"boom_cyl_mm", m.poses[p].boom_cyl_mm},
                     {"bucket_cyl_mm", m.poses[p].bucket_cyl_mm},
                     {"rms_before", std::sqrt(sum_before / std::max(1, values))},
                     {"rms_after", std::sqrt(sum_after / std::max(1, values))},
                     {"observations", obs}});
  }
  j["poses"] = poses;
  Json outliers = Json::array();
  for (std::size_t i : s.suspected_outliers) {
    const ObservationResidual& r = s.residuals[i];
    const Observation& o = m.observations[r.observation];
    outliers.push_back({{"line", r.line}, {"pose", m.poses[o.pose].id}, {"kind", name(o.kind)}, {"target", o.target()},
                        {"whitened_after", r.whitened_after}, {"weight", r.weight}});
  }
  j["suspected_outliers"] = outliers;
  j["ceres"] = {{"brief_report", s.ceres_brief_report}};
  return j;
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
  const Model prior = load_model_or_default(a.files.empty() ? std::string() : a.files[0]);
  PlanOptions o;
  o.poses = a.poses;
  o.kind = parse_kind(a.kind, "--kind");
  o.point_targets = parse_joints(a.point_targets, "--point-targets");
  o.angle_targets = parse_bodies(a.angle_targets, "--angle-targets");
  o.sigma_mm = a.sigma_mm;
  o.sigma_deg = a.sigma_deg;
  o.grid = a.grid;
  o.min_transmission_deg = a.min_transmission_deg;
  o.fit_sensor_offsets = !a.fix_offsets;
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
  if (!a.json.empty()) {
    Json j;
    j["machine"] = prior.machine().name;
    j["kind"] = a.kind;
    j["candidates"] = s.candidates;
    j["log_det_gain"] = s.log_det_gain;
    Json poses = Json::array();
    for (const PlannedPose& p : s.poses)
      poses.push_back({{"boom_cyl_mm", p.boom_cyl_mm}, {"bucket_cyl_mm", p.bucket_cyl_mm},
                       {"boom_angle_deg", p.boom_angle_deg}, {"bucket_angle_deg", p.bucket_angle_deg}});
    j["poses"] = poses;
    Json lengths = Json::object();
    for (int i = 0; i < kBorePairCount; ++i)
      lengths[s.length_keys[static_cast<std::size_t>(i)]] = {{"prior_std", s.prior_std_mm[static_cast<std::size_t>(i)]},
                                                             {"planned_std", s.planned_std_mm[static_cast<std::size_t>(i)]}};
    j["link_lengths_mm"] = lengths;
    write_text(a.json, reports::to_json_text(j), "--json");
    std::printf("wrote the plan to %s\n", a.json.c_str());
  }
  return kExitOk;
}

int run_calibrate(const CalibrateArgs& a) {
  if (a.plan) return run_plan(a);
  if (a.files.empty()) throw UsageError("missing the measurements: zbar calibrate [MACHINE] MEASUREMENTS.csv --out FILE");
  if (a.files.size() > 2) throw UsageError("too many files: zbar calibrate [MACHINE] MEASUREMENTS.csv --out FILE");
  if (a.out.empty()) throw UsageError("option --out: the as-built machine file to write is required");
  // Refused before the fit, not after it.
  if (std::error_code ec; !a.report_dir.empty() && std::filesystem::exists(a.report_dir, ec) &&
                          !std::filesystem::is_directory(a.report_dir, ec))
    throw UsageError("option --report: " + a.report_dir + " exists and is not a directory");
  const Model prior = load_model_or_default(a.files.size() == 2 ? a.files[0] : std::string());
  const MeasurementSet m = with_option_names([&] { return read_measurements(a.files.back()); });
  CalibrationOptions o;
  if (a.loss == "none") o.loss = RobustLoss::None;
  else if (a.loss == "huber") o.loss = RobustLoss::Huber;
  else if (a.loss == "cauchy") o.loss = RobustLoss::Cauchy;
  else throw UsageError("option --loss: unknown loss '" + a.loss + "'; expected none, huber or cauchy");
  o.loss_scale = a.loss_scale;
  o.fit_sensor_offsets = !a.fix_offsets;
  o.max_iterations = a.max_iterations;
  o.unidentifiable_std_ratio = a.unidentifiable_ratio;
  o.misfit_probability = a.misfit_probability;
  if (a.prior_scale != "auto") {
    double k = 0.0;
    std::istringstream in(a.prior_scale);
    if (!(in >> k) || !in.eof() || !(k > 0.0) || !std::isfinite(k))
      throw UsageError("option --prior-scale: value '" + a.prior_scale + "' must be auto or a positive number");
    o.prior_scale = k;
  }
  const CalibrationSummary s = with_option_names([&] { return calibrate(prior, m, o); });
  std::cout << (a.verbose ? s.FullReport() + "\n" : s.BriefReport() + "\n" + s.OutlierReport());
  if (s.status == CalibrationStatus::Misfit) {
    // Not a result: no as-built file. The report, when asked for, says what went wrong and where.
    const Json report = calibration_json(s, m, prior);
    if (!a.json.empty()) {
      write_text(a.json, reports::to_json_text(report), "--json");
      std::printf("wrote the report of the misfit to %s\n", a.json.c_str());
    }
    if (!a.report_dir.empty()) write_report_page(report, a);
    std::cerr << "zbar: error: calibration misfit: " << s.message
              << (a.loss == "none" ? " (--loss huber)" : "") << "; the as-built machine was not written to "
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
  const Json report = a.json.empty() && a.report_dir.empty() ? Json() : calibration_json(s, m, prior);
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
  sub->add_option("--poses", a->poses, "Number of poses, drawn uniformly over both strokes")->required();
  sub->add_option("--kinds", a->kinds, "Measurement kinds: point, angle")->delimiter(',')->capture_default_str();
  sub->add_option("--point-targets", a->point_targets, "Pins the tracker measures")->delimiter(',')->capture_default_str();
  sub->add_option("--angle-targets", a->angle_targets, "Bodies carrying inclinometers")->delimiter(',')->capture_default_str();
  sub->add_option("--noise-mm", a->noise_mm, "Point noise, standard deviation per axis, mm")->capture_default_str();
  sub->add_option("--noise-deg", a->noise_deg, "Angle noise, standard deviation, deg")->capture_default_str();
  sub->add_option("--offsets", a->offsets,
                  "Stroke-sensor offsets of the boom and the bucket cylinder, mm, as BOOM,BUCKET (true length = "
                  "reading + offset); default 0,0")
      ->delimiter(',')
      ->expected(2)
      ->type_name("BOOM_MM,BUCKET_MM");
  sub->add_option("--noise-seed", a->noise_seed, "Seed of the poses and the noise (default: the perturbation seed, or 1)");
  sub->add_option("--min-transmission", a->min_transmission_deg, "Only poses whose dyads transmit at least this well, deg")
      ->capture_default_str();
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
  sub->add_option("--loss", a->loss, "Robust loss: none, huber or cauchy")->capture_default_str();
  sub->add_option("--loss-scale", a->loss_scale, "Residual, in sigmas, beyond which the loss down-weights")
      ->capture_default_str();
  sub->add_flag("--fix-offsets", a->fix_offsets, "Take the stroke sensors as exact (offsets fixed at zero)");
  sub->add_option("--max-iterations", a->max_iterations, "Solver iteration limit")->capture_default_str();
  sub->add_option("--unidentifiable-ratio", a->unidentifiable_ratio,
                  "Report a length as unidentifiable when its std stays above this fraction of the prior's")
      ->capture_default_str();
  sub->add_option("--prior-scale", a->prior_scale,
                  "Prior sigma = tolerance sigma x this; auto: estimated from the data, never below 1")
      ->capture_default_str();
  sub->add_option("--misfit-probability", a->misfit_probability,
                  "Exit 4 and write no as-built file when correct data would give residuals this large with less "
                  "than this probability (chi-square test; 0: never)")
      ->capture_default_str();
  sub->add_flag("-v,--verbose", a->verbose, "Print every table and the solver's full report, not the one-line summary");
  sub->add_flag("--plan", a->plan, "Propose the poses to measure (D-optimal over the stroke grid) instead of fitting");
  sub->add_option("--kind", a->kind, "--plan: measurement kind, point or angle")->capture_default_str();
  sub->add_option("--poses", a->poses, "--plan: number of poses")->capture_default_str();
  sub->add_option("--point-targets", a->point_targets, "--plan: pins measured")->delimiter(',')->capture_default_str();
  sub->add_option("--angle-targets", a->angle_targets, "--plan: bodies with inclinometers")->delimiter(',')->capture_default_str();
  sub->add_option("--sigma-mm", a->sigma_mm, "--plan: point measurement sigma, mm")->capture_default_str();
  sub->add_option("--sigma-deg", a->sigma_deg, "--plan: angle measurement sigma, deg")->capture_default_str();
  sub->add_option("--grid", a->grid, "--plan: candidate lengths per stroke")->capture_default_str();
  sub->add_option("--min-transmission", a->min_transmission_deg, "--plan: skip poses transmitting worse, deg")
      ->capture_default_str();
  sub->callback([&run, a] { run = [a] { return run_calibrate(*a); }; });
}

}  // namespace zbar::cli
