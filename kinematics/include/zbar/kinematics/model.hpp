#pragma once
// The validated, immutable machine model that every evaluation shares.
// Units: mm, kg, N, MPa. Frame: front-frame system at the reference pose, x forward, y up.

#include "zbar/kinematics/machine.hpp"
#include "zbar/kinematics/pose.hpp"

namespace zbar {

// The validated, immutable model. Shared by every thread; evaluations keep their scratch
// state elsewhere (PoseData), so a Model is never written after creation.
class Model {
 public:
  // Throws std::invalid_argument naming the offending field and value when the machine is
  // physically impossible (negative mass, coincident bores, non-positive sizes, ...).
  static Model create(Machine machine);

  const Machine& machine() const { return machine_; }
  const std::array<Vec2, kBoreCount>& bores() const { return machine_.bores; }
  const Branches& branches() const { return branches_; }
  const CylinderSpec& boom_cylinder() const { return machine_.boom_cylinder; }
  const CylinderSpec& bucket_cylinder() const { return machine_.bucket_cylinder; }
  // The as-built geometry, prepared for posing (solve_pose(model.geometry(), ...)).
  const PreparedGeometry<double>& geometry() const { return geometry_; }
  // Cylinder lengths that put this machine at its reference pose (|B-D|, |C-H|).
  double reference_boom_cyl_mm() const { return reference_boom_cyl_mm_; }
  double reference_bucket_cyl_mm() const { return reference_bucket_cyl_mm_; }
  // count x head area x relief: the most the boom cylinders can push, N.
  double boom_max_force_N() const { return boom_max_force_N_; }

 private:
  explicit Model(Machine m);
  Machine machine_;
  Branches branches_;
  PreparedGeometry<double> geometry_;
  double reference_boom_cyl_mm_ = 0.0;
  double reference_bucket_cyl_mm_ = 0.0;
  double boom_max_force_N_ = 0.0;
};

}  // namespace zbar
