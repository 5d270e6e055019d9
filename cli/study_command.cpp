// zbar study: the Monte Carlo / QMC / linearised tolerance study over a sweep of poses.
#include <unistd.h>

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "command.hpp"
#include "option_binding.hpp"
#include "pose_options.hpp"
#include "zbar/kinematics/machine_file.hpp"
#include "zbar/reports/io.hpp"
#include "zbar/reports/study_report.hpp"
#include "zbar/tolerance/study.hpp"
#include "zbar/tolerance/study_json.hpp"

namespace zbar::cli {

namespace {

struct StudyArgs {
  tolerance::StudyOptions options;  // bound option by option: its defaults and checks are the library's
  std::optional<OptionBinding> binding;
  std::string machine;
  std::optional<std::string> model, distribution;  // ToString names; default: the machine file
  std::optional<double> radius_mm;
  std::optional<double> containment;
  std::vector<std::string> joint_radius;
  std::vector<std::string> poses;
  std::optional<std::string> grid;
  std::string plot_poses = "first";
  std::string json_path, csv_path, dump_path, report_dir;
  bool report_pdf = true;
  bool samples_given = false, replicates_given = false;
};

double parse_number(std::string_view text, const std::string& context) {
  double v = 0.0;
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, v);
  if (text.empty() || r.ec != std::errc() || r.ptr != end || !std::isfinite(v))
    throw UsageError(context + ": '" + std::string(text) + "' is not a number");
  return v;
}

std::vector<std::string_view> split(std::string_view s, char sep) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t k = s.find(sep, start);
    out.push_back(s.substr(start, k == std::string_view::npos ? std::string_view::npos : k - start));
    if (k == std::string_view::npos) return out;
    start = k + 1;
  }
}

// "boom=MM,bucket=MM" or "boom-angle=DEG,bucket-angle=DEG" (either may be left out).
CylinderLengths parse_pose(const Model& model, const std::string& spec) {
  const std::string option = "option --pose '" + spec + "'";
  std::optional<double> boom, bucket, boom_angle, bucket_angle;
  for (std::string_view item : split(spec, ',')) {
    const std::size_t eq = item.find('=');
    if (eq == std::string_view::npos)
      throw UsageError(option + ": expected KEY=VALUE items (boom=MM, bucket=MM, boom-angle=DEG, bucket-angle=DEG)");
    const std::string_view key = item.substr(0, eq), value = item.substr(eq + 1);
    const double v = parse_number(value, option + " " + std::string(key));
    std::optional<double>* slot = key == "boom"           ? &boom
                                  : key == "bucket"       ? &bucket
                                  : key == "boom-angle"   ? &boom_angle
                                  : key == "bucket-angle" ? &bucket_angle
                                                          : nullptr;
    if (!slot)
      throw UsageError(option + ": unknown key '" + std::string(key) +
                       "' (expected boom, bucket, boom-angle or bucket-angle)");
    if (*slot) throw UsageError(option + ": '" + std::string(key) + "' given twice");
    *slot = v;
  }
  if (boom && boom_angle) throw UsageError(option + ": give boom or boom-angle, not both");
  if (bucket && bucket_angle) throw UsageError(option + ": give bucket or bucket-angle, not both");
  // resolve_pose's messages read "option <name>: ...".
  const std::string named = "--pose '" + spec + "'";
  return resolve_pose(model, boom, bucket, boom_angle, bucket_angle, named + " boom", named + " bucket",
                      named + " boom-angle", named + " bucket-angle");
}

std::pair<int, int> parse_grid(const std::string& text) {
  const auto parts = split(text, 'x');
  auto count = [&](std::string_view s) {
    int v = 0;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size() || v < 1 || v > 1000)
      throw UsageError("option --grid: '" + text + "' must be RxC with R and C whole numbers from 1 to 1000, e.g. 5x5");
    return v;
  };
  if (parts.size() != 2) throw UsageError("option --grid: '" + text + "' must be RxC, e.g. 5x5");
  return {count(parts[0]), count(parts[1])};
}

