#include "zbar/kinematics/machine.hpp"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "zbar/kinematics/enum_names.hpp"
#include "zbar/kinematics/model.hpp"
#include "zbar/kinematics/statics.hpp"
#include "zbar/kinematics/validation.hpp"

namespace zbar {

const char* ToString(ToleranceModel model) {
  switch (model) {
    case ToleranceModel::Bore: return "bore";
    case ToleranceModel::Joint: return "joint";
  }
  return "unknown";
}
bool FromString(std::string_view name, ToleranceModel* model) { return value_named(kToleranceModels, name, model); }

const char* ToString(ToleranceDistribution distribution) {
  switch (distribution) {
    case ToleranceDistribution::Normal: return "normal";
    case ToleranceDistribution::UniformDisk: return "uniform-disk";
    case ToleranceDistribution::UniformSquare: return "uniform-square";
  }
  return "unknown";
}
bool FromString(std::string_view name, ToleranceDistribution* distribution) {
  return value_named(kToleranceDistributions, name, distribution);
}

double CylinderSpec::head_area_mm2() const { return std::numbers::pi / 4.0 * bore_mm * bore_mm; }
double CylinderSpec::rod_side_area_mm2() const {
  return std::numbers::pi / 4.0 * (bore_mm * bore_mm - rod_mm * rod_mm);
}

std::array<Vec2, kBoreCount> Machine::nominal_bores() const {
  std::array<Vec2, kBoreCount> out{};
  for (int b = 0; b < kBoreCount; ++b) out[b] = joints[index(kBoreInfo[b].joint)];
  return out;
}

namespace {
double side(const Vec2& p1, const Vec2& p2, const Vec2& x) {
  return cross<double>(p2 - p1, x - p1) >= 0.0 ? 1.0 : -1.0;
}
}  // namespace

Branches reference_branches(const std::array<Vec2, kBoreCount>& bores) {
  auto p = [&](Bore b) { return bores[index(b)]; };
  Branches br;
  br.boom = side(p(Bore::FrameA), p(Bore::FrameB), p(Bore::BoomD));
  br.bell_crank = side(p(Bore::BellCrankE), p(Bore::FrameC), p(Bore::BellCrankH));
  br.bucket = side(p(Bore::BucketF), p(Bore::BucketLinkG), p(Bore::BucketI));
  br.inverse_bell_crank = side(p(Bore::BellCrankE), p(Bore::BucketI), p(Bore::BellCrankG));
  return br;
}

std::optional<MachineProblem> find_problem(const Machine& m) {
  auto problem = [](std::string field, double value, const std::string& why) {
    std::ostringstream os;
    os.precision(12);
    os << "value " << value << ": " << why;
    return MachineProblem{std::move(field), os.str()};
  };
  auto finite2 = [](const Vec2& v) { return std::isfinite(v.x()) && std::isfinite(v.y()); };
  // A coordinate's first component outside the machine-sized box, if any.
  auto outside = [](const Vec2& v) -> std::optional<double> {
    for (int i = 0; i < 2; ++i)
      if (!(std::abs(v[i]) <= kMaxMachineLengthMm)) return v[i];
    return std::nullopt;
  };
  const std::string box = "every coordinate must lie within +/-" + std::to_string(int(kMaxMachineLengthMm)) +
                          " mm (100 m) of the origin";
  if (m.name.empty()) return MachineProblem{"machine.name", "must not be empty"};
  if (!(m.full_scale_payload_kg > 0.0) || !std::isfinite(m.full_scale_payload_kg))
    return problem("machine.full_scale_payload_kg", m.full_scale_payload_kg, "must be a positive mass");
  if (!(m.full_scale_payload_kg <= kMaxMachineMassKg))
    return problem("machine.full_scale_payload_kg", m.full_scale_payload_kg, "must be at most 1e6 kg");
  for (int j = 0; j < kJointCount; ++j) {
    if (!finite2(m.joints[j])) return MachineProblem{"joints." + std::string(kJointNames[j]), "must be finite"};
    if (auto v = outside(m.joints[j])) return problem("joints." + std::string(kJointNames[j]), *v, box);
  }
  for (int b = 0; b < kBoreCount; ++b) {
    const std::string field =
        "bores." + std::string(name(kBoreInfo[b].body)) + "." + std::string(name(kBoreInfo[b].joint));
    if (!finite2(m.bores[b])) return MachineProblem{field, "must be finite"};
    if (auto v = outside(m.bores[b])) return problem(field, *v, box);
  }
  // Coincident bores on one body leave its orientation undefined.
  for (const BorePair& p : bore_pairs()) {
    const double dist = (m.bores[index(p.first)] - m.bores[index(p.second)]).norm();
    if (dist < 1.0)
      return problem(m.bore_is_as_built[index(p.second)]
                         ? "bores." + std::string(name(body_of(p.second))) + "." + std::string(name(joint_of(p.second)))
                         : "joints." + std::string(name(joint_of(p.second))),
                     dist, "bores " + bore_pair_name(p) + " are (nearly) coincident; distance must be at least 1 mm");
  }
  const ToleranceSpec& t = m.tolerance;
  if (!(t.radius_mm > 0.0) || !std::isfinite(t.radius_mm))
    return problem("tolerance.radius_mm", t.radius_mm, "must be positive");
  if (!(t.radius_mm <= kMaxToleranceRadiusMm))
    return problem("tolerance.radius_mm", t.radius_mm, "a positional tolerance must be at most 100 mm");
  if (!(t.containment > 0.0 && t.containment < 1.0))
    return problem("tolerance.containment", t.containment, "must lie strictly between 0 and 1");
  for (int j = 0; j < kJointCount; ++j)
    if (t.joint_radius_mm[j] && !(*t.joint_radius_mm[j] > 0.0 && std::isfinite(*t.joint_radius_mm[j])))
      return problem("tolerance.overrides." + std::string(kJointNames[j]), *t.joint_radius_mm[j], "must be positive");
    else if (t.joint_radius_mm[j] && !(*t.joint_radius_mm[j] <= kMaxToleranceRadiusMm))
      return problem("tolerance.overrides." + std::string(kJointNames[j]), *t.joint_radius_mm[j],
                     "a positional tolerance must be at most 100 mm");
  for (Body b : {Body::Boom, Body::BellCrank, Body::BucketLink, Body::Bucket}) {
    const MassProperties& mp = m.bodies[index(b)];
    const std::string base = "bodies." + std::string(name(b));
    if (!(mp.mass_kg >= 0.0) || !std::isfinite(mp.mass_kg))
      return problem(base + ".mass_kg", mp.mass_kg, "a mass must be zero or positive");
    if (!(mp.mass_kg <= kMaxMachineMassKg)) return problem(base + ".mass_kg", mp.mass_kg, "must be at most 1e6 kg");
    if (!finite2(mp.cg)) return MachineProblem{base + ".cg", "must be finite"};
    if (auto v = outside(mp.cg)) return problem(base + ".cg", *v, box);
    if (mp.inertia_kgm2 && !(*mp.inertia_kgm2 > 0.0 && std::isfinite(*mp.inertia_kgm2)))
      return problem(base + ".inertia_kgm2", *mp.inertia_kgm2, "a rotational inertia must be positive");
    if (mp.inertia_kgm2 && !(*mp.inertia_kgm2 <= kMaxInertiaKgm2))
      return problem(base + ".inertia_kgm2", *mp.inertia_kgm2, "must be at most 1e9 kg m^2");
  }
  if (!finite2(m.payload_cg)) return MachineProblem{"payload.cg", "must be finite"};
  if (auto v = outside(m.payload_cg)) return problem("payload.cg", *v, box);
  for (auto [cyl, key] : {std::pair{&m.boom_cylinder, "cylinders.boom"}, std::pair{&m.bucket_cylinder, "cylinders.bucket"}}) {
    const std::string base = key;
    if (cyl->count < 1) return problem(base + ".count", cyl->count, "must be at least 1");
    const std::string size = "must be positive and at most 1e5 mm";
    if (!(cyl->bore_mm > 0.0 && cyl->bore_mm <= kMaxMachineLengthMm)) return problem(base + ".bore_mm", cyl->bore_mm, size);
    if (!(cyl->rod_mm > 0.0 && cyl->rod_mm < cyl->bore_mm))
      return problem(base + ".rod_mm", cyl->rod_mm, "must be positive and smaller than bore_mm");
    if (!(cyl->retracted_mm > 0.0 && cyl->retracted_mm <= kMaxMachineLengthMm))
      return problem(base + ".retracted_mm", cyl->retracted_mm, size);
    if (!(cyl->stroke_mm > 0.0 && cyl->stroke_mm <= kMaxMachineLengthMm))
      return problem(base + ".stroke_mm", cyl->stroke_mm, size);
    if (!(cyl->relief_MPa > 0.0 && cyl->relief_MPa <= kMaxReliefMPa))
      return problem(base + ".relief_MPa", cyl->relief_MPa, "must be positive and at most 1000 MPa");
  }
  // The reference pose is where the machine file's coordinates are given: a cylinder that
  // cannot reach it is a slip in the joints or the cylinder, and every study around it would
  // quietly lose poses.
  for (auto [cyl, key, base, pin] :
       {std::tuple{&m.boom_cylinder, "cylinders.boom", Bore::FrameB, Bore::BoomD},
        std::tuple{&m.bucket_cylinder, "cylinders.bucket", Bore::FrameC, Bore::BellCrankH}}) {
    const double length = (m.bores[index(pin)] - m.bores[index(base)]).norm();
    const double shortest = cyl->retracted_mm, longest = cyl->retracted_mm + cyl->stroke_mm;
    if (!(length >= shortest && length <= longest)) {
      std::ostringstream os;
      os.precision(12);
      os << "the reference pose puts the " << (cyl == &m.boom_cylinder ? "boom" : "bucket") << " cylinder ("
         << bore_name(base) << " to " << bore_name(pin) << ") at " << std::round(length * 1000.0) / 1000.0
         << " mm, outside its stroke " << shortest << " to " << longest
         << " mm (retracted_mm to retracted_mm + stroke_mm); correct the joints or the cylinder";
      return MachineProblem{key, os.str()};
    }
  }
  for (auto [offset, cyl, key] : {std::tuple{m.sensors.boom_stroke_offset_mm, &m.boom_cylinder, "sensors.boom_stroke_offset_mm"},
                                  std::tuple{m.sensors.bucket_stroke_offset_mm, &m.bucket_cylinder, "sensors.bucket_stroke_offset_mm"}})
    if (!(std::abs(offset) < cyl->stroke_mm))
      return problem(key, offset, "a stroke-sensor offset must be smaller than the stroke");
  return std::nullopt;
}

Model::Model(Machine m) : machine_(std::move(m)) {
  // Branches come from the nominal joints: as-built bores deviate by fractions of a mm and
  // must pose on the same branch as the design.
  branches_ = reference_branches(machine_.nominal_bores());
  BoreArray<double> bores;
  for (int b = 0; b < kBoreCount; ++b) bores[b] = machine_.bores[b];
  geometry_ = prepare<double>(bores, machine_, branches_);
  auto bore = [&](Bore b) { return machine_.bores[index(b)]; };
  reference_boom_cyl_mm_ = (bore(Bore::BoomD) - bore(Bore::FrameB)).norm();
  reference_bucket_cyl_mm_ = (bore(Bore::BellCrankH) - bore(Bore::FrameC)).norm();
  boom_max_force_N_ = machine_.boom_cylinder.count * machine_.boom_cylinder.head_area_mm2() *
                      machine_.boom_cylinder.relief_MPa;
}

Model Model::create(Machine machine) {
  if (auto p = find_problem(machine)) throw MachineInvalid(*p);
  return Model(std::move(machine));
}

const char* describe(PoseStatus s) {
  switch (s) {
    case PoseStatus::Ok: return "ok";
    case PoseStatus::BoomDoesNotAssemble:
      return "the boom does not assemble: no boom-cylinder pin D reaches both the boom pivot A and the cylinder base B";
    case PoseStatus::BellCrankDoesNotAssemble:
      return "the bell crank does not assemble: no pin H reaches both the bell-crank pivot E and the bucket-cylinder base C";
    case PoseStatus::BucketDoesNotAssemble:
      return "the bucket does not assemble: the bucket link G-I cannot reach the bucket from the bell crank";
  }
  return "unknown pose status";
}

const char* name(Dyad d) {
  switch (d) {
    case Dyad::Boom: return "boom";
    case Dyad::BellCrank: return "bell_crank";
    case Dyad::Bucket: return "bucket";
  }
  return "unknown";
}

const char* describe(StaticsStatus s) {
  switch (s) {
    case StaticsStatus::Ok: return "ok";
    case StaticsStatus::PayloadCannotBeLifted:
      return "raising the boom does not raise the payload at this pose, so no lift capacity is defined";
  }
  return "unknown statics status";
}

}  // namespace zbar
