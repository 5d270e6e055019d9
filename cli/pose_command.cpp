// zbar pose: one pose of one machine, with its statics.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <numbers>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "pose_options.hpp"
#include "zbar/kinematics/inverse.hpp"
#include "zbar/kinematics/machine_file.hpp"
#include "zbar/kinematics/statics.hpp"
#include "zbar/reports/io.hpp"

namespace zbar::cli {

namespace {

// Prints rounding noise such as -1e-13 as 0 in tables.
double shown(double v, double resolution) { return std::abs(v) < 0.5 * resolution ? 0.0 : v; }

struct PoseArgs {
  std::string machine;
  std::optional<double> boom_cyl, bucket_cyl, boom_angle, bucket_angle;
  double payload_kg = 0.0;
  double min_transmission_deg = 10.0;
  bool json = false;
};

int run_pose(const PoseArgs& a) {
  const Model model = load_model_or_default(a.machine);
  if (!(a.payload_kg >= 0.0) || !std::isfinite(a.payload_kg))
    throw UsageError("option --payload: " + number_text(a.payload_kg) + " kg must be zero or positive");
  const CylinderLengths L =
      resolve_pose(model, a.boom_cyl, a.bucket_cyl, a.boom_angle, a.bucket_angle, "--boom-cyl", "--bucket-cyl",
                   "--boom-angle", "--bucket-angle");
  const PreparedGeometry<double>& g = model.geometry();
  PoseData<double> d;
  if (const PoseStatus s = solve_pose(g, L.boom_mm, L.bucket_mm, d); s != PoseStatus::Ok) {
    std::ostringstream os;
    os << "the pose boom_cyl_mm=" << L.boom_mm << ", bucket_cyl_mm=" << L.bucket_mm << " does not assemble: "
       << describe(s);
    throw AssemblyError(os.str());
  }
  solve_rates(g, L.boom_mm, L.bucket_mm, d);
  const CylinderForces<double> f = cylinder_forces(model.machine(), d, a.payload_kg);
  double capacity = 0.0;
  const StaticsStatus cap_status = lift_capacity_kg(model, d, capacity);

  nlohmann::ordered_json warnings = nlohmann::ordered_json::array();
  const double min_sin = std::sin(a.min_transmission_deg * std::numbers::pi / 180.0);
  for (int k = 0; k < kDyadCount; ++k)
    if (d.transmission_sin[k] < min_sin)
    {
      char text[160];
      std::snprintf(text, sizeof text, "near-singular %s dyad: transmission angle %.2f deg is under %.2f deg",
                    name(static_cast<Dyad>(k)), std::asin(std::min(1.0, d.transmission_sin[k])) * 180.0 / std::numbers::pi,
                    a.min_transmission_deg);
      warnings.push_back(std::string(text));
    }
  if (cap_status != StaticsStatus::Ok) warnings.push_back(describe(cap_status));
  // Head-side pressure of all cylinders of a kind together (negative: the cylinder pulls).
  const CylinderSpec& boom_cyl = model.boom_cylinder();
  const CylinderSpec& bucket_cyl = model.bucket_cylinder();
  const double boom_MPa = f.boom_N / (boom_cyl.count * boom_cyl.head_area_mm2());
  const double bucket_MPa = f.bucket_N / (bucket_cyl.count * bucket_cyl.head_area_mm2());
  if (cap_status == StaticsStatus::Ok && a.payload_kg > capacity) {
    char text[200];
    std::snprintf(text, sizeof text,
                  "the payload %.1f kg is above the lift capacity %.1f kg here: the boom cylinders would need %.2f MPa, "
                  "above their %.2f MPa relief",
                  a.payload_kg, capacity, boom_MPa, boom_cyl.relief_MPa);
    warnings.push_back(std::string(text));
  }
  if (bucket_MPa > bucket_cyl.relief_MPa) {
    char text[200];
    std::snprintf(text, sizeof text, "the bucket cylinder would need %.2f MPa, above its %.2f MPa relief", bucket_MPa,
                  bucket_cyl.relief_MPa);
    warnings.push_back(std::string(text));
  }

  const double to_deg = 180.0 / std::numbers::pi;
  if (a.json) {
    nlohmann::ordered_json j;
    j["machine"] = model.machine().name;
    j["boom_cyl_mm"] = L.boom_mm;
    j["bucket_cyl_mm"] = L.bucket_mm;
    j["payload_kg"] = a.payload_kg;
    nlohmann::ordered_json joints = nlohmann::ordered_json::object();
    for (int k = 0; k < kJointCount; ++k) joints[std::string(kJointNames[k])] = {d.joints[k].x(), d.joints[k].y()};
    j["joints"] = joints;
    j["angles_deg"] = {{"boom", body_angle(g, d, Body::Boom) * to_deg},
                       {"bell_crank", body_angle(g, d, Body::BellCrank) * to_deg},
                       {"bucket", body_angle(g, d, Body::Bucket) * to_deg}};
    j["cylinder_force_N"] = {{"boom", f.boom_N}, {"bucket", f.bucket_N}};
    j["cylinder_head_pressure_MPa"] = {{"boom", boom_MPa}, {"bucket", bucket_MPa}};
    j["lift_capacity_kg"] = cap_status == StaticsStatus::Ok ? nlohmann::ordered_json(capacity) : nlohmann::ordered_json(nullptr);
    j["warnings"] = warnings;
    std::cout << reports::to_json_text(j);
    return kExitOk;
  }
  std::printf("machine %s\n", model.machine().name.c_str());
  std::printf("boom cylinder %.3f mm, bucket cylinder %.3f mm, payload %.1f kg\n\n", L.boom_mm, L.bucket_mm,
              a.payload_kg);
  std::printf("joint         x mm         y mm\n");
  for (int k = 0; k < kJointCount; ++k)
    std::printf("  %s   %12.3f %12.3f\n", kJointNames[k].data(), shown(d.joints[k].x(), 1e-3), shown(d.joints[k].y(), 1e-3));
  std::printf("\nrotation from the reference pose (deg, counter-clockwise)\n");
  std::printf("  boom %.4f   bell_crank %.4f   bucket %.4f\n", shown(body_angle(g, d, Body::Boom) * to_deg, 1e-4),
              shown(body_angle(g, d, Body::BellCrank) * to_deg, 1e-4), shown(body_angle(g, d, Body::Bucket) * to_deg, 1e-4));
  std::printf("\nstatic cylinder force (N, + pushes) and head-side pressure (MPa) at %.1f kg payload\n"
              "  boom (all %d) %.1f N, %.2f MPa   bucket %.1f N, %.2f MPa\n",
              a.payload_kg, boom_cyl.count, f.boom_N, boom_MPa, f.bucket_N, bucket_MPa);
  if (cap_status == StaticsStatus::Ok)
    std::printf("\nlift capacity at this pose: %.1f kg (boom cylinders at %.1f MPa relief)\n", capacity,
                model.boom_cylinder().relief_MPa);
  for (const auto& w : warnings) std::printf("\nwarning: %s\n", w.get<std::string>().c_str());
  return kExitOk;
}

}  // namespace

void add_pose_command(CLI::App& app, Runner& run) {
  auto args = std::make_shared<PoseArgs>();
  CLI::App* sub = app.add_subcommand("pose", "Pose one machine at given cylinder lengths or angles, with its statics");
  sub->add_option("machine", args->machine, "Machine file (TOML); the embedded zbar-15t when omitted");
  auto* bc = sub->add_option("--boom-cyl", args->boom_cyl, "Boom cylinder pin-to-pin length, mm (default: reference pose)");
  auto* kc = sub->add_option("--bucket-cyl", args->bucket_cyl, "Bucket cylinder pin-to-pin length, mm (default: reference pose)");
  auto* ba = sub->add_option("--boom-angle", args->boom_angle,
                             "Boom rotation from its reference orientation, deg, counter-clockwise");
  auto* ka = sub->add_option("--bucket-angle", args->bucket_angle,
                             "Bucket rotation from its reference orientation, deg, counter-clockwise, measured from the "
                             "frame (not from the boom)");
  bc->excludes(ba);
  kc->excludes(ka);
  sub->add_option("--payload", args->payload_kg, "Payload in the bucket, kg")->capture_default_str();
  sub->add_option("--min-transmission", args->min_transmission_deg,
                  "Flag dyads whose transmission angle is under this, deg")
      ->capture_default_str();
  sub->add_flag("--json", args->json, "Print JSON instead of a table");
  sub->callback([&run, args] { run = [args] { return run_pose(*args); }; });
}

}  // namespace zbar::cli