// R boom lengths by C bucket lengths, evenly over both strokes, ends included (one: mid-stroke).
std::vector<tolerance::StudyPose> grid_poses(const Model& model, int rows, int cols) {
  auto at = [](const CylinderSpec& c, int k, int n) {
    return n == 1 ? c.retracted_mm + 0.5 * c.stroke_mm : c.retracted_mm + c.stroke_mm * double(k) / double(n - 1);
  };
  std::vector<tolerance::StudyPose> out;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      out.push_back({at(model.boom_cylinder(), r, rows), at(model.bucket_cylinder(), c, cols)});
  return out;
}

ToleranceSpec tolerance_from(const Model& model, const StudyArgs& a) {
  ToleranceSpec t = model.machine().tolerance;
  if (a.model) FromString(*a.model, &t.model);  // the option accepts these names only
  if (a.distribution) FromString(*a.distribution, &t.distribution);
  if (a.radius_mm) {
    if (!(*a.radius_mm > 0.0) || !std::isfinite(*a.radius_mm))
      throw UsageError("option --radius: " + number_text(*a.radius_mm) + " mm must be positive");
    t.radius_mm = *a.radius_mm;
  }
  if (a.containment) {
    if (!(*a.containment > 0.0 && *a.containment < 1.0))
      throw UsageError("option --containment: " + number_text(*a.containment) + " must lie strictly between 0 and 1");
    t.containment = *a.containment;
  }
  for (const std::string& item : a.joint_radius) {
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos)
      throw UsageError("option --joint-radius '" + item + "': expected JOINT=MM, e.g. F=0.1");
    const std::string label = item.substr(0, eq);
    const std::optional<Joint> j = joint_from_name(label);
    if (!j) throw UsageError("option --joint-radius '" + item + "': unknown joint '" + label + "' (joints are A to I)");
    const double r = parse_number(std::string_view(item).substr(eq + 1), "option --joint-radius '" + item + "'");
    if (!(r > 0.0)) throw UsageError("option --joint-radius '" + item + "': the radius must be positive");
    t.joint_radius_mm[index(*j)] = r;
  }
  return t;
}

// The study JSON written pose by pose (tolerance::write_json_text): the same bytes as
// to_json_text(to_json(res), indent) without the whole document in memory, as a tree or as
// text. Atomic like write_file_atomically: a temporary file beside `path`, renamed over it
// when complete.
void write_study_json_streamed(const std::string& path, const tolerance::StudyResult& res, int indent, int threads) {
  namespace fs = std::filesystem;
  // The shared atomic writer: a killed run leaves at most a temporary that the next write removes.
  reports::write_file_atomically(path, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path + ": cannot create " + tmp.string());
    tolerance::write_json_text(res, indent, [&](std::string_view piece) { out.write(piece.data(), static_cast<std::streamsize>(piece.size())); },
                               threads);
    out.flush();
    if (!out) throw std::runtime_error(path + ": write failed");
  });
}

