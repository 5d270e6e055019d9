// Machine files (TOML). A file is refused with MachineFileError, or accepted as a machine
// that works: its reference pose assembles to finite joints, and its machine file as
// written by to_toml (calibrate's as-built output) reads back to the same machine.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string_view>

#include "zbar/kinematics/machine_file.hpp"
#include "zbar/kinematics/pose.hpp"
#include "zbar/kinematics/statics.hpp"

namespace {

void require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz_machine_toml: %s\n", what);
    __builtin_trap();
  }
}

bool same(const zbar::Machine& a, const zbar::Machine& b) {
  bool s = a.name == b.name && a.full_scale_payload_kg == b.full_scale_payload_kg && a.joints == b.joints &&
           a.bores == b.bores && a.payload_cg == b.payload_cg && a.tolerance.model == b.tolerance.model &&
           a.tolerance.radius_mm == b.tolerance.radius_mm && a.tolerance.distribution == b.tolerance.distribution &&
           a.tolerance.containment == b.tolerance.containment &&
           a.tolerance.joint_radius_mm == b.tolerance.joint_radius_mm &&
           a.sensors.boom_stroke_offset_mm == b.sensors.boom_stroke_offset_mm &&
           a.sensors.bucket_stroke_offset_mm == b.sensors.bucket_stroke_offset_mm;
  for (int k = 0; k < zbar::kBodyCount; ++k)
    s = s && a.bodies[k].mass_kg == b.bodies[k].mass_kg && a.bodies[k].cg == b.bodies[k].cg &&
        a.bodies[k].inertia_kgm2 == b.bodies[k].inertia_kgm2;
  for (auto [x, y] : {std::pair{&a.boom_cylinder, &b.boom_cylinder}, std::pair{&a.bucket_cylinder, &b.bucket_cylinder}})
    s = s && x->count == y->count && x->bore_mm == y->bore_mm && x->rod_mm == y->rod_mm &&
        x->retracted_mm == y->retracted_mm && x->stroke_mm == y->stroke_mm && x->relief_MPa == y->relief_MPa;
  return s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const zbar::Model model = zbar::parse_model(text, "fuzz.toml");
    zbar::PoseData<double> d;
    const zbar::PoseStatus status =
        zbar::solve_pose(model.geometry(), model.reference_boom_cyl_mm(), model.reference_bucket_cyl_mm(), d);
    require(std::isfinite(model.reference_boom_cyl_mm()) && std::isfinite(model.reference_bucket_cyl_mm()),
            "accepted a machine whose reference cylinder lengths are not finite");
    if (status == zbar::PoseStatus::Ok) {
      for (const auto& j : d.joints) require(std::isfinite(j.x()) && std::isfinite(j.y()), "a posed joint is not finite");
      zbar::solve_rates(model.geometry(), model.reference_boom_cyl_mm(), model.reference_bucket_cyl_mm(), d);
      (void)zbar::cylinder_forces(model.machine(), d, model.machine().full_scale_payload_kg);
      double capacity = 0.0;
      (void)zbar::lift_capacity_kg(model, d, capacity);
    }
    const zbar::Model back = zbar::parse_model(zbar::to_toml(model.machine()), "fuzz-roundtrip.toml");
    require(same(model.machine(), back.machine()), "to_toml does not read back to the same machine");
  } catch (const zbar::MachineFileError&) {
  }
  return 0;
}