int run_study(const StudyArgs& a) {
#if ZBAR_CLI_LEAN
  // The report needs PLplot and CGAL, which only zbar-full loads: it runs the whole command.
  if (!a.report_dir.empty()) return run_full_binary();
#endif
  using Out = reports::OutputPath;
  reports::check_outputs({{"--json", a.json_path},
                          {"--csv", a.csv_path},
                          {"--dump-samples", a.dump_path},
                          {"--report", a.report_dir, Out::Kind::Directory}},
                         {a.machine});
  tolerance::StudyOptions opt = a.options;
  opt.keep_samples = !a.dump_path.empty();
  a.binding->check(opt);
  const tolerance::Method method = opt.method;
  const Model model = load_model_or_default(a.machine);
  const ToleranceSpec tol = tolerance_from(model, a);

  std::vector<tolerance::StudyPose> poses;
  for (const std::string& spec : a.poses) {
    const CylinderLengths L = parse_pose(model, spec);
    PoseData<double> d;
    if (const PoseStatus s = solve_pose(model.geometry(), L.boom_mm, L.bucket_mm, d); s != PoseStatus::Ok) {
      std::ostringstream os;
      os << "option --pose '" << spec << "': the nominal machine does not assemble at boom_cyl_mm=" << L.boom_mm
         << ", bucket_cyl_mm=" << L.bucket_mm << ": " << describe(s);
      throw AssemblyError(os.str());
    }
    poses.push_back({L.boom_mm, L.bucket_mm});
  }
  if (a.grid) {
    const auto [rows, cols] = parse_grid(*a.grid);
    for (const auto& p : grid_poses(model, rows, cols)) poses.push_back(p);
  }
  if (a.poses.empty() && !a.grid) {
    poses.push_back({model.reference_boom_cyl_mm(), model.reference_bucket_cyl_mm()});
    for (const auto& p : grid_poses(model, 5, 5)) poses.push_back(p);
  }

  opt.plot_poses = a.plot_poses == "all" ? tolerance::PlotPoses::All : tolerance::PlotPoses::First;

  // Options this choice ignores are said to be ignored, not silently dropped.
  if (opt.truncated && tol.distribution != ToleranceDistribution::Normal)
    std::fprintf(stderr, "zbar study: warning: --truncate applies to the normal distribution only; ignored with %s\n",
                 a.distribution.value_or("the machine file's distribution").c_str());
  if (method == tolerance::Method::Dlm && a.samples_given)
    std::fprintf(stderr, "zbar study: warning: --samples is ignored with --method dlm (the linearisation draws none)\n");
  if (method != tolerance::Method::Qmc && method != tolerance::Method::LatinHypercube && a.replicates_given)
    std::fprintf(stderr, "zbar study: warning: --replicates applies to qmc and lhs only; ignored with %s\n",
                 ToString(method));
  if (a.containment && tol.distribution != ToleranceDistribution::Normal)
    std::fprintf(stderr, "zbar study: warning: --containment applies to the normal distribution only; ignored\n");


  // A progress bar only for a person watching, and only once the run has lasted a second.
  const bool tty = isatty(fileno(stderr)) != 0;
  const auto start = std::chrono::steady_clock::now();
  bool drew = false;
  double last_drawn = 0.0;
  tolerance::Progress progress;
  if (tty && method != tolerance::Method::Dlm)
    progress = [&](std::int64_t done, std::int64_t total) {
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      // After the first second, at most ten redraws a second, and always the final one.
      if (elapsed < 1.0 || total <= 0 || (done < total && elapsed - last_drawn < 0.1)) return;
      last_drawn = elapsed;
      const int width = 40;
      const int filled = static_cast<int>(double(width) * double(done) / double(total));
      std::fprintf(stderr, "\rzbar study [%-*s] %3d%% %lld/%lld samples", width, std::string(filled, '#').c_str(),
                   static_cast<int>(100.0 * double(done) / double(total)), static_cast<long long>(done),
                   static_cast<long long>(total));
      drew = true;
    };
  tolerance::StudyResult res;
  try {
    res = tolerance::run_study(model, tol, poses, opt, progress);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  if (drew) std::fprintf(stderr, "\n");

  for (const tolerance::PoseResult& r : res.poses)
    if (r.nominal_status != PoseStatus::Ok)
      std::fprintf(stderr, "zbar study: warning: grid pose boom_cyl_mm=%.3f, bucket_cyl_mm=%.3f left out: %s\n",
                   r.pose.boom_cyl_mm, r.pose.bucket_cyl_mm, describe(r.nominal_status));

  // One line: with plot samples an indented study is 2.3 times larger (45 MB for the default sweep).
  const int indent = opt.plot_samples > 0 ? -1 : 2;
  // The JSON is written pose by pose. The report is built from the result itself (a document
  // of the pose it details, the others' summaries straight from the result): the page zbar
  // report draws of the saved study.
  std::vector<std::string> written;
  // With --report the JSON file is written on a thread of its own while the report is built
  // (both only read `res`), and the terminal's lines are printed once both are done: the same
  // lines, files and exit codes, in less wall time.
  std::thread json_writer;
  std::exception_ptr json_error;
  struct Join {
    std::thread& thread;
    ~Join() {
      if (thread.joinable()) thread.join();
    }
  } join_on_exit{json_writer};
  if (!a.json_path.empty()) {
    if (a.report_dir.empty()) {
      write_study_json_streamed(a.json_path, res, indent, opt.threads);
    } else {
      json_writer = std::thread([&] {
        try {
          write_study_json_streamed(a.json_path, res, indent, opt.threads);
        } catch (...) {
          json_error = std::current_exception();
        }
      });
    }
    written.push_back(a.json_path + " (the study, JSON)");
  }
  if (!a.csv_path.empty()) {
    reports::write_file_atomically(a.csv_path, tolerance::summary_csv(res));
    written.push_back(a.csv_path + " (per-pose summary, CSV)");
  }
  if (!a.dump_path.empty()) {
    reports::write_file_atomically(a.dump_path, res.samples_csv);
    written.push_back(a.dump_path + " (every sample, CSV)");
  }
  if (!a.report_dir.empty()) {
    reports::StudyReportOptions options;
    options.source_name = a.json_path.empty() ? std::string("this study (not saved)") : a.json_path;
    options.figures.pdf = a.report_pdf;
#if !ZBAR_CLI_LEAN
    reports::write_study_report(res, model, a.report_dir, options);
#endif
  }
  if (json_writer.joinable()) json_writer.join();
  if (json_error) std::rethrow_exception(json_error);

  std::printf("%s\n", res.summary.BriefReport().c_str());
  std::printf("cylinder forces and head-side pressures at the full-scale payload, %.1f kg; worst joint: the largest "
              "99.73%% semi-axis\n",
              res.force_payload_kg);
  std::printf("pose  boom_cyl_mm  bucket_cyl_mm  assembled  F_std_x_mm  F_std_y_mm  worst  a9973_mm  lift_nominal_kg  "
              "lift_std_kg  boom_MPa  bucket_MPa\n");
  for (std::size_t p = 0; p < res.poses.size(); ++p) {
    const tolerance::PoseResult& r = res.poses[p];
    if (r.nominal_status != PoseStatus::Ok) continue;
    const auto& F = r.joints[index(Joint::F)];
    int worst = 0;
    double worst_a = -1.0;
    for (int j = 0; j < kJointCount; ++j)
      if (const double semi = error_ellipse(r.joints[j].cov, 0.9973).a; semi > worst_a) {
        worst_a = semi;
        worst = j;
      }
    std::printf("%4zu  %11.3f  %13.3f  %9.4f  %10.4f  %10.4f  %5s  %8.4f  %15.1f  %11.3f  %8.2f  %10.2f\n", p + 1,
                r.pose.boom_cyl_mm, r.pose.bucket_cyl_mm,
                method == tolerance::Method::Dlm ? 1.0 : r.assembled_fraction(), F.std.x(), F.std.y(),
                kJointNames[worst].data(), worst_a, r.lift_defined ? r.lift_capacity_kg.nominal : 0.0,
                r.lift_defined ? r.lift_capacity_kg.std : 0.0, r.boom_force_N.mean / res.boom_head_area_mm2,
                r.bucket_force_N.mean / res.bucket_head_area_mm2);
  }
  for (const std::string& w : written) std::printf("wrote %s\n", w.c_str());
  if (written.empty() && a.report_dir.empty()) std::printf("wrote nothing (--json FILE, --csv FILE or --report DIR to keep it)\n");
  if (!a.report_dir.empty()) {
    std::printf("report written: %s (open it in a browser), its figures in %s\n",
                (std::filesystem::path(a.report_dir) / "index.html").string().c_str(),
                (std::filesystem::path(a.report_dir) / "figures").string().c_str());
  }
  return kExitOk;
}

}  // namespace

void add_study_command(CLI::App& app, Runner& run) {
  auto a = std::make_shared<StudyArgs>();
  CLI::App* sub = app.add_subcommand(
      "study", "Tolerance study: bore deviations through the Z-bar, joint error ellipses and lift-capacity spread");
  sub->add_option("machine", a->machine, "Machine file (TOML); the embedded zbar-15t when omitted");
  a->binding.emplace(sub);
  OptionBinding& bind = *a->binding;
  tolerance::StudyOptions& o = a->options;
  bind.bind("--samples", "samples", o.samples, "Number of samples (all replicates together for qmc)");
  bind.bind("--seed", "seed", o.seed, "Random seed; the same seed gives the same study");
  bind.bind("--threads", "threads", o.threads, "Worker threads (0: all cores); results do not depend on it");
  bind.bind_enum("--method", "method", o.method, tolerance::kMethods,
                 "mc (Philox Monte Carlo), qmc (shifted Sobol), lhs (Latin hypercube), dlm (linearised)");
  sub->add_option("--model", a->model, "bore (14 independent bores) or joint (9 shared joints); default: machine file")
      ->check(CLI::IsMember(names_of(kToleranceModels)));
  sub->add_option("--distribution", a->distribution,
                  name_list(kToleranceDistributions) + "; default: machine file")
      ->check(CLI::IsMember(names_of(kToleranceDistributions)));
  sub->add_option("--radius", a->radius_mm, "Tolerance zone radius of every bore, mm; default: machine file");
  sub->add_option("--containment", a->containment, "normal: share of bores inside the zone; default: machine file");
  sub->add_flag("--truncate", o.truncated, "normal: condition the normal on the zone (no bore outside it)");
  sub->add_option("--joint-radius", a->joint_radius, "Zone radius of one joint's bores, JOINT=MM (repeatable)");
  sub->add_option("--pose", a->poses,
                  "A pose: boom=MM,bucket=MM (cylinder lengths) or boom-angle=DEG,bucket-angle=DEG (rotations from "
                  "the reference orientation, the bucket's measured from the frame; repeatable; one left out is the "
                  "reference pose's); default: the reference pose and a 5x5 grid");
  sub->add_option("--grid", a->grid,
                  "RxC poses evenly over both strokes, ends included: R boom-cylinder lengths (rows) by C "
                  "bucket-cylinder lengths (columns), e.g. 5x5")
      ->type_name("RxC");
  bind.bind("--replicates", "replicates", o.replicates, "qmc, lhs: independent designs, for standard errors");
  bind.bind("--plot-samples", "plot_samples", o.plot_samples, "Samples per pose kept in the JSON for plots (0: none)");
  bind.bind("--regression-samples", "regression_samples", o.regression_samples,
            "The first N samples give the regression contributions (0: none; every sample costs up to "
            "twice the study's time at many poses)");
  sub->add_option("--plot-poses", a->plot_poses,
                  "Poses that keep plot samples: first (the first that assembles, the one a report details) or "
                  "all (for zbar report --all-poses)")
      ->check(CLI::IsMember({"first", "all"}))
      ->capture_default_str();
  sub->add_option("--json", a->json_path, "Write the study here (JSON); without it the summary is printed only");
  sub->add_option("--csv", a->csv_path, "Also write a per-pose summary table (CSV)");
  sub->add_option("--report", a->report_dir, "Also write figures and an offline index.html into this directory");
  sub->add_flag("--no-pdf", [a](std::int64_t) { a->report_pdf = false; }, "With --report: skip the PDF copy of each figure (PNG and SVG are written)");
  sub->add_option("--dump-samples", a->dump_path, "Write every sample's outputs (CSV; memory grows with samples)");
  sub->callback([&run, a, sub] {
    a->samples_given = sub->count("--samples") > 0;
    a->replicates_given = sub->count("--replicates") > 0;
    run = [a] { return run_study(*a); };
  });
}

}  // namespace zbar::cli
